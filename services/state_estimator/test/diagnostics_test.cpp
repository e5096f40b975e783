// Error statistics against ground truth, and the rows of estimator.csv that the truth comparison records
// (recording::CsvRecorder itself is tested in common/recording).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "toro/recording/csv_recorder.hpp"
#include "toro/state_estimator/diagnostics.hpp"
#include "toro/state_estimator/truth_comparison.hpp"
#include "toro/testing/files.hpp"

namespace toro::estimation {
namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  return out;
}

TEST(StateEstimatorDiagnostics, ErrorStatsMaxAndRms) {
  EstimationErrorStats s;
  EXPECT_EQ(s.count(), 0u);
  EXPECT_EQ(s.rmsComError(), 0.0);
  s.add({0.003, 0.004, 0.0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0.01});     // errors 5 mm, 10 mm/s
  s.add({1.0, 1.0, 1.0}, {0.1, 0, 0}, {1.0, 1.0, 1.0}, {0.1, 0, 0});  // zero errors
  EXPECT_EQ(s.count(), 2u);
  EXPECT_NEAR(s.maxComError(), 0.005, 1e-15);
  EXPECT_NEAR(s.rmsComError(), std::sqrt(0.005 * 0.005 / 2), 1e-15);
  EXPECT_NEAR(s.maxComVelocityError(), 0.01, 1e-15);
  EXPECT_NEAR(s.rmsComVelocityError(), std::sqrt(0.01 * 0.01 / 2), 1e-15);
  EXPECT_NE(s.summary().find("max 5.00"), std::string::npos) << s.summary();
}

TEST(StateEstimatorDiagnostics, ColumnsAreThoseOfEstimatorCsv) {
  const std::vector<std::string> c = recordColumns();
  ASSERT_EQ(c.size(), kRecordColumns);
  std::string header;
  for (const std::string& n : c) header += (header.empty() ? "" : ",") + n;
  // The names and order readers (toro_report, report.py, the viewer, the integration tests) rely on.
  EXPECT_EQ(header,
            "tick,time,valid,com_x,com_y,com_z,com_vx,com_vy,com_vz,true_com_x,true_com_y,true_com_z,"
            "true_com_vx,true_com_vy,true_com_vz,dcm_x,dcm_y,dcm_z,vrp_x,vrp_y,vrp_z,base_x,base_y,base_z,"
            "true_base_x,true_base_y,true_base_z,com_meas_x,com_meas_y,com_meas_z,com_meas_vx,com_meas_vy,"
            "com_meas_vz");
}

// Distinct values per tick and column, with digits that %.9g would have cut.
Vec3 vec(int k, int field) {
  return {k + field / 7.0, -(k + field / 11.0), 0.9 + k / 3.0 + field};
}

TEST(StateEstimatorDiagnostics, SettleRecordsEveryEstimateWithItsTruthOrNanAndTheRowsSurviveTheRecorder) {
  const toro::testing::TempDir dir("estimator_csv");
  const std::string path = (dir.path() / "estimator.csv").string();
  constexpr int kTicks = 10;  // truth for the even ticks only; tick 5 invalid
  {
    recording::CsvRecorder rec(path, recordColumns());  // outlives the comparison, as in the node
    TruthComparison c(&rec);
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
      if (k % 2 == 0) c.addTruth(static_cast<std::uint64_t>(k), vec(k, 7), vec(k, 8), vec(k, 9));
      c.addEstimate(recordOf(static_cast<std::uint64_t>(k), e));
      c.settle(static_cast<std::uint64_t>(k), false);
    }
    // Tick 1 waited kTruthMatchTicks for its truth (recorded without at tick 9), tick 3 still waits.
    EXPECT_EQ(rec.rows(), 3u);
    c.settle(kTicks - 1, true);
    EXPECT_EQ(rec.rows(), static_cast<std::uint64_t>(kTicks));
    EXPECT_EQ(c.errors().count(), 5u);  // the valid ticks with truth: 0, 2, 4, 6, 8
    const std::string report = describe(EstimatorHealth{}, c, &rec, true);
    EXPECT_NE(report.find("recorded 10 rows (dropped 0, write errors 0) to " + path), std::string::npos)
        << report;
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
    // Column of each field's x after tick,time,valid: com, com_v, true_com, true_com_v, dcm, vrp, base,
    // true_base, com_meas, com_meas_v; the truth fields are vec(k, 7..9).
    const int field_of_group[10] = {0, 1, 7, 8, 2, 3, 4, 9, 5, 6};
    for (std::size_t g = 0; g < 10; ++g) {
      const bool truth = g == 2 || g == 3 || g == 7;
      const Vec3 v = vec(k, field_of_group[g]);
      const double xyz[3] = {v.x, v.y, v.z};
      for (std::size_t a = 0; a < 3; ++a) {
        const std::string& cell = cells[3 + 3 * g + a];
        if (truth && k % 2 != 0) {
          EXPECT_EQ(cell, "nan") << "column " << 3 + 3 * g + a;
        } else {
          EXPECT_EQ(std::strtod(cell.c_str(), nullptr), xyz[a]) << "column " << 3 + 3 * g + a << ": " << cell;
        }
      }
    }
  }
}

}  // namespace
}  // namespace toro::estimation
