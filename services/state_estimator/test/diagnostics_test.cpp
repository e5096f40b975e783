// The rows of estimator.csv and the estimator's report (recording::CsvRecorder itself is tested in
// common/recording; the error against ground truth is toro_report's, deploy/report).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "toro/recording/csv_recorder.hpp"
#include "toro/state_estimator/diagnostics.hpp"
#include "toro/testing/files.hpp"

namespace toro::estimation {
namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  return out;
}

TEST(StateEstimatorDiagnostics, ColumnsAreThoseOfEstimatorCsv) {
  const std::vector<std::string> c = recordColumns();
  ASSERT_EQ(c.size(), kRecordColumns);
  std::string header;
  for (const std::string& n : c) header += (header.empty() ? "" : ",") + n;
  // The names and order readers (toro_report, report.py, the viewer, the integration tests) rely on.
  EXPECT_EQ(header,
            "tick,time,valid,com_x,com_y,com_z,com_vx,com_vy,com_vz,dcm_x,dcm_y,dcm_z,vrp_x,vrp_y,vrp_z,"
            "base_x,base_y,base_z,com_meas_x,com_meas_y,com_meas_z,com_meas_vx,com_meas_vy,com_meas_vz");
}

// Distinct values per tick and column, with digits that %.9g would have cut.
Vec3 vec(int k, int field) {
  return {k + field / 7.0, -(k + field / 11.0), 0.9 + k / 3.0 + field};
}

TEST(StateEstimatorDiagnostics, EveryEstimateIsRecordedExactlyAndTheRowsSurviveTheRecorder) {
  const toro::testing::TempDir dir("estimator_csv");
  const std::string path = (dir.path() / "estimator.csv").string();
  constexpr int kTicks = 10;  // tick 5 invalid
  {
    recording::CsvRecorder rec(path, recordColumns());
    std::array<double, kRecordColumns> row{};
    for (int k = 0; k < kTicks; ++k) {
      EstimateFrame e;
      e.time = 0.001 * k + 1e-4 / 3;
      e.valid = k != 5;
      e.com = vec(k, 0);
      e.com_velocity = vec(k, 1);
      e.dcm = vec(k, 2);
      e.vrp = vec(k, 3);
      e.base_position = vec(k, 4);
      e.com_measured = vec(k, 5);
      e.com_velocity_measured = vec(k, 6);
      fillRecord(recordOf(static_cast<std::uint64_t>(k), e), row);
      rec.record(row);
    }
    EXPECT_EQ(rec.rows(), static_cast<std::uint64_t>(kTicks));
    const std::string report = describe(EstimatorHealth{}, &rec, true);
    EXPECT_NE(report.find("recorded 10 rows (dropped 0, write errors 0) to " + path), std::string::npos)
        << report;
    EXPECT_EQ(describe(EstimatorHealth{}, nullptr, true).find("recorded"), std::string::npos);
  }
  const auto lines = toro::testing::readLines(path);
  ASSERT_EQ(lines.size(), 1u + kTicks);  // header + every row: the recorder's destructor wrote them
  EXPECT_EQ(split(lines[0]), recordColumns());
  for (int k = 0; k < kTicks; ++k) {
    SCOPED_TRACE("tick " + std::to_string(k));
    const auto cells = split(lines[1 + static_cast<std::size_t>(k)]);
    ASSERT_EQ(cells.size(), kRecordColumns);
    EXPECT_EQ(cells[0], std::to_string(k));
    EXPECT_EQ(std::strtod(cells[1].c_str(), nullptr), 0.001 * k + 1e-4 / 3);  // exact: shortest round trip
    EXPECT_EQ(cells[2], k == 5 ? "0" : "1");
    // Each field's x after tick,time,valid, in the column order: com, com_v, dcm, vrp, base, com_meas,
    // com_meas_v (vec(k, 0..6)).
    for (std::size_t g = 0; g < 7; ++g) {
      const Vec3 v = vec(k, static_cast<int>(g));
      const double xyz[3] = {v.x, v.y, v.z};
      for (std::size_t a = 0; a < 3; ++a) {
        const std::string& cell = cells[3 + 3 * g + a];
        EXPECT_EQ(std::strtod(cell.c_str(), nullptr), xyz[a]) << "column " << 3 + 3 * g + a << ": " << cell;
      }
    }
  }
}

}  // namespace
}  // namespace toro::estimation
