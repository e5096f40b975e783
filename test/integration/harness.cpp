#include "harness.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>

namespace toro::test {

Child::Child(const std::string& exe, const std::vector<std::string>& args, const std::string& log_path) {
  std::vector<std::string> argv_s{exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  const pid_t parent = getpid();
  pid_ = fork();
  if (pid_ == 0) {
    setpgid(0, 0);
    // A test binary killed by a ctest timeout must not leave its launcher (and the launcher's processes)
    // running: the launcher stops everything cleanly on SIGTERM.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);  // the test died before prctl took effect
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  setpgid(pid_, pid_);
}

Child::~Child() {
  if (pid_ > 0 && !reaped_) {
    kill(-pid_, SIGINT);
    if (!wait(std::chrono::milliseconds(8000))) {
      kill(-pid_, SIGKILL);
      wait(std::chrono::milliseconds(2000));
    }
  }
}

std::optional<int> Child::wait(std::chrono::milliseconds timeout) {
  if (reaped_) return std::nullopt;
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      reaped_ = true;
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
      return -1;
    }
    if (std::chrono::steady_clock::now() > end) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void Child::signal(int sig) {
  if (pid_ > 0 && !reaped_) kill(pid_, sig);
}

int uniqueDomain(int salt) {
  return 10 + static_cast<int>((getpid() * 7 + salt * 13) % 200);
}

namespace {
// The folders freshDir made (run folders: logs, recordings, health; 50-150 MB each), removed when the test
// program ends with every test passed; after a failure they are kept and named on stderr (what the run
// recorded is the evidence), and TORO_KEEP_TEST_RUNS=1 keeps them always. Without it every ctest run
// left ~1 GB under /tmp, and sessions of them filled the disk (a CI run then failed on "2 failed
// writes" of a recording). ctest runs each test in its own process, so "the program" is one test there.
class RunFolderJanitor final : public ::testing::EmptyTestEventListener {
 public:
  void add(const std::string& dir) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (std::find(dirs_.begin(), dirs_.end(), dir) == dirs_.end()) dirs_.push_back(dir);
  }
  void OnTestProgramEnd(const ::testing::UnitTest& unit) override {
    const char* keep = std::getenv("TORO_KEEP_TEST_RUNS");
    const bool keep_all = keep != nullptr && std::string(keep) == "1";
    std::lock_guard<std::mutex> lock(mutex_);
    for (const std::string& dir : dirs_) {
      if (unit.Passed() && !keep_all) {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
        if (ec) std::cerr << "[harness] could not remove " << dir << ": " << ec.message() << "\n";
      } else {
        std::cerr << "[harness] run folder kept: " << dir << "\n";
      }
    }
  }

 private:
  std::mutex mutex_;
  std::vector<std::string> dirs_;
};

RunFolderJanitor& runFolderJanitor() {
  // Owned by gtest's listener list once appended (on the first freshDir, inside a test).
  static RunFolderJanitor* const janitor = [] {
    auto* j = new RunFolderJanitor;
    ::testing::UnitTest::GetInstance()->listeners().Append(j);
    return j;
  }();
  return *janitor;
}
}  // namespace

std::string freshDir(const std::string& name) {
  const auto dir =
      std::filesystem::path(::testing::TempDir()) / ("toro_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  runFolderJanitor().add(dir.string());
  return dir.string();
}

std::optional<double> envNumber(const char* name, double min, double max) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (*end != '\0' || !std::isfinite(x) || x < min || x > max) {
    ADD_FAILURE() << name << "='" << v << "': not a number in [" << min << ", " << max << "]";
    return std::nullopt;
  }
  return x;
}

std::string readFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

bool processAlive(pid_t pid) {
  return pid > 0 && kill(pid, 0) == 0;
}

std::optional<pid_t> readPid(const std::string& path) {
  std::ifstream f(path);
  long v = 0;
  if (f >> v && v > 0) return static_cast<pid_t>(v);
  return std::nullopt;
}

HealthReport readHealthReport(const std::string& run_dir, const std::string& process) {
  HealthReport h;
  const std::string text = readFile(run_dir + "/health/" + process + ".json");
  if (text.empty()) return h;
  h.found = true;
  auto num = [&](const std::string& key) -> std::uint64_t {
    std::smatch m;
    if (std::regex_search(text, m, std::regex("\"" + key + "\": ([0-9]+)"))) return std::stoull(m[1]);
    return 0;
  };
  h.safe_reason = num("safe_reason");
  h.last_tick = num("last_tick");
  h.ticks_processed = num("ticks_processed");
  std::smatch m;
  if (std::regex_search(text, m, std::regex("\"state\": \"([a-z]+)\""))) h.state = m[1];
  if (std::regex_search(text, m, std::regex("\"message\": \"([^\"]*)\""))) h.message = m[1];
  const std::regex topic_re(
      "\\{\"topic\": \"([^\"]+)\", \"role\": \"(reader|writer)\", \"samples\": ([0-9]+), "
      "\"deadline_missed\": ([0-9]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), topic_re); it != std::sregex_iterator();
       ++it) {
    TopicCounters c{std::stoull((*it)[3]), std::stoull((*it)[4])};
    ((*it)[2] == "reader" ? h.readers : h.writers)[(*it)[1]] = c;
  }
  return h;
}

int Recording::col(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

double Recording::at(std::size_t row, const std::string& name) const {
  const int c = col(name);
  return c < 0 ? std::numeric_limits<double>::quiet_NaN() : rows.at(row).at(static_cast<std::size_t>(c));
}

Recording readRecording(const std::string& path) {
  Recording r;
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::stringstream h(line);
  for (std::string c; std::getline(h, c, ',');) r.names.push_back(c);
  while (std::getline(f, line)) {
    std::vector<double> row;
    row.reserve(r.names.size());
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) row.push_back(std::strtod(c.c_str(), nullptr));
    row.resize(r.names.size(), std::numeric_limits<double>::quiet_NaN());
    r.rows.push_back(std::move(row));
  }
  return r;
}

std::map<long long, std::size_t> rowOfTick(const Recording& rec) {
  std::map<long long, std::size_t> row;
  const int t = rec.col("tick");
  for (std::size_t i = 0; t >= 0 && i < rec.rows.size(); ++i) row[std::llround(rec.rows[i][t])] = i;
  return row;
}

std::size_t joinByTick(Recording& into, const Recording& from, const std::string& prefix) {
  const int ti = into.col("tick"), tf = from.col("tick");
  if (ti < 0 || tf < 0) return 0;
  const std::map<long long, std::size_t> row_of_tick = rowOfTick(from);
  std::vector<int> cols;
  for (std::size_t c = 0; c < from.names.size(); ++c) {
    if (from.names[c].rfind(prefix, 0) == 0 && into.col(from.names[c]) < 0) {
      cols.push_back(static_cast<int>(c));
      into.names.push_back(from.names[c]);
    }
  }
  std::size_t matched = 0;
  for (auto& row : into.rows) {
    const auto it = row_of_tick.find(std::llround(row[static_cast<std::size_t>(ti)]));
    matched += it != row_of_tick.end();
    for (int c : cols) {
      row.push_back(it == row_of_tick.end() ? std::numeric_limits<double>::quiet_NaN()
                                            : from.rows[it->second][static_cast<std::size_t>(c)]);
    }
  }
  return matched;
}

int writeQosWithRealtimeDeadline(const std::string& path, long long deadline_ns) {
  std::string xml = readFile(repoDir() + "/deploy/qos/toro_qos.xml");
  const std::string from = "<deadline><period><sec>0</sec><nanosec>10000000</nanosec></period></deadline>";
  const std::string to = "<deadline><period><sec>" + std::to_string(deadline_ns / 1'000'000'000) +
                         "</sec><nanosec>" + std::to_string(deadline_ns % 1'000'000'000) +
                         "</nanosec></period></deadline>";
  int count = 0;
  for (std::size_t at = xml.find(from); at != std::string::npos; at = xml.find(from, at + to.size())) {
    xml.replace(at, from.size(), to);
    ++count;
  }
  std::ofstream(path) << xml;
  return count;
}

std::string binDir() {
  return TORO_TEST_BIN_DIR;
}
std::string launcherExe() {
  return binDir() + "/toro_launch";
}
std::string repoDir() {
  return TORO_SOURCE_DIR;
}

// Runs the chain on the Bullet plant and writes the report. `extra` are more launcher arguments.
ChainRun runChain(const std::string& name, int domain_salt, const std::string& scenario, int ticks,
                  const std::vector<std::string>& extra, const std::string& mode,
                  std::chrono::seconds timeout) {
  ChainRun r;
  r.dir = freshDir(name);
  std::vector<std::string> args = {"--profile",  repoDir() + "/deploy/profiles/toro.yaml",
                                   "--bin-dir",  binDir(),
                                   "--run-dir",  r.dir,
                                   "--domain",   std::to_string(uniqueDomain(domain_salt)),
                                   "--mode",     mode,
                                   "--ticks",    std::to_string(ticks),
                                   "--scenario", scenario,
                                   "--set",      "plant=bullet",
                                   "--set",      "controller=chain"};
  args.insert(args.end(), extra.begin(), extra.end());
  Child launcher(launcherExe(), args, r.dir + "/launcher.out");
  const auto code = launcher.wait(timeout);
  EXPECT_TRUE(code.has_value()) << "the launcher did not finish in time; run folder " << r.dir;
  if (!code) return r;
  EXPECT_EQ(*code, 0) << readFile(r.dir + "/launcher.out");
  Child report(binDir() + "/toro_report", {r.dir}, r.dir + "/report.out");
  const auto rc = report.wait(std::chrono::seconds(60));
  EXPECT_TRUE(rc.has_value() && *rc == 0) << readFile(r.dir + "/report.out");
  r.bridge = readRecording(r.dir + "/recording/bridge.csv");
  if (std::filesystem::exists(r.dir + "/recording/ground_truth.csv")) {  // CAN: truth from the emulator
    r.truth = readRecording(r.dir + "/recording/ground_truth.csv");
    r.hw = readRecording(r.dir + "/recording/hw_bridge.csv");
    EXPECT_EQ(joinByTick(r.bridge, r.truth, "gt_"), r.bridge.rows.size()) << "ticks without ground truth";
  }
  r.wbc = readRecording(r.dir + "/recording/wbc.csv");
  r.estimator = readRecording(r.dir + "/recording/estimator.csv");
  r.timing = readRecording(r.dir + "/recording/bridge_timing.csv");
  if (std::filesystem::exists(r.dir + "/recording/planner.csv"))
    r.planner = readRecording(r.dir + "/recording/planner.csv");
  if (std::filesystem::exists(r.dir + "/recording/cam.csv"))
    r.cam = readRecording(r.dir + "/recording/cam.csv");
  r.summary = readFile(r.dir + "/summary.json");
  return r;
}

}  // namespace toro::test
