#pragma once
// Per-tick CSV recording that is safe to call from a control loop.
//
// Format (documented for users in README.md): a header line with the column names, then one line per
// row, comma-separated, numbers printed with std::to_chars in their shortest round-trip form (so two runs
// that computed bit-identical doubles produce byte-identical files, and every value can be read back
// exactly). Readers: pandas.read_csv, numpy.genfromtxt(names=True), gnuplot, LibreOffice, toro_report.
//
// Real-time design: rows are formatted into one of two preallocated buffers; when the active buffer is
// full (or on flush()), it is handed to a writer thread and the loop continues in the other one. The
// per-row call never allocates, never blocks on I/O and never throws. If the writer falls behind so much
// that both buffers are full, the row is counted as dropped (reported by droppedRows()); nothing is
// silently lost (the destructor says on stderr what a file lost). The destructor flushes and joins: a
// clean stop keeps every row. The writer thread keeps
// its creator's scheduling and writes in pieces of kWriteChunkBytes, yielding after each to a woken loop
// of its priority while that loop's buffer is less than half full (yieldsBetweenPieces): then its I/O
// holds a real-time loop's CPU for one piece at most per recorder (a system call is not preempted on a
// PREEMPT_NONE kernel), and a loop that never blocks (lockstep) still leaves it the CPU it needs. Once
// the loop's buffer is half full (the disk slower than the loop records) it writes the rest of its
// buffer without yielding: it delays the loop rather than lose its rows.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

namespace toro::recording {

class CsvRecorder {
 public:
  /// The writer thread's largest write(2) [bytes]: what it may hold a real-time loop's CPU for (on the
  /// 2-core VM a 60 KB write took up to 0.55 ms, so 16 KiB is ~0.15 ms).
  static constexpr std::size_t kWriteChunkBytes = 16u << 10;
  /// Opens (truncates) `path` and writes the header. Throws std::runtime_error naming the path on failure.
  /// `buffer_bytes` per buffer; rows larger than that are rejected at construction by max_row_bytes.
  CsvRecorder(const std::string& path, const std::vector<std::string>& columns,
              std::size_t buffer_bytes = 4u << 20);
  ~CsvRecorder();
  CsvRecorder(const CsvRecorder&) = delete;
  CsvRecorder& operator=(const CsvRecorder&) = delete;

  /// Appends one row; `values` must have columns() entries (extra are ignored, missing become empty).
  /// Real-time safe: no allocation, no blocking I/O, no exceptions.
  void record(std::span<const double> values) noexcept;
  /// Hands the current buffer to the writer thread (non-blocking).
  void flush() noexcept;
  /// Blocks until everything recorded so far is on disk (not for the control loop).
  void sync();

  std::size_t columns() const noexcept { return columns_; }
  std::uint64_t rows() const noexcept { return rows_; }
  std::uint64_t droppedRows() const noexcept { return dropped_; }
  /// Whether the writer, between two pieces of a buffer, yields to the loop recording into the other one
  /// (`loop_buffer_used` of its `buffer_bytes`): while that is less than half full; beyond, it writes on.
  static bool yieldsBetweenPieces(std::size_t loop_buffer_used, std::size_t buffer_bytes) noexcept;
  /// Failed writes: the header (at construction) and every buffer the writer thread failed to write
  /// (write(2) failed: disk full, I/O error); their rows are lost, and this count is how a run says so.
  std::uint64_t writeErrors() const noexcept { return write_errors_.load(std::memory_order_relaxed); }
  const std::string& path() const noexcept { return path_; }
  /// "recording PATH lost rows: N dropped (disk too slow), M failed writes", or empty when nothing was
  /// lost; the destructor (after its final sync) prints it on stderr. Not for the control loop; call it
  /// from the thread that records (the drop count is the loop's, read without the lock).
  std::string lossSummary() const;

 private:
  void writerLoop();

  std::string path_;
  std::FILE* file_ = nullptr;
  std::size_t columns_;
  std::size_t max_row_bytes_;
  std::vector<char> buffers_[2];
  std::size_t used_[2] = {0, 0};
  int active_ = 0;
  bool pending_[2] = {false, false};  // handed to the writer, not yet written
  std::mutex mutex_;
  std::condition_variable cv_, done_cv_;
  bool stop_ = false;
  std::uint64_t rows_ = 0, dropped_ = 0;
  std::atomic<std::uint64_t> write_errors_{0};
  std::thread writer_;
};

/// The recorder of `<run_dir>/recording/<file>` (the folder is created), or nullptr when `run_dir` is empty
/// (a run without a run folder records nothing). Throws std::runtime_error naming the path on failure.
/// Start-up only.
std::unique_ptr<CsvRecorder> openRunRecording(const std::string& run_dir, const std::string& file,
                                              const std::vector<std::string>& columns,
                                              std::size_t buffer_bytes = 1u << 20);

}  // namespace toro::recording
