// toro_topic: look at the running system from the outside.
//
//   toro_topic list    [--wait S]                 topics with type names, writers/readers and their QoS
//   toro_topic echo    TOPIC [--count N]          print samples
//   toro_topic hz      TOPIC [--duration S]       sample rate and tick rate
//   toro_topic latency [--duration S]             per-stage latency from the header stamps (p50/p99/max)
//   toro_topic health  [--duration S]             per-process state, ticks, deadline misses per topic
//   toro_topic request COMMAND [--target P] ...   send an operator request (start_standup, stop, safe_mode,
//                                                 rearm, push)
// The domain comes from --domain or TORO_DOMAIN_ID, QoS from --qos or FASTRTPS_DEFAULT_PROFILES_FILE. On
// a secured stack (--set security=on) --security names the operator identity (<security_dir>/operator),
// else TORO_DDS_SECURITY_DIR; without one toro_topic is refused by every secured process and sees nothing.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "print.hpp"
#include "toro/core/enum_table.hpp"
#include "toro/core/node_options.hpp"
#include "toro/core/shutdown.hpp"
#include "toro/core/time.hpp"
#include "toro/dds/types.hpp"

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;
using namespace std::chrono_literals;

namespace {

using namespace toro;

struct EndpointInfo {
  std::string topic, type, process, kind, reliability, durability;
  double deadline_ms = -1;  // < 0: infinite
};

double toMs(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return -1;
  return d.seconds * 1e3 + d.nanosec * 1e-6;
}

class DiscoveryListener final : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(fdds::DomainParticipant*, frtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> l(m_);
    names_[prefix(info.info.m_guid.guidPrefix)] = info.info.m_participantName.to_string();
  }
  void on_publisher_discovery(fdds::DomainParticipant*, frtps::WriterDiscoveryInfo&& info) override {
    if (info.status != frtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    add(info.info, "writer");
  }
  void on_subscriber_discovery(fdds::DomainParticipant*, frtps::ReaderDiscoveryInfo&& info) override {
    if (info.status != frtps::ReaderDiscoveryInfo::DISCOVERED_READER) return;
    add(info.info, "reader");
  }
  std::vector<EndpointInfo> endpoints() {
    std::lock_guard<std::mutex> l(m_);
    auto v = endpoints_;
    for (auto& e : v) {
      auto it = names_.find(e.process);
      if (it != names_.end()) e.process = it->second;
    }
    return v;
  }

 private:
  // A discovered writer or reader (WriterProxyData / ReaderProxyData: the same accessors).
  template <class ProxyData>
  void add(const ProxyData& d, const char* kind) {
    EndpointInfo e{d.topicName().to_string(),
                   d.typeName().to_string(),
                   prefix(d.guid().guidPrefix),
                   kind,
                   d.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS ? "reliable" : "best_effort",
                   durability(d.m_qos.m_durability.kind),
                   toMs(d.m_qos.m_deadline.period)};
    std::lock_guard<std::mutex> l(m_);
    endpoints_.push_back(e);
  }

  static std::string prefix(const frtps::GuidPrefix_t& p) {
    std::ostringstream s;
    s << p;
    return s.str();
  }
  static std::string durability(fdds::DurabilityQosPolicyKind k) {
    return core::enumEntry<fdds::PERSISTENT_DURABILITY_QOS>(
        k, {"volatile", "transient_local", "transient", "persistent"}, "persistent");
  }
  std::mutex m_;
  std::map<std::string, std::string> names_;
  std::vector<EndpointInfo> endpoints_;
};

int cmdList(int domain, const std::string& qos, const std::optional<std::string>& security, double wait_s) {
  DiscoveryListener listener;
  dds::Participant p("toro_topic", domain, qos, &listener, security);
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(wait_s * 1000)));
  auto eps = listener.endpoints();
  std::sort(eps.begin(), eps.end(), [](const auto& a, const auto& b) {
    return std::tie(a.topic, a.kind, a.process) < std::tie(b.topic, b.kind, b.process);
  });
  std::set<std::string> topics;
  for (const auto& e : eps) topics.insert(e.topic);
  std::cout << "domain " << domain << ": " << topics.size() << " topics, " << eps.size() << " endpoints\n";
  std::cout << std::left << std::setw(24) << "TOPIC" << std::setw(30) << "TYPE" << std::setw(8) << "ROLE"
            << std::setw(18) << "PROCESS" << std::setw(12) << "DEADLINE" << std::setw(13) << "RELIABILITY"
            << "DURABILITY\n";
  for (const auto& e : eps) {
    std::ostringstream dl;
    if (e.deadline_ms < 0)
      dl << "inf";
    else
      dl << e.deadline_ms << " ms";
    std::cout << std::left << std::setw(24) << e.topic << std::setw(30) << e.type << std::setw(8) << e.kind
              << std::setw(18) << e.process << std::setw(12) << dl.str() << std::setw(13) << e.reliability
              << e.durability << "\n";
  }
  return eps.empty() ? 3 : 0;
}

const char* readerProfile(const std::string& topic) {
  if (topic == dds::topics::kProcessHealth) return dds::kHealthProfile;
  if (topic == dds::topics::kOperatorRequest) return dds::kOperatorProfile;
  return nullptr;  // periodic: the mode decides
}

template <class Msg>
int echo(dds::Participant& p, const std::string& topic, const char* profile, int count, double timeout_s) {
  dds::Notifier wake;
  auto r = p.makeReader<Msg>(topic, profile, &wake);
  Msg s;
  int n = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!shutdownRequested() && (count <= 0 || n < count) && std::chrono::steady_clock::now() < end) {
    wake.waitFor(50ms);
    while (r->take(s) && (count <= 0 || n < count)) {
      topic_tool::print(std::cout, s);
      std::cout << "---\n";
      ++n;
    }
  }
  return n > 0 ? 0 : 3;
}

template <class Msg>
std::uint64_t tickOf(const Msg& s) {
  if constexpr (requires { s.header(); })
    return s.header().tick();
  else
    return 0;
}

template <class Msg>
int hz(dds::Participant& p, const std::string& topic, const char* profile, double duration_s) {
  dds::Notifier wake;
  auto r = p.makeReader<Msg>(topic, profile, &wake);
  Msg s;
  std::uint64_t n = 0, first_tick = 0, last_tick = 0;
  std::int64_t t_first = 0, t_last = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
  while (!shutdownRequested() && std::chrono::steady_clock::now() < end) {
    wake.waitFor(50ms);
    while (r->take(s)) {
      const auto now = monotonicNs();
      if (n == 0) {
        t_first = now;
        first_tick = tickOf(s);
      }
      t_last = now;
      last_tick = tickOf(s);
      ++n;
    }
  }
  if (n < 2) {
    std::cout << topic << ": " << n << " samples in " << duration_s << " s\n";
    return 3;
  }
  const double dt = (t_last - t_first) * 1e-9;
  std::cout << topic << ": " << n << " samples, " << std::fixed << std::setprecision(1) << (n - 1) / dt
            << " samples/s, " << (last_tick - first_tick) / dt
            << " ticks/s, deadline misses seen by this reader: " << r->stats().deadline_missed.load() << "\n";
  return 0;
}

using Dispatch = std::function<int(dds::Participant&, const std::string&, const char*)>;

template <template <class> class F, class... A>
int dispatch(dds::Participant& p, const std::string& topic, const std::string& mode_profile, A... args) {
  const char* profile = readerProfile(topic);
  if (profile == nullptr) profile = mode_profile.c_str();
  if (topic == dds::topics::kRobotState) return F<msg::RobotState>::run(p, topic, profile, args...);
  if (topic == dds::topics::kGroundTruth) return F<msg::GroundTruth>::run(p, topic, profile, args...);
  if (topic == dds::topics::kEstimatedState) return F<msg::EstimatedState>::run(p, topic, profile, args...);
  if (topic == dds::topics::kPlannerCommand) return F<msg::PlannerCommand>::run(p, topic, profile, args...);
  if (topic == dds::topics::kMotionCommand) return F<msg::MotionCommand>::run(p, topic, profile, args...);
  if (topic == dds::topics::kJointCommand) return F<msg::JointCommand>::run(p, topic, profile, args...);
  if (topic == dds::topics::kWbcStatus) return F<msg::WbcStatus>::run(p, topic, profile, args...);
  if (topic == dds::topics::kOperatorRequest) return F<msg::OperatorRequest>::run(p, topic, profile, args...);
  if (topic == dds::topics::kProcessHealth) return F<msg::ProcessHealth>::run(p, topic, profile, args...);
  std::cerr << "toro_topic: unknown topic '" << topic << "' (see `toro_topic list`)\n";
  return 2;
}
template <class Msg>
struct EchoF {
  static int run(dds::Participant& p, const std::string& t, const char* prof, int count, double timeout) {
    return echo<Msg>(p, t, prof, count, timeout);
  }
};
template <class Msg>
struct HzF {
  static int run(dds::Participant& p, const std::string& t, const char* prof, double duration) {
    return hz<Msg>(p, t, prof, duration);
  }
};

struct LatencySeries {
  std::vector<double> us;
  void add(std::int64_t ns) { us.push_back(ns * 1e-3); }
  std::string summary() {
    if (us.empty()) return "no samples";
    std::sort(us.begin(), us.end());
    auto q = [&](double f) {
      return us[std::min(us.size() - 1, static_cast<std::size_t>(f * (us.size() - 1) + 0.5))];
    };
    std::ostringstream s;
    s << std::fixed << std::setprecision(1) << "n=" << us.size() << " p50=" << q(0.5) << " us p99=" << q(0.99)
      << " us max=" << us.back() << " us";
    return s.str();
  }
};

int cmdLatency(dds::Participant& p, const std::string& profile, double duration_s) {
  dds::Notifier wake;
  auto est = p.makeReader<msg::EstimatedState>(dds::topics::kEstimatedState, profile, &wake);
  auto plan = p.makeReader<msg::PlannerCommand>(dds::topics::kPlannerCommand, profile, &wake);
  auto motion = p.makeReader<msg::MotionCommand>(dds::topics::kMotionCommand, profile, &wake);
  auto cmd = p.makeReader<msg::JointCommand>(dds::topics::kJointCommand, profile, &wake);
  msg::EstimatedState e;
  msg::PlannerCommand pc;
  msg::MotionCommand mc;
  msg::JointCommand jc;
  LatencySeries le, lp, lm, lj, lrecv;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
  while (!shutdownRequested() && std::chrono::steady_clock::now() < end) {
    wake.waitFor(50ms);
    while (est->take(e)) le.add(e.header().source_stamp_ns() - e.header().bridge_stamp_ns());
    while (plan->take(pc)) lp.add(pc.header().source_stamp_ns() - pc.header().bridge_stamp_ns());
    while (motion->take(mc)) lm.add(mc.header().source_stamp_ns() - mc.header().bridge_stamp_ns());
    while (cmd->take(jc)) {
      lj.add(jc.header().source_stamp_ns() - jc.header().bridge_stamp_ns());
      lrecv.add(monotonicNs() - jc.header().bridge_stamp_ns());
    }
  }
  std::cout
      << "latency from the bridge's RobotState stamp to each stage's publish (same-host monotonic clock):\n"
      << "  state_estimator  " << le.summary() << "\n  dcm_planner      " << lp.summary()
      << "\n  cam_optimizer    " << lm.summary() << "\n  wbc (state->torque) " << lj.summary()
      << "\n  JointCommand received here " << lrecv.summary() << "\n";
  return lj.us.empty() ? 3 : 0;
}

int cmdHealth(dds::Participant& p, double duration_s) {
  dds::Notifier wake;
  auto r = p.makeReader<msg::ProcessHealth>(dds::topics::kProcessHealth, dds::kHealthProfile, &wake);
  std::map<std::string, msg::ProcessHealth> latest;
  msg::ProcessHealth h;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
  while (!shutdownRequested() && std::chrono::steady_clock::now() < end) {
    wake.waitFor(50ms);
    while (r->take(h)) latest[h.process().to_string()] = h;
  }
  static const char* states[] = {"starting", "running", "degraded", "safe", "stopping"};
  for (auto& [name, s] : latest) {
    std::uint32_t misses = 0;
    for (const auto& t : s.topics()) misses += t.is_reader() ? t.deadline_missed() : 0;
    std::cout << std::left << std::setw(18) << name << std::setw(10) << states[std::min<int>(s.state(), 4)]
              << " pid " << std::setw(8) << s.pid() << " tick " << std::setw(9) << s.last_tick()
              << " reader deadline misses " << std::setw(5) << misses << " step p50 " << s.step_time_us_p50()
              << " us p99 " << s.step_time_us_p99() << " us  safe_reason " << s.safe_reason() << "  "
              << s.message().to_string() << "\n";
    for (const auto& t : s.topics()) {
      std::cout << "    " << std::setw(24) << t.topic().to_string() << (t.is_reader() ? "reader " : "writer ")
                << "samples " << std::setw(9) << t.samples() << " deadline_missed " << std::setw(5)
                << t.deadline_missed() << " liveliness_lost " << t.liveliness_lost() << " matched "
                << t.matched() << "\n";
    }
  }
  return latest.empty() ? 3 : 0;
}

int cmdRequest(dds::Participant& p, const std::string& command, const std::string& target,
               const std::string& body, const std::vector<double>& force, double duration,
               bool duration_given, int readers) {
  static const std::map<std::string, msg::OperatorCommand> kCommands = {
      {"start_standup", msg::OP_START_STANDUP},
      {"stop", msg::OP_STOP},
      {"safe_mode", msg::OP_SAFE_MODE},
      {"rearm", msg::OP_REARM},
      {"push", msg::OP_PUSH}};
  auto it = kCommands.find(command);
  if (it == kCommands.end()) {
    std::cerr << "toro_topic request: unknown command '" << command
              << "' (start_standup, stop, safe_mode, rearm, push)\n";
    return 2;
  }
  if (force.size() != 3 ||
      !std::all_of(force.begin(), force.end(), [](double f) { return std::isfinite(f); })) {
    std::cerr << "toro_topic request: --force needs three finite numbers [N]\n";
    return 2;
  }
  auto w = p.makeWriter<msg::OperatorRequest>(dds::topics::kOperatorRequest, dds::kOperatorProfile);
  // Wait until the set of matched processes stops growing (every process has one operator reader), or
  // until `readers` of them matched when given (sent at once then: scripts that know the stack).
  // Secured participants authenticate one after another, seconds apart on a loaded machine: a long
  // quiet window before taking the set as complete.
  const auto end = std::chrono::steady_clock::now() + 10s;
  int seen = 0;
  auto stable_since = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < end) {
    const int m = w->matched();
    if (readers > 0) {
      if (m >= readers) break;
    } else if (m != seen) {
      seen = m;
      stable_since = std::chrono::steady_clock::now();
    } else if (m > 0 && std::chrono::steady_clock::now() - stable_since > 1500ms) {
      break;
    }
    std::this_thread::sleep_for(10ms);
  }
  if (w->matched() == 0) {
    std::cerr << "toro_topic request: no process subscribes to operator requests on this domain\n";
    return 3;
  }
  if (w->matched() < readers) {
    std::cerr << "toro_topic request: " << w->matched() << " of the --readers " << readers
              << " processes subscribe to operator requests after 10 s; not sent\n";
    return 3;
  }
  msg::OperatorRequest r;
  r.sequence_number(static_cast<std::uint64_t>(monotonicNs()));
  r.command(it->second);
  r.target(target);
  r.body(body);
  r.force().x(force[0]);
  r.force().y(force[1]);
  r.force().z(force[2]);
  // The push duration default (0.1 s) belongs to pushes only: other requests carry what was given.
  r.duration(it->second == msg::OP_PUSH || duration_given ? duration : 0.0);
  w->write(r);
  std::this_thread::sleep_for(300ms);  // reliable delivery before the participant goes away
  std::cout << "sent " << command << " to " << (target.empty() ? "every process" : target) << " ("
            << w->matched() << " readers)\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  installShutdownHandlers();
  CLI::App app{"toro_topic: list, echo and measure toro-standup topics"};
  app.require_subcommand(1);
  std::optional<int> domain;
  std::string qos, mode = "lockstep";
  app.add_option("--domain", domain, "DDS domain (default: $TORO_DOMAIN_ID or 0)")->check(CLI::Range(0, 232));
  app.add_option("--qos", qos, "Fast DDS XML profiles file");
  app.add_option("--mode", mode, "QoS of the periodic topics to subscribe with")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  double wait_s = 2.0, duration_s = 3.0, timeout_s = 10.0, push_duration = 0.1;
  int count = 1;
  std::string topic, command, target, body;
  std::vector<double> force{0, 0, 0};
  auto* list = app.add_subcommand("list", "topics with types and QoS");
  list->add_option("--wait", wait_s, "discovery time [s]");
  auto* echo_cmd = app.add_subcommand("echo", "print samples");
  echo_cmd->add_option("topic", topic)->required();
  echo_cmd->add_option("--count", count, "samples to print (0: until Ctrl-C)");
  echo_cmd->add_option("--timeout", timeout_s, "give up after [s]");
  auto* hz_cmd = app.add_subcommand("hz", "sample and tick rate");
  hz_cmd->add_option("topic", topic)->required();
  hz_cmd->add_option("--duration", duration_s, "[s]");
  auto* lat = app.add_subcommand("latency", "per-stage latency from header stamps");
  std::optional<std::string> security;
  app.add_option("--security", security,
                 "DDS Security identity folder (the operator's: <security_dir>/operator; default "
                 "$TORO_DDS_SECURITY_DIR, none = open)");
  lat->add_option("--duration", duration_s, "[s]");
  auto* health = app.add_subcommand("health", "per-process health and deadline misses");
  health->add_option("--duration", duration_s, "[s]");
  auto* req = app.add_subcommand("request", "send an operator request");
  req->add_option("command", command, "start_standup | stop | safe_mode | rearm | push")->required();
  req->add_option("--target", target, "process name (default: all)");
  req->add_option("--body", body, "push: link name");
  req->add_option("--force", force, "push: force x y z [N] (world)")->expected(3);
  auto* duration_option = req->add_option("--duration", push_duration, "push: [s] (default 0.1)");
  int readers = 0;
  req->add_option("--readers", readers,
                  "send as soon as this many processes subscribe (default: once the set is stable 1.5 s)")
      ->check(CLI::Range(1, 64));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    const int d = domain ? *domain : domainFromEnvironment();
    const std::string profile =
        dds::periodicProfile(mode == "realtime" ? RunMode::kRealtime : RunMode::kLockstep);
    if (*list) return cmdList(d, qos, security, wait_s);
    dds::Participant p("toro_topic", d, qos, nullptr, security);
    if (*echo_cmd) return dispatch<EchoF>(p, topic, profile, count, timeout_s);
    if (*hz_cmd) return dispatch<HzF>(p, topic, profile, duration_s);
    if (*lat) return cmdLatency(p, profile, duration_s);
    if (*health) return cmdHealth(p, duration_s);
    if (*req)
      return cmdRequest(p, command, target, body, force, push_duration, duration_option->count() > 0,
                        readers);
  } catch (const std::exception& e) {
    std::cerr << "toro_topic: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
