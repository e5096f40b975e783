// toro_report RUN_DIR: turns a run folder into summary.json, and through the plotting step
// (deploy/report/report.py, matplotlib) into plots/ and report.html.
//
// Reads health/<process>.json (each process's final counters) and recording/bridge.csv (the bridge's
// per-tick recording; for CAN runs joined by tick with the drive emulator's ground_truth.csv) and writes:
//   summary.json   fell or not, CoM figures (when ground truth was recorded), per-process ticks, deadline
//                  misses and step times, safe-mode reasons, recording size; from recording/wbc.csv the QP
//                  failures and the CoM error against the command; from estimator.csv the estimator's
//                  error against the ground truth of each tick; from bridge_timing.csv the state -> torque
//                  latency, missed ticks and ticks/s
// then runs report.py (interpreter: $TORO_PYTHON, else the one found at configure time, Debian's
// /usr/bin/python3), which adds the stand-up block to summary.json (stand-up runs), draws every figure
// (plots/*.png, *.svg) and writes report.html. The eq. (22) torque limits and the hands' contact normals it
// draws come from the wbc configuration the run's wbc logged (logs/wbc.log) and the robot's URDF.
// Exit codes: 0 written; 2 the run folder or its recording is missing or malformed (the message says
// which); 3 summary.json written but the plotting step failed (Python or matplotlib missing: the message
// names it).
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <spawn.h>
#include <sys/wait.h>

#include "toro/core/json_number.hpp"
#include "toro/model/model.hpp"
#include "toro/wbc/config.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
  const std::vector<double>* col(const std::string& n) const {
    auto it = std::find(names.begin(), names.end(), n);
    return it == names.end() ? nullptr : &cols[static_cast<std::size_t>(it - names.begin())];
  }
};

Table readCsv(const fs::path& p) {
  std::ifstream f(p);
  if (!f) throw std::runtime_error("cannot read " + p.string());
  Table t;
  std::string line;
  if (!std::getline(f, line)) throw std::runtime_error(p.string() + ": empty file (no header)");
  std::stringstream h(line);
  for (std::string c; std::getline(h, c, ',');) t.names.push_back(c);
  t.cols.resize(t.names.size());
  std::size_t row = 1;
  while (std::getline(f, line)) {
    ++row;
    std::size_t start = 0, k = 0;
    for (; k < t.names.size(); ++k) {
      const std::size_t end = line.find(',', start);
      const std::string cell = line.substr(start, end == std::string::npos ? std::string::npos : end - start);
      t.cols[k].push_back(cell.empty() ? NAN : std::strtod(cell.c_str(), nullptr));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    if (k + 1 != t.names.size()) {
      throw std::runtime_error(p.string() + ":" + std::to_string(row) + ": expected " +
                               std::to_string(t.names.size()) + " columns");
    }
  }
  return t;
}

// Percentile q in [0, 1] of the values (nearest rank); NaN when empty.
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
}

// A JSON number, or null for NaN/Inf (JSON has no NaN).
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream o;
  o << std::setprecision(9) << v;
  return o.str();
}

// An optional recording: nullopt when the file does not exist (the process did not run or record);
// a malformed file is an error.
std::optional<Table> readOptionalCsv(const fs::path& p) {
  if (!fs::exists(p)) return std::nullopt;
  return readCsv(p);
}

std::string jsonEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o;
}

// The wbc's limits for the figures, as JSON for report.py: τ̄ = torque_limit_fraction · URDF effort of
// eq. (22) and the hands' contact normals and f_⊥ max, from the configuration file the run's wbc says it used
// (its start-up line in logs/wbc.log; the file read by the wbc's own reader). Empty, with `note` saying
// why, when the run had no wbc or the file cannot be read: the figures are then drawn without limits.
std::string wbcLimitsJson(const fs::path& run, std::string& note) {
  std::ifstream log(run / "logs" / "wbc.log");
  const std::string marker = "wbc: passivity-based whole-body controller, config ";
  std::string config_path;
  for (std::string line; std::getline(log, line);) {
    const auto at = line.find(marker);
    if (at != std::string::npos) config_path = line.substr(at + marker.size());
  }
  if (config_path.empty()) {
    note = "no wbc configuration named in " + (run / "logs" / "wbc.log").string();
    return {};
  }
  toro::wbc::WbcConfig config;
  toro::model::Model model;
  try {
    config = toro::core::loadConfig<toro::wbc::WbcConfig>(config_path);
    model = toro::model::loadModelFromUrdfFile(TORO_URDF_PATH);
  } catch (const std::exception& e) {
    note = std::string("limits not drawn: ") + e.what();
    return {};
  }
  std::ostringstream o;
  o << std::setprecision(9) << "{\"source\": \"" << jsonEscape(config_path) << "\", \"urdf\": \""
    << jsonEscape(TORO_URDF_PATH) << "\", \"torque_limit_fraction\": " << num(config.torque_limit_fraction)
    << ", \"tau_max\": {";
  for (std::size_t j = 0; j < model.joint_names.size(); ++j) {
    o << (j ? ", " : "") << "\"" << jsonEscape(model.joint_names[j])
      << "\": " << num(config.torque_limit_fraction * model.effort_limit[static_cast<Eigen::Index>(j)]);
  }
  o << "}, \"hands\": {";
  const char* hands[] = {"r_hand", "l_hand"};  // WbcConfig::hands is [right, left]
  for (std::size_t h = 0; h < 2; ++h) {
    const auto& c = config.hands[h];
    o << (h ? ", " : "") << "\"" << hands[h] << "\": {\"normal\": [" << num(c.normal.x()) << ", "
      << num(c.normal.y()) << ", " << num(c.normal.z())
      << "], \"max_normal_force\": " << num(c.max_normal_force) << "}";
  }
  o << "}}";
  return o.str();
}

// Runs the plotting step and returns its exit code, or -1 when the interpreter cannot be started
// (the message names it). Its output goes to ours.
int runPlottingStep(const fs::path& run, const std::string& limits_json) {
  const char* env_python = std::getenv("TORO_PYTHON");
  const std::string python = env_python && *env_python ? env_python : TORO_REPORT_PYTHON;
  std::vector<std::string> args = {python, TORO_REPORT_SCRIPT, run.string()};
  if (!limits_json.empty()) args.insert(args.end(), {"--wbc-limits", limits_json});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    std::cerr << "toro_report: cannot run the plotting step: Python '" << python << "' ("
              << (env_python && *env_python ? "TORO_PYTHON" : "found at configure time")
              << "): " << std::strerror(err) << "\n";
    return -1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  std::cerr << "toro_report: the plotting step (" << python << " " << TORO_REPORT_SCRIPT
            << ") was killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0) << "\n";
  return 128;
}

// The number after "key": in a health file's text (toro::jsonNumber, the project's one reader of them)
// as JSON text in its shortest round-trip form, or `fallback` when the file has none (an older run, a null).
std::string healthNumber(const std::string& text, const char* key, const char* fallback) {
  const std::optional<double> v = toro::jsonNumber(text, key);
  if (!v) return fallback;
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, *v);
  return std::string(buf, r.ptr);
}

// The "processes" block from health/*.json (file name order) and the total of the readers' deadline
// misses.
void writeProcesses(std::ostream& js, const fs::path& run) {
  js << "  \"processes\": {";
  std::uint64_t total_misses = 0;
  double cpu_all = 0.0;
  bool cpu_complete = true;
  bool first = true;
  if (fs::is_directory(run / "health")) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(run / "health")) {
      if (e.path().extension() == ".json") files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& p : files) {
      std::stringstream s;
      s << std::ifstream(p).rdbuf();
      const std::string text = s.str();
      auto num = [&](const char* key) { return healthNumber(text, key, "0"); };
      std::uint64_t misses = 0;
      const std::regex r("\"role\": \"reader\", \"samples\": [0-9]+, \"deadline_missed\": ([0-9]+)");
      for (auto it = std::sregex_iterator(text.begin(), text.end(), r); it != std::sregex_iterator(); ++it) {
        misses += std::stoull((*it)[1]);
      }
      total_misses += misses;
      // What a tick costs the process in CPU (every thread, getrusage over the run's health samples):
      // null where the health file has none (an older run), and then no total either.
      const std::string cpu = healthNumber(text, "cpu_us_per_tick", "null");
      if (cpu == "null")
        cpu_complete = false;
      else
        cpu_all += std::stod(cpu);
      js << (first ? "" : ",") << "\n    \"" << p.stem().string()
         << "\": {\"ticks_processed\": " << num("ticks_processed") << ", \"last_tick\": " << num("last_tick")
         << ", \"safe_reason\": " << num("safe_reason") << ", \"reader_deadline_misses\": " << misses
         << ", \"step_time_us_p50\": " << num("step_time_us_p50")
         << ", \"step_time_us_p99\": " << num("step_time_us_p99")
         << ", \"step_time_us_max\": " << num("step_time_us_max")
         << ", \"step_time_us_mean\": " << healthNumber(text, "step_time_us_mean", "null")
         << ", \"step_cpu_us_per_tick\": " << healthNumber(text, "step_cpu_us_per_tick", "null")
         << ", \"cpu_us_per_tick\": " << cpu
         << ", \"voluntary_switches_per_tick\": " << healthNumber(text, "voluntary_switches_per_tick", "null")
         << "}";
      first = false;
    }
  }
  js << "\n  },\n  \"deadline_misses\": " << total_misses << ",\n";
  js << "  \"cpu_us_per_tick_all\": ";
  if (cpu_complete && !first)
    js << cpu_all;
  else
    js << "null";
  js << ",\n";
}

// The row of each tick in a table's tick column.
std::map<long long, std::size_t> rowOfTick(const std::vector<double>& ticks) {
  std::map<long long, std::size_t> row;
  for (std::size_t i = 0; i < ticks.size(); ++i) row[std::llround(ticks[i])] = i;
  return row;
}

// CAN runs: hw_bridge has no ground truth, the drive emulator records it (ground_truth.csv, one row
// per bridge tick): its gt_ columns joined to `t` by tick, NaN where a tick has none.
void joinGroundTruth(Table& t, const fs::path& run) {
  if (t.col("gt_com_x") || !t.col("tick") || !fs::exists(run / "recording" / "ground_truth.csv")) return;
  try {
    const Table g = readCsv(run / "recording" / "ground_truth.csv");
    const auto* gtick = g.col("tick");
    const std::map<long long, std::size_t> row_of_tick =
        gtick ? rowOfTick(*gtick) : std::map<long long, std::size_t>{};
    for (std::size_t c = 0; c < g.names.size() && gtick; ++c) {
      if (g.names[c].rfind("gt_", 0) != 0) continue;
      std::vector<double> v;
      v.reserve(t.col("tick")->size());
      for (double k : *t.col("tick")) {
        const auto it = row_of_tick.find(std::llround(k));
        v.push_back(it == row_of_tick.end() ? NAN : g.cols[c][it->second]);
      }
      t.names.push_back(g.names[c]);
      t.cols.push_back(std::move(v));
    }
  } catch (const std::exception& e) {
    std::cerr << "toro_report: " << e.what() << " (no ground truth in the summary)\n";
  }
}

// Fell or not and the CoM figures, from the rows of bridge.csv that have ground truth (a CAN run's
// ticks the emulator has no step for are skipped).
void writeGroundTruth(std::ostream& js, const Table& t) {
  const auto *cx = t.col("gt_com_x"), *cy = t.col("gt_com_y"), *cz = t.col("gt_com_z"),
             *bz = t.col("gt_base_z");
  std::size_t first_gt = cx ? cx->size() : 0, last_gt = 0;
  if (cx && cy && cz && bz) {
    for (std::size_t i = 0; i < cx->size(); ++i) {
      if (!std::isfinite((*cx)[i]) || !std::isfinite((*bz)[i])) continue;
      first_gt = std::min(first_gt, i);
      last_gt = i;
    }
  }
  if (!(cx && cy && cz && bz && first_gt < cx->size())) {
    js << "  \"ground_truth\": false,\n  \"fell\": null,\n";
    return;
  }
  double max_dev = 0, min_base = INFINITY;
  const std::size_t f = first_gt, l = last_gt;
  for (std::size_t i = f; i <= l; ++i) {
    if (!std::isfinite((*cx)[i]) || !std::isfinite((*bz)[i])) continue;
    const double d = std::hypot((*cx)[i] - (*cx)[f], (*cy)[i] - (*cy)[f], (*cz)[i] - (*cz)[f]);
    max_dev = std::max(max_dev, d);
    min_base = std::min(min_base, (*bz)[i]);
  }
  const bool fell = min_base < 0.5 * (*bz)[f];
  js << "  \"ground_truth\": true,\n  \"fell\": " << (fell ? "true" : "false") << ",\n  \"com_initial\": ["
     << num((*cx)[f]) << ", " << num((*cy)[f]) << ", " << num((*cz)[f]) << "],\n  \"com_final\": ["
     << num((*cx)[l]) << ", " << num((*cy)[l]) << ", " << num((*cz)[l])
     << "],\n  \"com_max_deviation_from_initial_m\": " << num(max_dev)
     << ",\n  \"base_height_min_m\": " << num(min_base) << ",\n";
}

// The CoM error against the commanded CoM at the ticks the wbc computed torques (time of bridge.csv).
struct ComError {
  std::vector<double> t, error;
};

// Controller (wbc.csv): QP failures, and the CoM error against the commanded CoM (ground truth of `t`).
ComError writeController(std::ostream& js, const Table& t, const std::optional<Table>& wbc) {
  ComError ce;
  if (!(wbc && wbc->col("step_status") && !wbc->cols[0].empty())) {
    js << "  \"controller\": null,\n  \"qp_failures\": null,\n";
    return ce;
  }
  const auto &st = *wbc->col("step_status"), &it = *wbc->col("qp_iterations");
  std::size_t not_ok = 0, fallback = 0, failed = 0, no_estimate = 0, computed = 0;
  double max_it = 0;
  for (std::size_t i = 0; i < st.size(); ++i) {
    const int code = static_cast<int>(st[i]);
    not_ok += code == 1 || code == 2 || code == 3;
    fallback += code == 1;
    failed += code == 2 || code == 3;
    no_estimate += code == 4;
    computed += code == 0 || code == 1;
    max_it = std::max(max_it, it[i]);
  }
  js << "  \"controller\": {\"ticks\": " << st.size() << ", \"ticks_computed\": " << computed
     << ", \"ticks_without_estimate\": " << no_estimate << ", \"qp_failures\": " << not_ok
     << ", \"qp_fallback_ticks\": " << fallback << ", \"failed_ticks\": " << failed
     << ", \"qp_iterations_max\": " << max_it << "},\n";
  js << "  \"qp_failures\": " << not_ok << ",\n";
  const auto *cx = t.col("gt_com_x"), *cy = t.col("gt_com_y"), *cz = t.col("gt_com_z");
  const auto *time = t.col("time"), *tick_b = t.col("tick"), *tick_w = wbc->col("tick");
  const auto *ccx = wbc->col("com_cmd_x"), *ccy = wbc->col("com_cmd_y"), *ccz = wbc->col("com_cmd_z");
  if (cx && tick_b && tick_w && ccx) {
    const std::map<long long, std::size_t> row_of_tick = rowOfTick(*tick_b);  // bridge.csv's
    for (std::size_t i = 0; i < tick_w->size(); ++i) {
      const int code = static_cast<int>(st[i]);
      const auto r = row_of_tick.find(std::llround((*tick_w)[i]));
      if ((code != 0 && code != 1) || r == row_of_tick.end()) continue;
      const std::size_t b = r->second;
      ce.t.push_back((*time)[b]);
      ce.error.push_back(std::hypot((*cx)[b] - (*ccx)[i], (*cy)[b] - (*ccy)[i], (*cz)[b] - (*ccz)[i]));
    }
  }
  return ce;
}

void writeComError(std::ostream& js, const ComError& ce) {
  if (ce.error.empty()) {
    js << "  \"com_error_final_m\": null,\n  \"com_error_max_m\": null,\n  \"com_error_max_settled_m\": "
          "null,\n";
    return;
  }
  // Settled: from 1 s after the first controlled tick (the impedance's transient from the spawn).
  double settled_max = NAN;
  for (std::size_t i = 0; i < ce.error.size(); ++i) {
    if (ce.t[i] >= ce.t.front() + 1.0)
      settled_max = std::isfinite(settled_max) ? std::max(settled_max, ce.error[i]) : ce.error[i];
  }
  js << "  \"com_error_final_m\": " << num(ce.error.back())
     << ",\n  \"com_error_max_m\": " << num(*std::max_element(ce.error.begin(), ce.error.end()))
     << ",\n  \"com_error_max_settled_m\": " << num(settled_max) << ",\n";
}

// Estimator (estimator.csv): error of the estimate against the ground truth of its tick (`t`'s gt_ columns:
// bridge.csv's, or a CAN run's ground_truth.csv joined in), over the valid ticks that have a truth.
void writeEstimator(std::ostream& js, const Table& t, const std::optional<Table>& est) {
  const char* axes[3] = {"x", "y", "z"};
  const std::vector<double>*truth_p[3], *truth_v[3], *est_p[3], *est_v[3];
  bool have = est && est->col("valid") && est->col("tick") && t.col("tick");
  for (int a = 0; a < 3 && have; ++a) {
    truth_p[a] = t.col(std::string("gt_com_") + axes[a]);
    truth_v[a] = t.col(std::string("gt_com_v") + axes[a]);
    est_p[a] = est->col(std::string("com_") + axes[a]);
    est_v[a] = est->col(std::string("com_v") + axes[a]);
    have = truth_p[a] && truth_v[a] && est_p[a] && est_v[a];
  }
  if (!have) {
    js << "  \"estimator\": null,\n";
    return;
  }
  const std::map<long long, std::size_t> row_of_tick = rowOfTick(*t.col("tick"));
  const auto& valid = *est->col("valid");
  const auto& tick = *est->col("tick");
  double max_p = 0, max_v = 0, sp = 0, sv = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < valid.size(); ++i) {
    const auto r = row_of_tick.find(std::llround(tick[i]));
    if (valid[i] == 0 || r == row_of_tick.end()) continue;
    double dp[3], dv[3];
    for (int a = 0; a < 3; ++a) {
      dp[a] = (*est_p[a])[i] - (*truth_p[a])[r->second];
      dv[a] = (*est_v[a])[i] - (*truth_v[a])[r->second];
    }
    const double ep = std::hypot(dp[0], dp[1], dp[2]), ev = std::hypot(dv[0], dv[1], dv[2]);
    if (!std::isfinite(ep) || !std::isfinite(ev)) continue;  // a CAN tick the emulator has no truth for
    max_p = std::max(max_p, ep);
    max_v = std::max(max_v, ev);
    sp += ep * ep;
    sv += ev * ev;
    ++n;
  }
  js << "  \"estimator\": {\"ticks_valid\": " << n << ", \"com_error_max_m\": " << num(n ? max_p : NAN)
     << ", \"com_error_rms_m\": " << num(n ? std::sqrt(sp / n) : NAN)
     << ", \"com_velocity_error_max_mps\": " << num(n ? max_v : NAN)
     << ", \"com_velocity_error_rms_mps\": " << num(n ? std::sqrt(sv / n) : NAN) << "},\n";
}

// Timing (bridge_timing.csv): state -> torque latency, missed ticks, throughput.
void writeTiming(std::ostream& js, const std::optional<Table>& timing) {
  if (!(timing && timing->col("fresh_command") && !timing->cols[0].empty())) {
    js << "  \"timing\": null\n";
    return;
  }
  const auto &fresh = *timing->col("fresh_command"), &lat = *timing->col("latency_us"),
             &late = *timing->col("wake_late_us"), &wall = *timing->col("wall_s");
  const std::vector<double>* arrival_col = timing->col("arrival_us");  // absent in recordings before it
  std::vector<double> latencies, arrivals, lateness(late.begin(), late.end());
  std::size_t first = fresh.size(), missed = 0, lag_over_3 = 0;
  double lag_max = 0;
  const auto &tick_col = *timing->col("tick"), &cmd_tick = *timing->col("command_tick");
  for (std::size_t i = 0; i < fresh.size(); ++i) {
    if (first != fresh.size() || fresh[i] != 0) {
      // Age of the command applied during the tick (0 in lockstep; realtime: the chain's delay).
      const double lag = tick_col[i] - cmd_tick[i];
      lag_max = std::max(lag_max, lag);
      lag_over_3 += lag > 3;
    }
    if (fresh[i] != 0) {
      latencies.push_back(lat[i]);
      if (arrival_col && (*arrival_col)[i] >= 0) arrivals.push_back((*arrival_col)[i]);
      if (first == fresh.size()) first = i;
    } else if (first != fresh.size()) {
      ++missed;  // a tick after the first command without a command that arrived for it
    }
  }
  const double span = wall.back() - wall.front();
  js << "  \"timing\": {\"ticks\": " << fresh.size()
     << ", \"ticks_per_s\": " << num(span > 0 ? static_cast<double>(fresh.size() - 1) / span : NAN)
     << ", \"missed_ticks\": " << missed << ", \"command_lag_max_ticks\": " << lag_max
     << ", \"ticks_command_lag_over_3\": " << lag_over_3
     << ", \"latency_us_p50\": " << num(percentile(latencies, 0.5))
     << ", \"latency_us_p99\": " << num(percentile(latencies, 0.99)) << ", \"latency_us_max\": "
     << num(latencies.empty() ? NAN : *std::max_element(latencies.begin(), latencies.end()))
     << ", \"arrival_us_p50\": " << num(percentile(arrivals, 0.5))
     << ", \"arrival_us_p99\": " << num(percentile(arrivals, 0.99))
     << ", \"wake_late_us_p99\": " << num(percentile(lateness, 0.99)) << ", \"wake_late_us_max\": "
     << num(lateness.empty() ? NAN : *std::max_element(lateness.begin(), lateness.end())) << "}\n";
}

// The figures and report.html, then the exit code: summary.json is written first, so a missing
// Python or matplotlib loses nothing recorded; `errors` are the malformed optional recordings.
int plotAndExit(const fs::path& run, const std::string& errors) {
  std::string limits_note;
  const std::string limits = wbcLimitsJson(run, limits_note);
  if (!limits_note.empty()) std::cout << "toro_report: " << limits_note << "\n" << std::flush;
  const int plotting = runPlottingStep(run, limits);
  if (!errors.empty()) {
    std::cerr << "toro_report: " << errors;
    return 2;
  }
  if (plotting != 0) {
    std::cerr << "toro_report: summary.json written, figures and report.html not complete (plotting step "
              << (plotting < 0 ? "not started" : "exit code " + std::to_string(plotting)) << ")\n";
    return 3;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || std::string(argv[1]) == "--help") {
    std::cerr << "usage: toro_report RUN_DIR\n";
    return argc == 2 ? 0 : 2;
  }
  const fs::path run = argv[1];
  if (!fs::is_directory(run)) {
    std::cerr << "toro_report: '" << run.string() << "' is not a run folder\n";
    return 2;
  }
  std::ostringstream js;
  js << std::setprecision(9) << "{\n  \"run_dir\": \"" << jsonEscape(fs::absolute(run).string()) << "\",\n";
  writeProcesses(js, run);

  // Recording.
  const fs::path rec = run / "recording" / "bridge.csv";
  if (!fs::exists(rec)) {
    std::cerr << "toro_report: no recording at " << rec.string() << "\n";
    return 2;
  }
  Table t;
  try {
    t = readCsv(rec);
  } catch (const std::exception& e) {
    std::cerr << "toro_report: " << e.what() << "\n";
    return 2;
  }
  joinGroundTruth(t, run);
  const auto* time = t.col("time");
  if (!time || time->empty()) {
    std::cerr << "toro_report: " << rec.string() << " has no 'time' column or no rows\n";
    return 2;
  }
  js << "  \"recording\": {\"file\": \"recording/bridge.csv\", \"rows\": " << time->size()
     << ", \"columns\": " << t.names.size() << ", \"duration_s\": " << time->back() - time->front() << "},\n";
  const auto* safe = t.col("safe_reason");
  double safe_ticks = 0;
  if (safe)
    for (double v : *safe) safe_ticks += v != 0;
  js << "  \"safe_mode_ticks\": " << safe_ticks << ",\n";
  writeGroundTruth(js, t);

  // The optional recordings: a malformed one is reported (exit 2) after summary.json is written with
  // everything else, so nothing recorded is lost.
  std::string errors;
  auto optional = [&](const char* name) -> std::optional<Table> {
    try {
      return readOptionalCsv(run / "recording" / name);
    } catch (const std::exception& e) {
      errors += std::string(e.what()) + "\n";
      return std::nullopt;
    }
  };
  writeComError(js, writeController(js, t, optional("wbc.csv")));
  writeEstimator(js, t, optional("estimator.csv"));
  writeTiming(js, optional("bridge_timing.csv"));
  js << "}\n";
  std::ofstream(run / "summary.json") << js.str();

  std::cout << "toro_report: wrote " << (run / "summary.json").string() << "\n" << std::flush;
  return plotAndExit(run, errors);
}
