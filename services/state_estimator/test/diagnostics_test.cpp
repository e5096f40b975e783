// Error statistics against ground truth and the CSV recording.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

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

std::string tempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid()) + ".csv";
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

TEST(StateEstimatorDiagnostics, CsvRowsAreFlushedPeriodicallyAndOnDestruction) {
  const std::string path = tempPath("estimator_csv");
  {
    EstimatorCsvRecorder rec(path, 3);
    for (int k = 0; k < 7; ++k) {
      EstimatorRecord r;
      r.tick = static_cast<std::uint64_t>(k);
      r.time = 0.001 * k;
      r.valid = k > 0;
      r.com = {0.1 * k, 0.0, 0.9};
      r.dcm = {1.5, -2.5, 3.5};
      r.has_truth = k % 2 == 0;
      r.com_true = {0.1 * k + 0.001, 0.0, 0.9};
      rec.append(r);
      if (rec.flushDue()) {
        EXPECT_TRUE(rec.flush());
      }
    }
    EXPECT_EQ(rec.rowsWritten(), 6u);                      // two flushes of 3; the 7th row is still buffered
    EXPECT_EQ(toro::testing::readLines(path).size(), 7u);  // header + 6
  }
  const auto l = toro::testing::readLines(path);
  ASSERT_EQ(l.size(), 8u);  // the destructor flushed the last row
  const auto header = split(l[0]);
  ASSERT_EQ(header.size(), 33u);
  EXPECT_EQ(header[0], "tick");
  EXPECT_EQ(header[9], "true_com_x");
  EXPECT_EQ(header[27], "com_meas_x");
  const auto row2 = split(l[3]);  // tick 2: with truth
  ASSERT_EQ(row2.size(), header.size());
  EXPECT_EQ(row2[0], "2");
  EXPECT_EQ(row2[2], "1");
  EXPECT_NEAR(std::stod(row2[3]), 0.2, 1e-12);
  EXPECT_NEAR(std::stod(row2[9]), 0.201, 1e-12);
  EXPECT_NEAR(std::stod(row2[16]), -2.5, 1e-12);
  const auto row3 = split(l[4]);  // tick 3: no truth
  EXPECT_EQ(row3[9], "nan");
  std::remove(path.c_str());
}

TEST(StateEstimatorDiagnostics, RowsBeyondTheBufferAreCountedNotWritten) {
  const std::string path = tempPath("estimator_csv_full");
  {
    EstimatorCsvRecorder rec(path, 2);  // guaranteed room: (2 * 2 + 8) rows of the longest size
    for (int k = 0; k < 200; ++k) rec.append(EstimatorRecord{});
    EXPECT_GT(rec.rowsDropped(), 0u);
    EXPECT_TRUE(rec.flush());
    EXPECT_EQ(rec.rowsWritten() + rec.rowsDropped(), 200u);
    EXPECT_GE(rec.rowsWritten(), 12u);  // at least the guaranteed room
  }
  std::remove(path.c_str());
}

TEST(StateEstimatorDiagnostics, UnopenableRecordingNamesThePath) {
  try {
    EstimatorCsvRecorder rec("/nonexistent/dir/estimator.csv");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/estimator.csv"), std::string::npos);
  }
}

}  // namespace
}  // namespace toro::estimation
