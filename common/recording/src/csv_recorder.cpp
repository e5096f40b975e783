#include "toro/recording/csv_recorder.hpp"

#include <sched.h>
#include <unistd.h>

#include <cerrno>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace toro::recording {

CsvRecorder::CsvRecorder(const std::string& path, const std::vector<std::string>& columns,
                         std::size_t buffer_bytes)
    : path_(path), columns_(columns.size()), max_row_bytes_(columns.size() * 26 + 2) {
  if (columns.empty()) throw std::invalid_argument("CsvRecorder: no columns for " + path);
  if (buffer_bytes < 2 * max_row_bytes_) buffer_bytes = 2 * max_row_bytes_;
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) throw std::runtime_error("cannot open recording file '" + path + "' for writing");
  bool header_ok = true;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i].find_first_of(",\n\"") != std::string::npos) {
      std::fclose(file_);
      throw std::invalid_argument("CsvRecorder: column name '" + columns[i] +
                                  "' contains a comma, quote or newline");
    }
    header_ok = std::fputs(columns[i].c_str(), file_) >= 0 && header_ok;
    header_ok = std::fputc(i + 1 < columns.size() ? ',' : '\n', file_) != EOF && header_ok;
  }
  // A header the disk refused (full, I/O error) is a failed write like a buffer's: counted, so the run's
  // report says the file is incomplete; the rows are still recorded (the disk may have room again).
  header_ok = std::fflush(file_) == 0 && header_ok;
  if (!header_ok) write_errors_.fetch_add(1, std::memory_order_relaxed);
  for (auto& b : buffers_) b.resize(buffer_bytes);
  writer_ = std::thread([this] { writerLoop(); });
}

CsvRecorder::~CsvRecorder() {
  sync();
  {
    std::lock_guard<std::mutex> l(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  writer_.join();
  std::fclose(file_);
  // Every recorder of every process says so in its log when its file lost rows (the run folder keeps
  // the logs), whatever the process does with the counts. A destructor must not throw: out of memory for
  // the line, the line is lost (the counts were the process's to report too).
  try {
    if (const std::string loss = lossSummary(); !loss.empty()) std::fprintf(stderr, "%s\n", loss.c_str());
  } catch (...) {
  }
}

std::string CsvRecorder::lossSummary() const {
  const std::uint64_t errors = writeErrors();
  if (dropped_ == 0 && errors == 0) return {};
  return "recording " + path_ + " lost rows: " + std::to_string(dropped_) + " dropped (disk too slow), " +
         std::to_string(errors) + " failed writes";
}

void CsvRecorder::record(std::span<const double> values) noexcept {
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  // The writer holds the mutex only to swap flags, never during I/O; if it is held right now, wait for it
  // (bounded: a few instructions) rather than dropping the row.
  if (!lock.owns_lock()) lock.lock();
  auto& buf = buffers_[active_];
  if (used_[active_] + max_row_bytes_ > buf.size()) {
    lock.unlock();
    flush();
    lock.lock();
  }
  if (pending_[active_] || used_[active_] + max_row_bytes_ > buffers_[active_].size()) {
    ++dropped_;  // both buffers are waiting for the disk
    return;
  }
  char* p = buffers_[active_].data() + used_[active_];
  char* const end = buffers_[active_].data() + buffers_[active_].size();
  for (std::size_t i = 0; i < columns_; ++i) {
    if (i < values.size() && std::isfinite(values[i])) {
      p = std::to_chars(p, end, values[i]).ptr;
    } else if (i < values.size()) {
      const char* s = std::isnan(values[i]) ? "nan" : (values[i] > 0 ? "inf" : "-inf");
      while (*s) *p++ = *s++;
    }
    *p++ = i + 1 < columns_ ? ',' : '\n';
  }
  used_[active_] = static_cast<std::size_t>(p - buffers_[active_].data());
  ++rows_;
}

void CsvRecorder::flush() noexcept {
  {
    std::lock_guard<std::mutex> l(mutex_);
    if (used_[active_] == 0 || pending_[active_]) return;
    const int other = 1 - active_;
    if (pending_[other]) return;  // the writer is still busy with the other one: keep filling this one
    pending_[active_] = true;
    active_ = other;
  }
  cv_.notify_all();
}

void CsvRecorder::sync() {
  // flush() refuses to hand over while the writer still owns the other buffer, so repeat until the
  // active buffer is empty and nothing is pending.
  while (true) {
    flush();
    std::unique_lock<std::mutex> l(mutex_);
    done_cv_.wait(l, [this] { return !pending_[0] && !pending_[1]; });
    if (used_[active_] == 0) break;
  }
  std::fflush(file_);
}

namespace {
// One piece to `fd` (the header went through stdio and was flushed; only the writer writes after it),
// resuming after a signal or a short write. False on an error (disk full, I/O error).
bool writeAll(int fd, const char* data, std::size_t len) noexcept {
  while (len > 0) {
    const ssize_t n = ::write(fd, data, len);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    len -= static_cast<std::size_t>(n);
  }
  return true;
}
}  // namespace

bool CsvRecorder::yieldsBetweenPieces(std::size_t loop_buffer_used, std::size_t buffer_bytes) noexcept {
  return loop_buffer_used < buffer_bytes / 2;
}

void CsvRecorder::writerLoop() {
  // The thread keeps its creator's scheduling (SCHED_FIFO and the loop's CPU in a process the launcher
  // scheduled): in lockstep nothing waits on the clock and nothing may be lost, and a loop that never
  // blocks leaves a lower-priority writer no CPU at all (seen: 938 rows of bridge.csv dropped at
  // SCHED_OTHER, pinned, 4000 ticks/s). Against a realtime loop it must not hold the CPU: one write(2)
  // of a whole 4 MB buffer is not preempted on this PREEMPT_NONE kernel and, at the loop's priority, ran
  // to its end before the woken loop could (a 4-6 ms stall of the realtime bridge every 1.34 s, the
  // 3-tick watchdog tripped: test/bench/PROFILE.md). So it writes in pieces of kWriteChunkBytes and
  // yields after each to an equal-priority loop that has woken, as long as that loop's buffer is less
  // than half full; beyond, it catches up without yielding (a late row rather than a lost one).
  std::unique_lock<std::mutex> l(mutex_);
  while (true) {
    cv_.wait(l, [this] { return stop_ || pending_[0] || pending_[1]; });
    for (int b = 0; b < 2; ++b) {
      if (!pending_[b]) continue;
      const std::size_t n = used_[b];
      l.unlock();
      bool written = true;
      for (std::size_t off = 0; off < n && written; off += kWriteChunkBytes) {
        const std::size_t len = std::min(kWriteChunkBytes, n - off);
        written = writeAll(fileno(file_), buffers_[b].data() + off, len);
        if (off + len >= n) break;
        std::size_t loop_used = 0;
        {
          std::lock_guard<std::mutex> g(mutex_);
          loop_used = used_[1 - b];  // the buffer the loop records into while this one is written
        }
        if (yieldsBetweenPieces(loop_used, buffers_[1 - b].size())) sched_yield();
      }
      if (!written) write_errors_.fetch_add(1, std::memory_order_relaxed);
      l.lock();
      used_[b] = 0;
      pending_[b] = false;
    }
    done_cv_.notify_all();
    if (stop_ && !pending_[0] && !pending_[1]) return;
  }
}

std::unique_ptr<CsvRecorder> openRunRecording(const std::string& run_dir, const std::string& file,
                                              const std::vector<std::string>& columns,
                                              std::size_t buffer_bytes) {
  if (run_dir.empty()) return nullptr;
  const std::filesystem::path dir = std::filesystem::path(run_dir) / "recording";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  return std::make_unique<CsvRecorder>((dir / file).string(), columns, buffer_bytes);
}

}  // namespace toro::recording
