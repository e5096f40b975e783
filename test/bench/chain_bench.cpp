// Benchmark (not a test): raw Fast DDS one-hop latency between two processes (ping-pong) and the full
// six-process chain's per-tick latency and ticks/s in lockstep, printed side by side.
//
//   chain_bench [--ticks N] [--pings N]
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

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
  auto q = [&](double f) { return v[std::min(v.size() - 1, static_cast<std::size_t>(f * (v.size() - 1) + 0.5))]; };
  return {q(0.5), q(0.99), v.back()};
}

int domain() { return 200 + static_cast<int>(getpid() % 30); }

void pongProcess(int d) {
  toro::dds::Participant p("bench_pong", d);
  toro::dds::Notifier wake;
  auto r = p.makeReader<toro::msg::RobotState>("bench/ping", "lockstep.periodic", &wake);
  auto w = p.makeWriter<toro::msg::RobotState>("bench/pong", "lockstep.periodic");
  toro::msg::RobotState s;
  const auto end = std::chrono::steady_clock::now() + 120s;
  while (std::chrono::steady_clock::now() < end) {
    wake.waitFor(100ms);
    while (r->take(s)) {
      if (s.header().tick() == UINT64_MAX) _exit(0);
      w->write(s);
    }
  }
  _exit(1);
}

std::vector<double> pingPong(int pings) {
  const int d = domain();
  const pid_t child = fork();
  if (child == 0) pongProcess(d);
  std::vector<double> one_hop_us;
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
    for (int i = 0; i < pings + 200; ++i) {
      s.header().tick(static_cast<std::uint64_t>(i));
      const auto t0 = monotonicNs();
      w->write(s);
      bool got = false;
      while (!got) {
        wake.waitFor(1s);
        while (r->take(in)) got |= in.header().tick() == static_cast<std::uint64_t>(i);
        if (monotonicNs() - t0 > 2'000'000'000) break;
      }
      if (got && i >= 200) one_hop_us.push_back((monotonicNs() - t0) * 1e-3 / 2.0);
    }
    s.header().tick(UINT64_MAX);
    w->write(s);
    std::this_thread::sleep_for(100ms);
  }
  waitpid(child, nullptr, 0);
  return one_hop_us;
}

struct ChainResult {
  std::vector<double> state_to_command_us;
  double ticks_per_s = 0;
};

ChainResult chain(int ticks) {
  const int d = domain() + 1;
  const std::string bin = TORO_BENCH_BIN_DIR;
  const std::string run_dir = std::filesystem::temp_directory_path() / ("toro_chain_bench_" + std::to_string(getpid()));
  std::filesystem::create_directories(run_dir);
  ChainResult res;
  toro::dds::Participant p("chain_bench", d);
  toro::dds::Notifier wake;
  auto r = p.makeReader<toro::msg::JointCommand>(toro::dds::topics::kJointCommand, "lockstep.periodic", &wake);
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
  const std::vector<std::string> common{"--domain", std::to_string(d), "--mode", "lockstep", "--run-dir", run_dir};
  for (const char* s : {"state_estimator", "dcm_planner", "cam_optimizer", "wbc"}) spawn(s, common);
  std::this_thread::sleep_for(500ms);
  auto bridge_args = common;
  bridge_args.insert(bridge_args.end(), {"--ticks", std::to_string(ticks)});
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
      if (c.header().tick() >= 100) res.state_to_command_us.push_back((now - c.header().bridge_stamp_ns()) * 1e-3);
    }
  }
  res.ticks_per_s = (last_tick - first_tick) / ((t_last - t_first) * 1e-9);
  int status = 0;
  waitpid(pids.back(), &status, 0);
  for (std::size_t i = 0; i + 1 < pids.size(); ++i) kill(pids[i], SIGINT);
  for (std::size_t i = 0; i + 1 < pids.size(); ++i) waitpid(pids[i], &status, 0);
  std::filesystem::remove_all(run_dir);
  return res;
}

}  // namespace

int main(int argc, char** argv) {
  int ticks = 5000, pings = 2000;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--ticks")) ticks = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--pings")) pings = std::atoi(argv[i + 1]);
    else {
      std::cerr << "usage: chain_bench [--ticks N] [--pings N]\n";
      return 2;
    }
  }
  if (ticks < 200 || pings < 10) {
    std::cerr << "chain_bench: --ticks must be >= 200 and --pings >= 10\n";
    return 2;
  }
  const auto hop = pingPong(pings);
  const auto ch = chain(ticks);
  if (hop.empty() || ch.state_to_command_us.empty()) {
    std::cerr << "chain_bench: no samples (discovery failed?)\n";
    return 1;
  }
  const auto h = stats(hop), c = stats(ch.state_to_command_us);
  std::printf("%-44s %10s %10s %10s\n", "", "p50 [us]", "p99 [us]", "max [us]");
  std::printf("%-44s %10.1f %10.1f %10.1f\n", "Fast DDS one hop (RobotState, ping-pong/2)", h.p50, h.p99, h.max);
  std::printf("%-44s %10.1f %10.1f %10.1f\n", "chain RobotState(k) -> JointCommand(k)", c.p50, c.p99, c.max);
  std::printf("chain throughput in lockstep: %.0f ticks/s over %d ticks (5 processes, 5 hops per tick)\n",
              ch.ticks_per_s, ticks);
  return 0;
}
