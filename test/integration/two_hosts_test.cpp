// The stack split across two computers, as a robot team runs it: the robot's computer (sim_bridge and the
// Fast DDS Discovery Server) and the control PC (the four services), each a network namespace made by this
// test, joined by one link (a veth pair, 10.213.0.1 <-> 10.213.0.2), each side started by its own
// toro_launch (--set host=robot|control --set discovery=server). Discovery goes through the server only
// (no multicast, no initial peers) and data over UDPv4 only (no shared memory, which two namespaces could
// share), so every RobotState and JointCommand crosses the link: the test checks the link's byte counters.
// Tests: the chain stands 10 s across the link; with 0.2 ms +- 0.1 ms delay added to each direction it
// still stands (the latency it adds is printed); cutting the link puts the bridge in safe mode within one
// deadline, and nothing but the safe-mode damping is applied afterwards, even once the link is back.
// Skipped with a message where namespaces cannot be made (needs root or CAP_NET_ADMIN, iproute2).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/if.h>
#include <linux/if_tun.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <queue>
#include <random>
#include <thread>

#include "harness.hpp"
#include "toro/bridge/safety.hpp"
#include "toro/core/robot_layout.hpp"
#include "toro/core/time.hpp"

using namespace std::chrono_literals;
using namespace toro::test;
namespace fs = std::filesystem;

namespace {

constexpr const char* kRobotAddress = "10.213.0.1";
constexpr const char* kControlAddress = "10.213.0.2";
constexpr const char* kDiscoveryServer = "/usr/bin/fast-discovery-server";
// The link's delay in each direction: netem's "delay 0.2ms 0.1ms" (uniform in 0.1..0.3 ms).
constexpr int kDelayUs = 200, kJitterUs = 100;
// sim_bridge's lockstep command timeout (common/bridge/core.hpp) and the lockstep JointCommand deadline
// (dds::livenessBound of lockstep.periodic, common/dds).
constexpr double kCommandTimeoutS = 0.5, kLockstepDeadlineS = 1.0;
constexpr double kMaxSafeDamping = 200.0;  // CoreSettings::max_damping [N m s/rad]

std::string ipTool() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"})
    if (fs::exists(p)) return p;
  return "";
}

// Runs `cmd` through the shell, its output to `log`; returns its exit code.
int sh(const std::string& cmd, const std::string& log = "/dev/null") {
  const int rc = std::system((cmd + " >> " + log + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::uint64_t counter(const std::string& ns, const std::string& dev, const std::string& what) {
  const std::string out = "/tmp/toro2h_counter_" + std::to_string(getpid());
  std::remove(out.c_str());
  sh(ipTool() + " netns exec " + ns + " cat /sys/class/net/" + dev + "/statistics/" + what, out);
  const std::string text = readFile(out);
  std::remove(out.c_str());
  return std::strtoull(text.c_str(), nullptr, 10);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(
      std::min<double>(v.size() - 1, std::floor(p * static_cast<double>(v.size()))))];
}

// A userspace link with netem's delay, for kernels without sch_netem: a TUN device in each namespace
// and a thread that forwards every packet from one to the other after 0.2 ms +- 0.1 ms (uniform, like
// netem; a later packet may overtake an earlier one, as with netem). TEST FIXTURE.
class DelayRelay {
 public:
  DelayRelay(const std::string& ns_a, const std::string& dev_a, const std::string& ns_b,
             const std::string& dev_b) {
    fd_[0] = attach(ns_a, dev_a);
    fd_[1] = attach(ns_b, dev_b);
    if (fd_[0] >= 0 && fd_[1] >= 0) thread_ = std::thread([this] { run(); });
  }
  ~DelayRelay() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    for (int fd : fd_)
      if (fd >= 0) close(fd);
  }
  bool ok() const { return fd_[0] >= 0 && fd_[1] >= 0; }
  // How late the relay wrote packets after their due time [us] (its own cost on top of the delay); read
  // after the relay stopped.
  std::vector<double> stopAndGetLateness() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return late_us_;
  }

 private:
  struct Packet {
    std::int64_t due_ns;
    int to;
    std::vector<char> data;
    bool operator>(const Packet& o) const { return due_ns > o.due_ns; }
  };
  // Opens the TUN device `dev` (made by `ip tuntap add`) inside namespace `ns`; this thread only.
  static int attach(const std::string& ns, const std::string& dev) {
    int fd = -1;
    std::thread([&] {
      const int nsfd = open(("/run/netns/" + ns).c_str(), O_RDONLY);
      if (nsfd < 0 || setns(nsfd, CLONE_NEWNET) != 0) return;
      close(nsfd);
      const int t = open("/dev/net/tun", O_RDWR | O_NONBLOCK);
      if (t < 0) return;
      ifreq ifr{};
      ifr.ifr_flags = IFF_TUN | IFF_NO_PI;
      std::snprintf(ifr.ifr_name, IFNAMSIZ, "%s", dev.c_str());
      if (ioctl(t, TUNSETIFF, &ifr) != 0) {
        close(t);
        return;
      }
      fd = t;
    }).join();
    return fd;
  }
  void run() {
    prctl(PR_SET_TIMERSLACK, 1UL);
    std::mt19937 rng(1);
    std::uniform_int_distribution<int> delay_us(kDelayUs - kJitterUs, kDelayUs + kJitterUs);
    std::priority_queue<Packet, std::vector<Packet>, std::greater<>> queue;
    std::vector<char> buf(65536);
    pollfd fds[2] = {{fd_[0], POLLIN, 0}, {fd_[1], POLLIN, 0}};
    while (!stop_) {
      std::int64_t wait_ns = 20'000'000;
      if (!queue.empty()) wait_ns = std::max<std::int64_t>(0, queue.top().due_ns - toro::monotonicNs());
      const timespec timeout{static_cast<time_t>(wait_ns / 1'000'000'000),
                             static_cast<long>(wait_ns % 1'000'000'000)};
      ppoll(fds, 2, &timeout, nullptr);
      for (int side = 0; side < 2; ++side) {
        if (!(fds[side].revents & POLLIN)) continue;
        for (ssize_t n; (n = read(fd_[side], buf.data(), buf.size())) > 0;)
          queue.push({toro::monotonicNs() + delay_us(rng) * 1000LL, 1 - side,
                      std::vector<char>(buf.begin(), buf.begin() + n)});
      }
      for (const std::int64_t now = toro::monotonicNs(); !queue.empty() && queue.top().due_ns <= now;
           queue.pop()) {
        if (write(fd_[queue.top().to], queue.top().data.data(), queue.top().data.size()) > 0)
          late_us_.push_back(static_cast<double>(toro::monotonicNs() - queue.top().due_ns) / 1e3);
      }
    }
  }
  int fd_[2] = {-1, -1};
  std::atomic<bool> stop_{false};
  std::vector<double> late_us_;
  std::thread thread_;
};

enum class Link { kVeth, kDelayed };

// Two namespaces joined by one link; removes them (and whatever still runs in them) when destroyed.
class TwoHosts {
 public:
  TwoHosts(Link link, const std::string& log) : log_(log) {
    const std::string id = std::to_string(getpid());
    robot_ns_ = "toro2h_" + id + "_robot";
    control_ns_ = "toro2h_" + id + "_control";
    robot_dev_ = "t2h" + id + "r";
    control_dev_ = "t2h" + id + "c";
    const std::string ip = ipTool();
    if (ip.empty()) {
      error_ = "iproute2's ip is not installed (deploy/install_deps.sh)";
      return;
    }
    if (sh(ip + " netns add " + robot_ns_, log_) != 0 || sh(ip + " netns add " + control_ns_, log_) != 0) {
      error_ = "network namespaces cannot be made here (needs root or CAP_NET_ADMIN): " + readFile(log_);
      return;
    }
    made_ = true;
    for (const auto& ns : {robot_ns_, control_ns_}) sh(ip + " -n " + ns + " link set lo up", log_);
    if (link == Link::kDelayed && !netemAvailable()) {
      makeTunRelay();
      return;
    }
    const bool ok = sh(ip + " link add " + robot_dev_ + " type veth peer name " + control_dev_, log_) == 0 &&
                    sh(ip + " link set " + robot_dev_ + " netns " + robot_ns_, log_) == 0 &&
                    sh(ip + " link set " + control_dev_ + " netns " + control_ns_, log_) == 0 &&
                    configure(robot_ns_, robot_dev_, kRobotAddress, "/30") &&
                    configure(control_ns_, control_dev_, kControlAddress, "/30");
    if (!ok) error_ = "could not make the veth link: " + readFile(log_);
    if (ok && link == Link::kDelayed) {
      for (const auto& [ns, dev] : {std::pair{robot_ns_, robot_dev_}, std::pair{control_ns_, control_dev_}}) {
        if (sh(ip + " netns exec " + ns + " tc qdisc add dev " + dev + " root netem delay " +
                   std::to_string(kDelayUs) + "us " + std::to_string(kJitterUs) + "us",
               log_) != 0)
          error_ = "tc netem failed: " + readFile(log_);
      }
      how_ = "veth + tc netem delay 0.2ms 0.1ms on both ends";
    }
  }
  ~TwoHosts() {
    relay_.reset();
    if (!made_) return;
    // Whatever a failed test left in the namespaces (only this test's processes can be in them).
    for (const auto& ns : {robot_ns_, control_ns_}) {
      sh("for p in $(" + ipTool() + " netns pids " + ns + "); do kill -9 $p; done", log_);
      sh(ipTool() + " netns del " + ns, log_);
    }
    sh(ipTool() + " link del " + robot_dev_, log_);  // a TUN device not moved yet, normally gone already
  }
  const std::string& error() const { return error_; }
  const std::string& how() const { return how_; }
  const std::string& robotNs() const { return robot_ns_; }
  const std::string& controlNs() const { return control_ns_; }
  const std::string& robotDev() const { return robot_dev_; }
  // With the TUN relay: stops it and says how late it forwarded (its own cost on top of the delay).
  std::string stopRelay() {
    if (!relay_) return "";
    const auto late = relay_->stopAndGetLateness();
    char text[160];
    std::snprintf(text, sizeof text, "; the relay forwarded %zu packets, late by p50 %.0f us, p99 %.0f us",
                  late.size(), percentile(late, 0.5), percentile(late, 0.99));
    return text;
  }
  // Takes the robot's end of the link down (a cable pulled) or back up.
  bool setLink(bool up) {
    return sh(ipTool() + " -n " + robot_ns_ + " link set " + robot_dev_ + (up ? " up" : " down"), log_) == 0;
  }

  // toro_launch inside namespace `ns` with `args`.
  std::unique_ptr<Child> launch(const std::string& ns, const std::vector<std::string>& args,
                                const std::string& out) const {
    std::vector<std::string> a{"netns", "exec", ns, launcherExe()};
    a.insert(a.end(), args.begin(), args.end());
    return std::make_unique<Child>(ipTool(), a, out);
  }

 private:
  bool configure(const std::string& ns, const std::string& dev, const std::string& addr,
                 const std::string& mask) {
    return sh(ipTool() + " -n " + ns + " addr add " + addr + mask + " dev " + dev, log_) == 0 &&
           sh(ipTool() + " -n " + ns + " link set " + dev + " up", log_) == 0;
  }
  bool netemAvailable() {
    const bool ok =
        sh(ipTool() + " -n " + robot_ns_ + " link add t2hprobe type veth peer name t2hprobe2", log_) == 0 &&
        sh(ipTool() + " netns exec " + robot_ns_ + " tc qdisc add dev t2hprobe root netem delay 1ms", log_) ==
            0;
    sh(ipTool() + " -n " + robot_ns_ + " link del t2hprobe", log_);
    return ok;
  }
  void makeTunRelay() {
    const std::string ip = ipTool();
    bool ok = true;
    for (const auto& [ns, dev, addr, peer] :
         {std::tuple{robot_ns_, robot_dev_, kRobotAddress, kControlAddress},
          std::tuple{control_ns_, control_dev_, kControlAddress, kRobotAddress}}) {
      ok = ok && sh(ip + " tuntap add dev " + dev + " mode tun", log_) == 0 &&
           sh(ip + " link set " + dev + " netns " + ns, log_) == 0 &&
           configure(ns, dev, addr, std::string(" peer ") + peer);
    }
    if (ok) relay_ = std::make_unique<DelayRelay>(robot_ns_, robot_dev_, control_ns_, control_dev_);
    if (!ok || !relay_->ok()) error_ = "could not make the delayed TUN link: " + readFile(log_);
    how_ =
        "TUN pair + a userspace relay delaying each packet 0.2 ms +- 0.1 ms (this kernel has no sch_netem)";
  }

  std::string log_, robot_ns_, control_ns_, robot_dev_, control_dev_, error_, how_ = "veth";
  bool made_ = false;
  std::unique_ptr<DelayRelay> relay_;
};

std::vector<std::string> sideArgs(const std::string& host, const std::string& run_dir, int domain,
                                  int ticks) {
  return {"--profile",  repoDir() + "/deploy/profiles/toro.yaml",
          "--bin-dir",  binDir(),
          "--run-dir",  run_dir,
          "--domain",   std::to_string(domain),
          "--mode",     "lockstep",
          "--ticks",    std::to_string(ticks),
          "--scenario", "stand",
          "--set",      "host=" + host,
          "--set",      "discovery=server",
          "--set",      std::string("discovery_address=") + kRobotAddress};
}

// State -> torque latency [us] of the fresh commands after the first 200 ticks (discovery settling).
std::vector<double> latencies(const Recording& timing) {
  std::vector<double> v;
  for (std::size_t i = 200; i < timing.rows.size(); ++i)
    if (timing.at(i, "fresh_command") > 0 && timing.at(i, "latency_us") >= 0)
      v.push_back(timing.at(i, "latency_us"));
  return v;
}

class TwoHostsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kDiscoveryServer))
      GTEST_SKIP() << kDiscoveryServer << " is missing (Debian's fastdds-tools)";
  }
  // Both sides of a lockstep standing run of `ticks` over `link`; the robot side ends it.
  struct SplitRun {
    std::string robot_dir, control_dir, how;
    Recording bridge, timing;
    std::uint64_t link_rx_bytes = 0, link_tx_bytes = 0;
  };
  SplitRun runStanding(const std::string& name, Link link, int ticks) {
    SplitRun r;
    const std::string dir = freshDir(name);
    r.robot_dir = dir + "/robot";
    r.control_dir = dir + "/control";
    TwoHosts hosts(link, dir + "/net.log");
    if (!hosts.error().empty()) {
      if (hosts.error().rfind("network namespaces cannot", 0) == 0) {
        [&] { GTEST_SKIP() << hosts.error(); }();  // (GTEST_SKIP returns: not from this function)
      } else {
        ADD_FAILURE() << hosts.error();
      }
      return r;
    }
    r.how = hosts.how();
    const int domain = uniqueDomain(90);
    auto control =
        hosts.launch(hosts.controlNs(), sideArgs("control", r.control_dir, domain, 0), dir + "/control.out");
    auto robot =
        hosts.launch(hosts.robotNs(), sideArgs("robot", r.robot_dir, domain, ticks), dir + "/robot.out");
    const auto robot_rc = robot->wait(120s);
    r.link_rx_bytes = counter(hosts.robotNs(), hosts.robotDev(), "rx_bytes");
    r.link_tx_bytes = counter(hosts.robotNs(), hosts.robotDev(), "tx_bytes");
    control->signal(SIGINT);
    const auto control_rc = control->wait(30s);
    r.how += hosts.stopRelay();
    EXPECT_EQ(robot_rc.value_or(-1), 0) << readFile(dir + "/robot.out");
    EXPECT_EQ(control_rc.value_or(-1), 130)
        << "the control PC's launcher, stopped by SIGINT: " << readFile(dir + "/control.out");
    r.bridge = readRecording(r.robot_dir + "/recording/bridge.csv");
    r.timing = readRecording(r.robot_dir + "/recording/bridge_timing.csv");
    return r;
  }
  // The robot stood through the run: every tick recorded, no safe mode, the pelvis never dropped.
  void expectStood(const SplitRun& r, int ticks) {
    ASSERT_EQ(r.bridge.rows.size(), static_cast<std::size_t>(ticks)) << r.robot_dir;
    const double z0 = r.bridge.at(0, "gt_base_z");
    double zmin = z0;
    std::size_t safe_rows = 0;
    for (std::size_t i = 0; i < r.bridge.rows.size(); ++i) {
      zmin = std::min(zmin, r.bridge.at(i, "gt_base_z"));
      safe_rows += r.bridge.at(i, "safe_reason") != 0.0;
    }
    EXPECT_GT(zmin, z0 - 0.05) << "the pelvis dropped " << z0 - zmin << " m (" << r.robot_dir << ")";
    EXPECT_EQ(safe_rows, 0u) << r.robot_dir;
    const auto bridge = readHealthReport(r.robot_dir, "sim_bridge");
    const auto wbc = readHealthReport(r.control_dir, "wbc");
    ASSERT_TRUE(bridge.found && wbc.found) << r.robot_dir << " " << r.control_dir;
    EXPECT_EQ(bridge.safe_reason, 0u) << bridge.message;
    // Every command but the answer to the last state (kLockstepCommandDelay) was taken, less at most one
    // per re-sent state: across the link a (best-effort) answer can go out before the bridge's reader
    // has matched the wbc's writer and reach nobody; the bridge then re-sends the state after 100 ms and
    // takes the answer to that (seen 1 run in 6 on the delayed link: 5001 states for 5000 ticks, 5001
    // commands written, 4999 taken).
    const std::uint64_t taken = bridge.readers.at("toro/joint_command").samples;
    const std::uint64_t written = wbc.writers.at("toro/joint_command").samples;
    const std::uint64_t states = bridge.writers.at("toro/robot_state").samples;
    ASSERT_GE(states, static_cast<std::uint64_t>(ticks)) << "a state per tick";
    const std::uint64_t resent = states - static_cast<std::uint64_t>(ticks);
    EXPECT_GE(written, taken + kLockstepCommandDelay) << "taken " << taken << ", written " << written;
    EXPECT_LE(written, taken + kLockstepCommandDelay + resent)
        << "taken " << taken << ", written " << written << ", states re-sent " << resent;
    // Every RobotState left and every JointCommand arrived over the link (UDP, no shared memory): at least
    // the two messages' payloads per tick (27 joints x 4 doubles out, 27 x 2 back).
    EXPECT_GT(r.link_tx_bytes, static_cast<std::uint64_t>(ticks) * 27 * 4 * 8)
        << "RobotState did not cross the link";
    EXPECT_GT(r.link_rx_bytes, static_cast<std::uint64_t>(ticks) * 27 * 2 * 8)
        << "JointCommand did not cross the link";
  }
  static void print(const std::string& what, const SplitRun& r) {
    const auto l = latencies(r.timing);
    const double wall = r.timing.rows.empty()
                            ? 0.0
                            : r.timing.at(r.timing.rows.size() - 1, "wall_s") - r.timing.at(0, "wall_s");
    std::printf(
        "[two hosts] %s (%s): state -> torque latency p50 %.0f us, p99 %.0f us over %zu ticks; %.0f ticks/s; "
        "link robot->control %.1f MB, control->robot %.1f MB\n",
        what.c_str(), r.how.c_str(), percentile(l, 0.5), percentile(l, 0.99), l.size(),
        wall > 0 ? static_cast<double>(r.timing.rows.size()) / wall : 0.0,
        static_cast<double>(r.link_tx_bytes) / 1e6, static_cast<double>(r.link_rx_bytes) / 1e6);
    ::testing::Test::RecordProperty(what + "_latency_p50_us", std::to_string(percentile(l, 0.5)));
    ::testing::Test::RecordProperty(what + "_latency_p99_us", std::to_string(percentile(l, 0.99)));
  }

  // The standing demo over `link` for `ticks`: it stands, and its figures are printed as `what`.
  void standsAcross(const std::string& name, Link link, int ticks, const std::string& what) {
    const SplitRun r = runStanding(name, link, ticks);
    if (IsSkipped() || HasFailure()) return;
    expectStood(r, ticks);
    print(what, r);
  }
};

// The standing demo (lockstep, Bullet) stands 10 s with the bridge and the services on two hosts.
TEST_F(TwoHostsTest, StandsAcrossTheLink) {
  standsAcross("two_hosts_stand", Link::kVeth, 10000, "link");
}

// The same with 0.2 ms +- 0.1 ms added to each direction of the link (netem, or the TUN relay where the
// kernel has no netem): it still stands. The link's byte counters (expectStood) show that every state and
// command went through the delayed devices; the latency it adds is printed (compare with the test above).
TEST_F(TwoHostsTest, StandsWithTheLinkDelayed) {
  standsAcross("two_hosts_delay", Link::kDelayed, 5000, "delayed_link");
}

// A duration in ms from the environment variable `name` (a campaign's knob), else `fallback`.
std::chrono::milliseconds envMs(const char* name, std::chrono::milliseconds fallback) {
  const auto ms = envNumber(name, 0, 600'000);
  return ms ? std::chrono::milliseconds(std::llround(*ms)) : fallback;
}

// Cutting the link while standing: the bridge goes to safe mode within one lockstep JointCommand deadline
// (its command timeout, 0.5 s, fires first) and applies only its safe-mode damping from then on, also once
// the link is back and the controllers' commands arrive again (the latch holds until an operator re-arm).
TEST_F(TwoHostsTest, CuttingTheLinkPutsTheBridgeInSafeMode) {
  const std::string dir = freshDir("two_hosts_cut");
  TwoHosts hosts(Link::kVeth, dir + "/net.log");
  if (hosts.error().rfind("network namespaces cannot", 0) == 0) GTEST_SKIP() << hosts.error();
  ASSERT_TRUE(hosts.error().empty()) << hosts.error();
  const int domain = uniqueDomain(91);
  auto control =
      hosts.launch(hosts.controlNs(), sideArgs("control", dir + "/control", domain, 0), dir + "/control.out");
  auto robot =
      hosts.launch(hosts.robotNs(), sideArgs("robot", dir + "/robot", domain, 0), dir + "/robot.out");
  // Standing: wait until commands flow over the link at the chain's rate.
  std::uint64_t rx = 0;
  for (int i = 0; i < 300 && rx < 2'000'000; ++i) {
    std::this_thread::sleep_for(100ms);
    rx = counter(hosts.robotNs(), hosts.robotDev(), "rx_bytes");
  }
  ASSERT_GE(rx, 2'000'000u) << "the chain did not start across the link: " << readFile(dir + "/robot.out");
  std::this_thread::sleep_for(1s);
  ASSERT_TRUE(hosts.setLink(false));
  // 1 s: the bridge trips at 0.5 s, and no participant's lease (2 s, announced every 0.5 s) can run out,
  // so every match survives. Cuts of 1.5-2.1 s (lease minus up to one announcement period) expire only
  // some leases, and then Fast DDS 2.9.1's discovery server can leave the two sides unmatched for good
  // (test/campaigns/link_cut_sweep.sh, whose knobs TORO_LINK_CUT_MS/TORO_LINK_BACK_MS are; results in
  // deploy/profiles/README.md, "Two hosts").
  std::this_thread::sleep_for(envMs("TORO_LINK_CUT_MS", 1000ms));
  ASSERT_TRUE(hosts.setLink(true));
  std::this_thread::sleep_for(envMs("TORO_LINK_BACK_MS", 3000ms));
  robot->signal(SIGINT);
  const auto robot_rc = robot->wait(30s);
  control->signal(SIGINT);
  const auto control_rc = control->wait(30s);
  EXPECT_EQ(robot_rc.value_or(-1), 130) << readFile(dir + "/robot.out");
  EXPECT_EQ(control_rc.value_or(-1), 130) << readFile(dir + "/control.out");

  const auto bridge = readRecording(dir + "/robot/recording/bridge.csv");
  const auto timing = readRecording(dir + "/robot/recording/bridge_timing.csv");
  ASSERT_EQ(bridge.rows.size(), timing.rows.size());
  std::size_t trip = 0;
  while (trip < bridge.rows.size() && bridge.at(trip, "safe_reason") == 0.0) ++trip;
  ASSERT_LT(trip, bridge.rows.size()) << "the bridge never went to safe mode";
  ASSERT_GT(trip, 1000u) << "safe mode before the link was cut";
  // From the last command taken (the link was cut after it arrived) to the safe-mode tick.
  const double reaction_s = timing.at(trip, "wall_s") - timing.at(trip - 1, "wall_s");
  EXPECT_EQ(static_cast<unsigned>(bridge.at(trip, "safe_reason")),
            static_cast<unsigned>(toro::bridge::kSafeCommandTimeout))
      << "expected the command timeout alone";
  EXPECT_GE(reaction_s, kCommandTimeoutS);
  EXPECT_LT(reaction_s, kLockstepDeadlineS) << "safe mode later than one JointCommand deadline";
  // Afterwards: safe mode on every tick, and only damping (opposing the joint velocity, at most the
  // largest damping gain), never the controllers' torques.
  std::size_t not_safe = 0, not_damping = 0, fresh_after = 0;
  double back_s = -1;  // from the trip to the first command after it
  for (std::size_t i = trip; i < bridge.rows.size(); ++i) {
    not_safe += bridge.at(i, "safe_reason") == 0.0;
    const bool fresh = timing.at(i, "fresh_command") > 0;
    if (fresh && fresh_after == 0) back_s = timing.at(i, "wall_s") - timing.at(trip, "wall_s");
    fresh_after += fresh;
    for (const auto joint : toro::kJointNames) {
      const double tau = bridge.at(i, "tau_applied_" + std::string(joint));
      const double qd = bridge.at(i, "qd_" + std::string(joint));
      not_damping += tau * qd > 1e-12 || std::abs(tau) > kMaxSafeDamping * std::abs(qd) + 1e-9;
    }
  }
  EXPECT_EQ(not_safe, 0u);
  EXPECT_EQ(not_damping, 0u) << "a torque other than the safe-mode damping was applied after the cut";
  EXPECT_GT(fresh_after, 100u)
      << "the commands did not come back with the link (the latch was not put to the test)";
  std::printf(
      "[two hosts] link cut: safe mode %.0f ms after the last command (command timeout %.0f ms, "
      "deadline %.0f ms); %zu ticks after it, %zu with the controllers' commands back (the first %.0f ms "
      "after the trip), all damping only\n",
      reaction_s * 1e3, kCommandTimeoutS * 1e3, kLockstepDeadlineS * 1e3, bridge.rows.size() - trip,
      fresh_after, back_s * 1e3);
  RecordProperty("link_cut_to_safe_ms", std::to_string(reaction_s * 1e3));
}

}  // namespace
