#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <vector>

#include "toro/recording/csv_recorder.hpp"
#include "toro/testing/files.hpp"

using toro::recording::CsvRecorder;

using toro::testing::readLines;
using toro::testing::readText;

TEST(CsvRecorder, EveryRowIsWrittenAndValuesRoundTripExactly) {
  const std::string path = ::testing::TempDir() + "/rec_roundtrip.csv";
  const double tricky = 0.1 + 0.2;  // not representable in few digits
  {
    CsvRecorder r(path, {"tick", "x", "y"}, 4096);  // small buffers: many hand-overs to the writer
    for (int i = 0; i < 5000; ++i) {
      const double row[] = {static_cast<double>(i), tricky * i, -1e-300};
      r.record(row);
      if (i % 20 == 0) r.sync();  // the writer keeps up, as it does at 1 kHz with the default 4 MB buffers
    }
    EXPECT_EQ(r.rows(), 5000u);
    EXPECT_EQ(r.droppedRows(), 0u);
  }
  const auto l = readLines(path);
  ASSERT_EQ(l.size(), 5001u);
  EXPECT_EQ(l[0], "tick,x,y");
  for (int i : {1, 2, 777, 4999}) {
    std::stringstream s(l[static_cast<std::size_t>(i) + 1]);
    std::string a, b, c;
    std::getline(s, a, ',');
    std::getline(s, b, ',');
    std::getline(s, c, ',');
    EXPECT_EQ(std::strtod(a.c_str(), nullptr), i);
    EXPECT_EQ(std::strtod(b.c_str(), nullptr), tricky * i) << "shortest round-trip printing must be exact";
    EXPECT_EQ(std::strtod(c.c_str(), nullptr), -1e-300);
  }
}

TEST(CsvRecorder, OverrunIsCountedNeverSilent) {
  const std::string path = ::testing::TempDir() + "/rec_overrun.csv";
  std::uint64_t rows = 0, dropped = 0;
  {
    CsvRecorder r(path, {"a", "b", "c"},
                  160);  // room for two rows per buffer, no syncing: the writer falls behind
    for (int i = 0; i < 5000; ++i) {
      const double row[] = {1.0 * i, 2.0, 3.0};
      r.record(row);
    }
    rows = r.rows();
    dropped = r.droppedRows();
  }
  EXPECT_EQ(rows + dropped, 5000u);
  EXPECT_EQ(readLines(path).size(), rows + 1) << "every row counted as recorded is in the file";
}

TEST(CsvRecorder, NonFiniteValuesAreWrittenNotHidden) {
  const std::string path = ::testing::TempDir() + "/rec_nonfinite.csv";
  {
    CsvRecorder r(path, {"a", "b", "c"});
    const double row[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                          1.5};
    r.record(row);
  }
  EXPECT_EQ(readLines(path).at(1), "nan,inf,1.5");
}

TEST(CsvRecorder, SameValuesGiveByteIdenticalFiles) {
  auto write = [](const std::string& path) {
    CsvRecorder r(path, {"t", "v"});
    for (int i = 0; i < 1000; ++i) {
      const double row[] = {i * 1e-3, std::sin(i * 0.01)};
      r.record(row);
    }
  };
  const std::string a = ::testing::TempDir() + "/rec_a.csv", b = ::testing::TempDir() + "/rec_b.csv";
  write(a);
  write(b);
  const std::string text_a = readText(a);
  EXPECT_EQ(text_a, readText(b));
  EXPECT_GT(text_a.size(), 1000u);
}

TEST(CsvRecorder, BadPathAndColumnsAreNamed) {
  try {
    CsvRecorder r("/nonexistent/dir/x.csv", {"a"});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/x.csv"), std::string::npos);
  }
  EXPECT_THROW(CsvRecorder(::testing::TempDir() + "/bad.csv", {"a,b"}), std::invalid_argument);
  EXPECT_THROW(CsvRecorder(::testing::TempDir() + "/bad.csv", {}), std::invalid_argument);
}

TEST(CsvRecorder, AFailedWriteIsCounted) {
  // /dev/full accepts the open and fails every write with ENOSPC: the rows are lost, and the count says so.
  CsvRecorder r("/dev/full", {"a", "b"}, 4096);
  EXPECT_EQ(r.writeErrors(), 0u);
  const double row[] = {1.0, 2.0};
  r.record(row);
  r.sync();
  EXPECT_EQ(r.rows(), 1u);
  EXPECT_GE(r.writeErrors(), 1u);
}

TEST(CsvRecorder, AHealthyFileHasNoWriteErrors) {
  const std::string path = ::testing::TempDir() + "/rec_no_errors.csv";
  CsvRecorder r(path, {"a"}, 4096);
  for (int i = 0; i < 1000; ++i) {
    const double row[] = {1.0 * i};
    r.record(row);
  }
  r.sync();
  EXPECT_EQ(r.writeErrors(), 0u);
}
