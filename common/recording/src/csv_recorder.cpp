#include "toro/recording/csv_recorder.hpp"

#include <pthread.h>
#include <sched.h>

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
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i].find_first_of(",\n\"") != std::string::npos) {
      std::fclose(file_);
      throw std::invalid_argument("CsvRecorder: column name '" + columns[i] +
                                  "' contains a comma, quote or newline");
    }
    std::fputs(columns[i].c_str(), file_);
    std::fputc(i + 1 < columns.size() ? ',' : '\n', file_);
  }
  std::fflush(file_);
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

void CsvRecorder::writerLoop() {
  // Never at real-time priority: the thread inherits its creator's policy, SCHED_FIFO in a process the
  // launcher scheduled, and pinned to the same CPU at the same priority its multi-megabyte write ran to
  // its end before the control loop could: measured, a 4-6 ms stall of the realtime bridge every 1.34 s
  // (each 4 MB of bridge.csv), which tripped the 3-tick watchdog (test/bench/PROFILE.md). As SCHED_OTHER
  // it runs in the loops' idle time and is preempted when they wake. A failure (not permitted) leaves it
  // as it was: then it was not real-time either.
  const sched_param normal{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  std::unique_lock<std::mutex> l(mutex_);
  while (true) {
    cv_.wait(l, [this] { return stop_ || pending_[0] || pending_[1]; });
    for (int b = 0; b < 2; ++b) {
      if (!pending_[b]) continue;
      const std::size_t n = used_[b];
      l.unlock();
      // In pieces of kWriteChunkBytes, each its own write(2): this kernel (PREEMPT_NONE) does not preempt
      // a system call, and one write of a whole 4 MB buffer held the CPU for 4-6 ms against the FIFO loop
      // that had just woken; between pieces the thread is back in user space, where it is preempted.
      bool written = true;
      for (std::size_t off = 0; off < n && written; off += kWriteChunkBytes) {
        const std::size_t len = std::min(kWriteChunkBytes, n - off);
        written = std::fwrite(buffers_[b].data() + off, 1, len, file_) == len && std::fflush(file_) == 0;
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
