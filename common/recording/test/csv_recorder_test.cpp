#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "toro/recording/csv_recorder.hpp"
#include "toro/testing/files.hpp"
#include "toro/testing/wait.hpp"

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
  ::testing::internal::CaptureStderr();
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
  const std::string log = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(rows + dropped, 5000u);
  // The destructor names the file and the loss (no line when the writer happened to keep up).
  EXPECT_EQ(log.find("recording " + path + " lost rows: " + std::to_string(dropped) + " dropped") !=
                std::string::npos,
            dropped > 0)
      << log;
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
  // /dev/full accepts the open and fails every write with ENOSPC: the header and the rows are lost, and
  // the count says so, the header's failure from the start (a run that records nothing yet still reports
  // its file incomplete).
  CsvRecorder r("/dev/full", {"a", "b"}, 4096);
  EXPECT_EQ(r.writeErrors(), 1u) << "the header";
  const double row[] = {1.0, 2.0};
  r.record(row);
  r.sync();
  EXPECT_EQ(r.rows(), 1u);
  EXPECT_EQ(r.writeErrors(), 2u) << "the header and the one buffer";
  EXPECT_EQ(r.lossSummary(), "recording /dev/full lost rows: 0 dropped (disk too slow), 2 failed writes");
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
  EXPECT_EQ(r.lossSummary(), "") << "nothing lost, nothing said";
}

namespace {
std::atomic<int> g_yields{0};
}  // namespace

// Counts the recorder's yields (this executable's definition comes before libc's), then yields.
extern "C" int sched_yield() noexcept {
  g_yields.fetch_add(1, std::memory_order_relaxed);
  return static_cast<int>(syscall(SYS_sched_yield));
}

TEST(CsvRecorder, TheWriterYieldsToTheLoopWhileTheLoopsBufferHasRoom) {
  EXPECT_TRUE(CsvRecorder::yieldsBetweenPieces(0, 1000));
  EXPECT_TRUE(CsvRecorder::yieldsBetweenPieces(499, 1000));
  EXPECT_FALSE(CsvRecorder::yieldsBetweenPieces(500, 1000))
      << "half full: catch up, a late row beats a lost one";
  EXPECT_FALSE(CsvRecorder::yieldsBetweenPieces(1000, 1000));
  // One buffer of ~1 MB handed over while the loop records nothing more: a yield between every two pieces.
  const toro::testing::TempDir dir("csv_yield");
  const std::string path = (dir.path() / "r.csv").string();
  constexpr std::size_t kBuffer = 1u << 20;
  CsvRecorder rec(path, {"a", "b", "c", "d"}, kBuffer);
  std::size_t rows = 0;
  while ((rows + 1) * 60 < kBuffer - 4096) {
    rec.record(std::vector<double>{rows + 0.123456789, -1e-7 * static_cast<double>(rows), 3.25, 1e300});
    ++rows;
  }
  g_yields = 0;
  rec.sync();
  const auto bytes = std::filesystem::file_size(path);
  EXPECT_GE(g_yields.load(), static_cast<int>(bytes / CsvRecorder::kWriteChunkBytes) - 1)
      << bytes << " bytes written with " << g_yields.load() << " yields";
  EXPECT_EQ(readLines(path).size(), rows + 1);
}

namespace {
// write(2) calls this process has made (/proc/self/io syscw).
long writeCalls() {
  for (const std::string& line : readLines("/proc/self/io"))
    if (line.rfind("syscw:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}
}  // namespace

// A full buffer goes to the file in pieces of at most kWriteChunkBytes, one write(2) each: a system call
// is not preempted on this kernel, and one 4 MB write held the CPU for milliseconds against the loop.
TEST(CsvRecorder, TheWriterWritesInPiecesAPreemptibleLoopCanCutIn) {
  const toro::testing::TempDir dir("csv_chunks");
  const std::string path = (dir.path() / "r.csv").string();
  constexpr std::size_t kBuffer = 1u << 20;
  std::uint64_t bytes = 0;
  long calls = 0;
  {
    CsvRecorder rec(path, {"a", "b", "c", "d"}, kBuffer);
    const long before = writeCalls();
    ASSERT_GE(before, 0) << "no syscw in /proc/self/io";
    // ~42 bytes a row: by row 25000 (~1.05 MB) one buffer was handed over full and the loop is just into
    // the other; syncing there lets the writer finish whatever the scheduler gives it (on a loaded machine
    // an unpaced loop filled both buffers before the writer ran: rows dropped, counted, as designed, but
    // not what this test is about).
    for (int i = 0; i < 60000; ++i) {
      rec.record(std::vector<double>{i + 0.123456789, -i * 1e-7, 3.25, 1e300});
      if (i % 25000 == 24999) rec.sync();
    }
    rec.sync();
    calls = writeCalls() - before;
    bytes = std::filesystem::file_size(path);
    EXPECT_EQ(rec.droppedRows(), 0u);
  }
  ASSERT_GT(bytes, 2 * kBuffer) << "the test must fill the buffers more than once";
  EXPECT_GE(static_cast<std::uint64_t>(calls), bytes / CsvRecorder::kWriteChunkBytes)
      << calls << " write(2) calls for " << bytes << " bytes";
  EXPECT_EQ(readLines(path).size(), 60001u);
}

// The writer keeps its creator's real-time policy: a lower-priority writer beside a loop that never
// blocks (lockstep, pinned) got no CPU and 938 rows of bridge.csv were dropped.
TEST(CsvRecorder, TheWriterThreadKeepsItsCreatorsRealTimePolicy) {
  const toro::testing::TempDir dir("csv_sched");
  int writer_policy = -1;
  bool permitted = true;
  std::thread rt([&] {
    const sched_param fifo{.sched_priority = 10};
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &fifo) != 0) {
      permitted = false;
      return;
    }
    std::vector<long> before;
    for (const auto& e : std::filesystem::directory_iterator("/proc/self/task"))
      before.push_back(std::stol(e.path().filename()));
    CsvRecorder rec((dir.path() / "r.csv").string(), {"a"});
    rec.record(std::vector<double>{1.0});
    rec.sync();  // the writer has run (whatever it does to its scheduling at start is done)
    for (const auto& e : std::filesystem::directory_iterator("/proc/self/task")) {
      const long id = std::stol(e.path().filename());
      if (std::find(before.begin(), before.end(), id) == before.end())
        writer_policy = sched_getscheduler(static_cast<pid_t>(id));
    }
  });
  rt.join();
  if (!permitted) GTEST_SKIP() << "SCHED_FIFO not permitted here (needs root or CAP_SYS_NICE)";
  EXPECT_EQ(writer_policy, SCHED_FIFO) << "the writer must not fall below the loop it records for";
  EXPECT_EQ(readLines((dir.path() / "r.csv").string()).size(), 2u);
}
