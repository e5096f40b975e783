// Benchmark (not a test): raw Fast DDS one-hop latency between two processes (ping-pong) with the
// breakdown of one sample's hop (serialize, write(), delivery and wake-up of the reader's loop, take(),
// deserialize) and the CPU it costs both processes, and the full six-process chain's per-tick latency and
// ticks/s in lockstep, printed side by side.
//
//   chain_bench [--ticks N] [--pings N] [--set KEY=VALUE ...]
//
// --set goes to sim_bridge (e.g. lockstep_command_delay=1). Also printed: the latency bound of issue 13,
// 1.5 x (5 hops x the one-hop p50 + the four services' step p50 from their health reports of the same run).
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>
#include "toro/core/json_number.hpp"
#include "toro/core/time.hpp"

#include "toro/dds/types.hpp"

using namespace std::chrono_literals;
using toro::monotonicNs;

namespace {

struct Stats {
  double p50, p99, max;
};
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto q = [&](double f) {
    return v[std::min(v.size() - 1, static_cast<std::size_t>(f * (v.size() - 1) + 0.5))];
  };
  return {q(0.5), q(0.99), v.back()};
}

int domain() {
  return 200 + static_cast<int>(getpid() % 30);
}

void pongProcess(int d) {
  toro::dds::Participant p("bench_pong", d);
  toro::dds::Notifier wake;
  auto r = p.makeReader<toro::msg::RobotState>("bench/ping", "lockstep.periodic", &wake);
  auto w = p.makeWriter<toro::msg::RobotState>("bench/pong", "lockstep.periodic");
  toro::msg::RobotState s;
  const auto end = std::chrono::steady_clock::now() + 120s;
  while (std::chrono::steady_clock::now() < end) {
    wake.waitFor(100ms);
    const std::int64_t awake = monotonicNs();
    while (r->take(s)) {
      if (s.header().tick() == UINT64_MAX) _exit(0);
      // The answer carries when this loop woke and how long take() took, for the ping's breakdown.
      s.header().bridge_stamp_ns(awake);
      s.header().time(static_cast<double>(monotonicNs() - awake));
      w->write(s);
    }
  }
  _exit(1);
}

// user + system CPU time of a process (every thread) [us], from /proc/<pid>/stat.
double processCpuUs(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close == std::string::npos) return 0.0;
  std::istringstream rest(text.substr(close + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 0; i < 13 && rest >> field; ++i) {
    if (i == 11) utime = std::stod(field);
    if (i == 12) stime = std::stod(field);
  }
  return (utime + stime) * 1e6 / static_cast<double>(sysconf(_SC_CLK_TCK));
}

struct HopBreakdown {
  std::vector<double> one_hop_us;   // round trip / 2
  std::vector<double> write_us;     // the ping's write() call: serialize, send, Fast DDS bookkeeping
  std::vector<double> delivery_us;  // write() called -> the pong's loop awake (transport, receive
                                    // thread, listener, Notifier wake-up)
  std::vector<double> take_us;      // the pong's take() (deserialize included)
  double serialize_us = 0, deserialize_us = 0;  // the type support alone, no DDS
  double ping_cpu_us = 0, pong_cpu_us = 0;      // CPU per round trip (two samples), every thread
};

// Serialization alone, averaged over many calls (no DDS).
void serializationCost(HopBreakdown& b, const toro::msg::RobotState& s) {
  toro::msg::RobotStatePubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  toro::msg::RobotState out;
  constexpr int kN = 20000;
  auto t0 = monotonicNs();
  for (int i = 0; i < kN; ++i) {
    payload.length = 0;
    payload.pos = 0;
    type.serialize(const_cast<toro::msg::RobotState*>(&s), &payload);
  }
  b.serialize_us = (monotonicNs() - t0) * 1e-3 / kN;
  t0 = monotonicNs();
  for (int i = 0; i < kN; ++i) {
    payload.pos = 0;
    type.deserialize(&payload, &out);
  }
  b.deserialize_us = (monotonicNs() - t0) * 1e-3 / kN;
}

HopBreakdown pingPong(int pings) {
  const int d = domain();
  const pid_t child = fork();
  if (child == 0) pongProcess(d);
  HopBreakdown b;
  {
    toro::dds::Participant p("bench_ping", d);
    toro::dds::Notifier wake;
    auto w = p.makeWriter<toro::msg::RobotState>("bench/ping", "lockstep.periodic");
    auto r = p.makeReader<toro::msg::RobotState>("bench/pong", "lockstep.periodic", &wake);
    while (w->matched() == 0 || r->matched() == 0) std::this_thread::sleep_for(10ms);
    std::this_thread::sleep_for(200ms);
    toro::msg::RobotState s, in;
    s.joint_position().assign(27, 0.1);  // a RobotState-sized sample
    s.joint_velocity().assign(27, 0.2);
    s.joint_torque().assign(27, 0.3);
    serializationCost(b, s);
    double ping_cpu0 = 0, pong_cpu0 = 0;
    for (int i = 0; i < pings + 200; ++i) {
      if (i == 200) {  // the first 200 warm up the histories
        ping_cpu0 = processCpuUs(getpid());
        pong_cpu0 = processCpuUs(child);
      }
      s.header().tick(static_cast<std::uint64_t>(i));
      const auto t0 = monotonicNs();
      w->write(s);
      const auto t_written = monotonicNs();
      bool got = false;
      while (!got) {
        wake.waitFor(1s);
        while (r->take(in)) got |= in.header().tick() == static_cast<std::uint64_t>(i);
        if (monotonicNs() - t0 > 2'000'000'000) break;
      }
      if (got && i >= 200) {
        b.one_hop_us.push_back((monotonicNs() - t0) * 1e-3 / 2.0);
        b.write_us.push_back((t_written - t0) * 1e-3);
        b.delivery_us.push_back((in.header().bridge_stamp_ns() - t0) * 1e-3);
        b.take_us.push_back(in.header().time() * 1e-3);
      }
    }
    b.ping_cpu_us = (processCpuUs(getpid()) - ping_cpu0) / pings;
    b.pong_cpu_us = (processCpuUs(child) - pong_cpu0) / pings;
    s.header().tick(UINT64_MAX);
    w->write(s);
    std::this_thread::sleep_for(100ms);
  }
  waitpid(child, nullptr, 0);
  return b;
}

struct ChainResult {
  std::vector<double> state_to_command_us;
  double ticks_per_s = 0;
  double services_step_p50_us = 0;  // sum over the four services (health reports), -1 if one is missing
};

ChainResult chain(int ticks, const std::vector<std::string>& bridge_settings) {
  const int d = domain() + 1;
  const std::string bin = TORO_BENCH_BIN_DIR;
  const std::string run_dir =
      std::filesystem::temp_directory_path() / ("toro_chain_bench_" + std::to_string(getpid()));
  std::filesystem::create_directories(run_dir);
  ChainResult res;
  toro::dds::Participant p("chain_bench", d);
  toro::dds::Notifier wake;
  auto r =
      p.makeReader<toro::msg::JointCommand>(toro::dds::topics::kJointCommand, "lockstep.periodic", &wake);
  std::vector<pid_t> pids;
  auto spawn = [&](const std::string& exe, std::vector<std::string> args) {
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string log = run_dir + "/" + exe + ".log";
      freopen(log.c_str(), "w", stderr);
      freopen(log.c_str(), "a", stdout);
      std::vector<std::string> all{bin + "/" + exe};
      all.insert(all.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (auto& a : all) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    pids.push_back(pid);
  };
  const std::vector<std::string> common{"--domain", std::to_string(d), "--mode",
                                        "lockstep", "--run-dir",       run_dir};
  for (const char* s : {"state_estimator", "dcm_planner", "cam_optimizer", "wbc"}) spawn(s, common);
  std::this_thread::sleep_for(500ms);
  auto bridge_args = common;
  bridge_args.insert(bridge_args.end(), {"--ticks", std::to_string(ticks)});
  for (const auto& kv : bridge_settings) bridge_args.insert(bridge_args.end(), {"--set", kv});
  spawn("sim_bridge", bridge_args);
  toro::msg::JointCommand c;
  std::int64_t t_first = 0, t_last = 0;
  std::uint64_t first_tick = 0, last_tick = 0, n = 0;
  const auto end = std::chrono::steady_clock::now() + 300s;
  while (last_tick + 1 < static_cast<std::uint64_t>(ticks) && std::chrono::steady_clock::now() < end) {
    wake.waitFor(100ms);
    while (r->take(c)) {
      const auto now = monotonicNs();
      if (n++ == 0) {
        t_first = now;
        first_tick = c.header().tick();
      }
      t_last = now;
      last_tick = c.header().tick();
      if (c.header().tick() >= 100)
        res.state_to_command_us.push_back((now - c.header().bridge_stamp_ns()) * 1e-3);
    }
  }
  res.ticks_per_s = (last_tick - first_tick) / ((t_last - t_first) * 1e-9);
  int status = 0;
  waitpid(pids.back(), &status, 0);
  for (std::size_t i = 0; i + 1 < pids.size(); ++i) kill(pids[i], SIGINT);
  for (std::size_t i = 0; i + 1 < pids.size(); ++i) waitpid(pids[i], &status, 0);
  for (const char* s : {"state_estimator", "dcm_planner", "cam_optimizer", "wbc"}) {
    std::ifstream in(run_dir + "/health/" + s + ".json");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto step = toro::jsonNumber(text, "step_time_us_p50");
    res.services_step_p50_us =
        !step || res.services_step_p50_us < 0 ? -1.0 : res.services_step_p50_us + *step;
  }
  std::filesystem::remove_all(run_dir);
  return res;
}

}  // namespace

int main(int argc, char** argv) {
  int ticks = 5000, pings = 2000;
  std::vector<std::string> bridge_settings;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--ticks"))
      ticks = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--pings"))
      pings = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--set"))
      bridge_settings.emplace_back(argv[i + 1]);
    else {
      std::cerr << "usage: chain_bench [--ticks N] [--pings N] [--set KEY=VALUE ...]\n";
      return 2;
    }
  }
  if (ticks < 200 || pings < 10) {
    std::cerr << "chain_bench: --ticks must be >= 200 and --pings >= 10\n";
    return 2;
  }
  const auto hop = pingPong(pings);
  const auto ch = chain(ticks, bridge_settings);
  if (hop.one_hop_us.empty() || ch.state_to_command_us.empty()) {
    std::cerr << "chain_bench: no samples (discovery failed?)\n";
    return 1;
  }
  const auto h = stats(hop.one_hop_us), c = stats(ch.state_to_command_us);
  std::printf("%-44s %10s %10s %10s\n", "", "p50 [us]", "p99 [us]", "max [us]");
  std::printf("%-44s %10.1f %10.1f %10.1f\n", "Fast DDS one hop (RobotState, ping-pong/2)", h.p50, h.p99,
              h.max);
  for (const auto& [name, v] : {std::pair<const char*, const std::vector<double>*>{
                                    "  write() (serialize, send, bookkeeping)", &hop.write_us},
                                {"  write() called -> reader's loop awake", &hop.delivery_us},
                                {"  take() (deserialize included)", &hop.take_us}}) {
    const auto st = stats(*v);
    std::printf("%-44s %10.1f %10.1f %10.1f\n", name, st.p50, st.p99, st.max);
  }
  std::printf("%-44s %10.2f (mean, no DDS)\n", "  serialize RobotState", hop.serialize_us);
  std::printf("%-44s %10.2f (mean, no DDS)\n", "  deserialize RobotState", hop.deserialize_us);
  std::printf("%-44s %10.1f (ping) + %.1f (pong), every thread, /proc\n",
              "CPU per round trip (2 samples) [us]", hop.ping_cpu_us, hop.pong_cpu_us);
  std::printf("%-44s %10.1f %10.1f %10.1f\n", "chain RobotState(k) -> JointCommand(k)", c.p50, c.p99, c.max);
  std::printf("chain throughput in lockstep: %.0f ticks/s over %d ticks (5 processes, 5 hops per tick)\n",
              ch.ticks_per_s, ticks);
  if (ch.services_step_p50_us >= 0) {
    const double bound = 5 * h.p50 + ch.services_step_p50_us;
    std::printf(
        "latency bound: 5 hops x %.1f + services' steps %.1f = %.1f us; x1.5 = %.1f us; chain p50 %.1f us "
        "(%s)\n",
        h.p50, ch.services_step_p50_us, bound, 1.5 * bound, c.p50, c.p50 <= 1.5 * bound ? "within" : "ABOVE");
  } else {
    std::printf("latency bound: a service's health report is missing\n");
  }
  return 0;
}
