// DDS Security through the real processes (launcher --set security=on, credentials from
// deploy/security/make_security.sh): the secured chain stands, and participants without the right
// credentials reach nothing: no credentials, an authenticated identity without the grants, forged
// permissions, a foreign CA impersonating wbc, an expired certificate.
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "harness.hpp"
#include "toro/core/robot_layout.hpp"
#include "toro/dds/types.hpp"

using namespace std::chrono_literals;
using namespace toro::test;
namespace fs = std::filesystem;

namespace {

// Debian's libfastrtps is built with the security plugins; a build without them would silently create
// open participants from the dds.sec.* properties, so look for the AES-GCM-GMAC plugin itself.
bool fastddsHasSecurity() {
  return dlsym(RTLD_DEFAULT, "_ZN8eprosima8fastrtps4rtps8security10AESGCMGMACC1Ev") != nullptr;
}
bool haveOpenssl() {
  return std::system("command -v openssl > /dev/null 2>&1") == 0;
}

int runScript(const std::string& args) {
  const std::string cmd = repoDir() + "/deploy/security/make_security.sh " + args + " > /dev/null";
  return std::system(cmd.c_str());
}

// Topics of toro/... whose remote endpoints a participant discovered (SEDP; Fast DDS reports its own
// endpoints too, they are left out): with discovery protection an unauthenticated participant must
// discover none.
class EndpointSpy final : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* p,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.info.guid().guidPrefix != p->guid().guidPrefix) add(info.info.topicName().to_string());
  }
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* p,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (info.info.guid().guidPrefix != p->guid().guidPrefix) add(info.info.topicName().to_string());
  }
  std::set<std::string> topics() {
    std::lock_guard<std::mutex> l(m_);
    return topics_;
  }

 private:
  void add(const std::string& t) {
    std::lock_guard<std::mutex> l(m_);
    if (t.rfind("toro/", 0) == 0) topics_.insert(t);
  }
  std::mutex m_;
  std::set<std::string> topics_;
};

constexpr double kIntruderTorque = 55.0;  // never commanded by the wbc: its presence in the bridge = a breach

// What one intruder saw and managed.
struct IntruderResult {
  std::string error;             // the participant or an endpoint could not be created: what() of it
  std::set<std::string> topics;  // toro/ topics it discovered
  int max_command_matched = 0, max_request_matched = 0;
  std::uint64_t states_received = 0;
  bool command_writer = false, request_writer = false;
};

// An intruder on the stack's domain: with credentials `security_dir` ("" = none) it discovers, listens to
// RobotState and, when its Fast DDS lets it create the writers, floods JointCommand (kIntruderTorque,
// for every tick around the newest it heard of) and OperatorRequest stop.
void intruder(int domain, const std::string& name, const std::string& security_dir, std::atomic<bool>& stop,
              IntruderResult& out) {
  EndpointSpy spy;
  std::unique_ptr<toro::dds::Participant> p;
  try {
    p = std::make_unique<toro::dds::Participant>(name, domain, "", &spy, security_dir);
  } catch (const std::exception& e) {
    out.error = e.what();
    return;
  }
  toro::dds::Notifier wake;
  std::unique_ptr<toro::dds::Reader<toro::msg::RobotState>> states;
  try {
    states = p->makeReader<toro::msg::RobotState>(toro::dds::topics::kRobotState, "lockstep.periodic", &wake);
  } catch (const std::exception& e) {
    out.error += std::string(e.what()) + "; ";
  }
  std::unique_ptr<toro::dds::Writer<toro::msg::JointCommand>> commands;
  std::unique_ptr<toro::dds::Writer<toro::msg::OperatorRequest>> requests;
  try {
    commands = p->makeWriter<toro::msg::JointCommand>(toro::dds::topics::kJointCommand, "lockstep.periodic");
    out.command_writer = true;
  } catch (const std::exception& e) {
    out.error += std::string(e.what()) + "; ";
  }
  try {
    requests = p->makeWriter<toro::msg::OperatorRequest>(toro::dds::topics::kOperatorRequest,
                                                         toro::dds::kOperatorProfile);
    out.request_writer = true;
  } catch (const std::exception& e) {
    out.error += std::string(e.what()) + "; ";
  }
  toro::msg::RobotState s;
  toro::msg::JointCommand c;
  c.torque().assign(27, kIntruderTorque);
  c.damping().assign(27, 0.0);
  c.mode(toro::msg::COMMAND_TORQUE);
  toro::msg::OperatorRequest r;
  r.command(toro::msg::OP_STOP);
  std::uint64_t tick = 0, n = 0;
  while (!stop) {
    wake.waitFor(2ms);
    while (states && states->take(s)) {
      tick = s.header().tick();
      ++out.states_received;
    }
    if (commands) {
      for (std::uint64_t k = tick; k < tick + 3; ++k) {
        c.header().tick(k);
        commands->write(c);
      }
      out.max_command_matched = std::max(out.max_command_matched, commands->matched());
    }
    if (requests && ++n % 50 == 0) {
      r.sequence_number(n);
      requests->write(r);
      out.max_request_matched = std::max(out.max_request_matched, requests->matched());
    }
  }
  out.topics = spy.topics();
}

std::string joined(const std::set<std::string>& s) {
  std::string o;
  for (const auto& t : s) o += t + " ";
  return o;
}

class Security : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fastddsHasSecurity() || !haveOpenssl()) return;
    creds_ = new std::string(freshDir("security_creds"));
    foreign_ = new std::string(freshDir("security_foreign"));
    const std::string& c = *creds_;
    const std::string& f = *foreign_;
    ok_ = runScript(c) == 0 &&
          // Authenticated by the stack's CA, granted only to read RobotState.
          runScript(c + " --identity reader_only --subscribe toro/robot_state") == 0 &&
          // Signed by the stack's CA but expired in 2021.
          runScript(c + " --identity expired --publish toro/joint_command --subscribe toro/robot_state" +
                    " --startdate 20200101000000Z --enddate 20210101000000Z") == 0 &&
          // A foreign CA's "wbc" (impersonation), and permissions for "forger" that the foreign CA signed.
          runScript(f + " --identity wbc --publish toro/joint_command,toro/operator_request") == 0 &&
          runScript(c + " --identity forger --subscribe toro/robot_state") == 0 &&
          runScript(f + " --identity forger --publish toro/joint_command,toro/operator_request" +
                    " --subscribe toro/robot_state") == 0;
    if (!ok_) return;
    // forger: the stack's own certificate and key, with the foreign CA's permissions granting it the
    // joint commands (its own Fast DDS accepts them, the stack must not).
    const fs::path forged = c + "/forged";
    fs::create_directories(forged);
    for (const char* file : {"identity_ca.pem", "cert.pem", "key.pem"})
      fs::copy_file(c + "/forger/" + file, forged / file, fs::copy_options::overwrite_existing);
    for (const char* file : {"permissions_ca.pem", "governance.p7s", "permissions.p7s"})
      fs::copy_file(f + "/forger/" + file, forged / file, fs::copy_options::overwrite_existing);
  }
  void SetUp() override {
    if (!fastddsHasSecurity()) {
      GTEST_SKIP() << "the Fast DDS library has no DDS Security plugins (built without -DSECURITY=ON)";
    }
    if (!haveOpenssl()) GTEST_SKIP() << "openssl is not installed (deploy/install_deps.sh)";
    ASSERT_TRUE(ok_) << "deploy/security/make_security.sh failed making the test credentials in " << *creds_;
  }
  static std::string* creds_;
  static std::string* foreign_;
  static bool ok_;
};
std::string* Security::creds_ = nullptr;
std::string* Security::foreign_ = nullptr;
bool Security::ok_ = false;

TEST_F(Security, ExpiredCertificateIsRefused) {
  try {
    toro::dds::Participant p("expired", uniqueDomain(70), "", nullptr, *creds_ + "/expired");
    FAIL() << "a participant with a certificate that expired in 2021 was created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("DDS Security credentials"), std::string::npos) << e.what();
  }
}

TEST_F(Security, MissingCredentialFileIsNamed) {
  const std::string dir = freshDir("security_incomplete");
  fs::copy_file(*creds_ + "/wbc/cert.pem", dir + "/cert.pem");
  try {
    toro::dds::Participant p("incomplete", uniqueDomain(71), "", nullptr, dir);
    FAIL() << "a participant was created from an incomplete security folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no identity_ca.pem"), std::string::npos) << e.what();
  }
}

// The secured chain (Bullet plant, stand scenario, lockstep) stands 10 s, every process on its own
// identity, and the bridge applies the wbc's commands only.
TEST_F(Security, SecuredChainStandsTenSeconds) {
  constexpr int kTicks = 10000;
  const auto r = runChain("security_stand", 73, "stand", kTicks,
                          {"--set", "security=on", "--set", "security_dir=" + *creds_});
  const std::string launch = readFile(r.dir + "/launch.json");
  EXPECT_NE(launch.find("\"TORO_DDS_SECURITY_DIR\": \"" + *creds_ + "/wbc\""), std::string::npos) << launch;
  ASSERT_EQ(r.bridge.rows.size(), static_cast<std::size_t>(kTicks)) << r.dir;
  const double z0 = r.bridge.at(0, "gt_base_z");
  double zmin = z0;
  for (std::size_t i = 0; i < r.bridge.rows.size(); ++i) zmin = std::min(zmin, r.bridge.at(i, "gt_base_z"));
  EXPECT_GT(zmin, z0 - 0.15) << "the pelvis dropped: the robot fell (" << r.dir << ")";
  EXPECT_NE(r.summary.find("\"fell\": false"), std::string::npos) << r.summary;
  EXPECT_EQ(jsonNumber(r.summary, "safe_mode_ticks").value_or(-1), 0.0) << r.summary;
  const auto bridge = readHealthReport(r.dir, "sim_bridge");
  const auto wbc = readHealthReport(r.dir, "wbc");
  ASSERT_TRUE(bridge.found && wbc.found) << r.dir;
  EXPECT_EQ(bridge.last_tick, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(bridge.safe_reason, 0u) << bridge.message;
  // Every command the bridge took is one the wbc wrote (the wbc is the only writer the bridge may match),
  // and it took one for every tick. Not equality: the wbc answers the bridge's lockstep resends too, and
  // the answers still in flight when the bridge stops at its last tick are never taken (seen: 10010
  // written, 10000 taken), nor is the answer to the last state (kLockstepCommandDelay).
  EXPECT_LE(bridge.readers.at("toro/joint_command").samples, wbc.writers.at("toro/joint_command").samples);
  EXPECT_GE(bridge.readers.at("toro/joint_command").samples, kTicks - kLockstepCommandDelay);
}

// Intruders against the secured chain (PLACEHOLDER plant: this is about who reaches whom, not physics):
// none of them discovers a topic or gets a JointCommand / OperatorRequest to anyone; the operator
// identity, through the real toro_topic, does.
TEST_F(Security, IntrudersReachNothingTheOperatorReachesEveryProcess) {
  const int domain = uniqueDomain(74);
  const std::string run_dir = freshDir("security_intruders");
  Child launcher(launcherExe(), {"--profile",  repoDir() + "/deploy/profiles/toro.yaml",
                                 "--bin-dir",  binDir(),
                                 "--run-dir",  run_dir,
                                 "--domain",   std::to_string(domain),
                                 "--mode",     "lockstep",
                                 "--ticks",    "0",
                                 "--scenario", "stand",
                                 "--set",      "plant=placeholder",
                                 "--set",      "security=on",
                                 "--set",      "security_dir=" + *creds_},
                 run_dir + "/launcher.out");
  std::atomic<bool> stop{false};
  IntruderResult open, reader_only, forged, foreign;
  std::vector<std::thread> threads;
  threads.emplace_back(intruder, domain, "intruder_open", "", std::ref(stop), std::ref(open));
  threads.emplace_back(intruder, domain, "intruder_reader_only", *creds_ + "/reader_only", std::ref(stop),
                       std::ref(reader_only));
  threads.emplace_back(intruder, domain, "intruder_forged", *creds_ + "/forged", std::ref(stop),
                       std::ref(forged));
  threads.emplace_back(intruder, domain, "wbc", *foreign_ + "/wbc", std::ref(stop), std::ref(foreign));

  // The operator (toro_topic --security) sends one harmless request (a rearm for no process) and lists
  // the topics; without credentials toro_topic lists nothing. First the secured chain must be running:
  // five authentications plus the intruders' take seconds on a loaded 2-core machine (a fixed 5 s wait
  // once ended the test before the bridge's first tick), so wait for 1200 ticks in its recording, at most
  // 60 s, and at least the 5 s the intruders were always given.
  const auto started = std::chrono::steady_clock::now();
  const std::string bridge_csv = run_dir + "/recording/bridge.csv";
  while (std::chrono::steady_clock::now() - started < 60s) {
    const std::string text = std::filesystem::exists(bridge_csv) ? readFile(bridge_csv) : std::string();
    if (std::count(text.begin(), text.end(), '\n') > 1200 && std::chrono::steady_clock::now() - started >= 5s)
      break;
    std::this_thread::sleep_for(250ms);
  }
  const std::string dir = freshDir("security_operator");
  auto topicTool = [&](std::vector<std::string> args, const std::string& log, std::optional<int>& rc) {
    args.insert(args.begin(), {"--domain", std::to_string(domain)});  // global options come first
    Child c(binDir() + "/toro_topic", args, dir + "/" + log);
    rc = c.wait(30s);
    return readFile(dir + "/" + log);
  };
  const std::string op_identity = *creds_ + "/operator";
  std::optional<int> request_rc, list_rc, open_list_rc;
  const std::string request = topicTool({"--security", op_identity, "request", "rearm", "--target", "nobody"},
                                        "request.out", request_rc);
  const std::string list = topicTool({"--security", op_identity, "list", "--wait", "2"}, "list.out", list_rc);
  const std::string open_list = topicTool({"list", "--wait", "2"}, "open_list.out", open_list_rc);
  std::this_thread::sleep_for(1s);
  // Still running: no intruder's stop got through (a stop ends the bridge, the main process).
  const bool running = !launcher.wait(0ms).has_value();
  launcher.signal(SIGINT);
  const auto code = launcher.wait(60s);
  stop = true;
  for (auto& t : threads) t.join();
  EXPECT_TRUE(running) << "the stack stopped by itself: " << readFile(run_dir + "/launcher.out");
  ASSERT_TRUE(code.has_value());

  const auto bridge = readHealthReport(run_dir, "sim_bridge");
  const auto wbc = readHealthReport(run_dir, "wbc");
  ASSERT_TRUE(bridge.found && wbc.found) << run_dir;
  EXPECT_GT(bridge.last_tick, 1000u) << "the secured chain hardly ran";
  // The bridge stops first (SIGINT): the wbc's last command or two may not have been taken, no more.
  const auto taken = bridge.readers.at("toro/joint_command").samples;
  const auto sent = wbc.writers.at("toro/joint_command").samples;
  EXPECT_LE(taken, sent) << "the bridge took JointCommands from someone besides the wbc";
  EXPECT_GE(taken + 2, sent);
  EXPECT_NE(bridge.message.find("malformed=0"), std::string::npos) << bridge.message;
  const auto rec = readRecording(run_dir + "/recording/bridge.csv");
  ASSERT_FALSE(rec.rows.empty());
  std::size_t intruder_torques = 0;
  for (std::size_t i = 0; i < rec.rows.size(); ++i) {
    for (const auto joint : toro::kJointNames)
      intruder_torques += rec.at(i, "tau_applied_" + std::string(joint)) == kIntruderTorque;
  }
  EXPECT_EQ(intruder_torques, 0u) << "the bridge applied an intruder's torque";
  // Operator requests: exactly the operator's one (a rearm for nobody) arrived at each process.
  for (const char* process : {"sim_bridge", "state_estimator", "dcm_planner", "cam_optimizer", "wbc"}) {
    const auto h = readHealthReport(run_dir, process);
    ASSERT_TRUE(h.found) << process;
    EXPECT_EQ(h.readers.at("toro/operator_request").samples, 1u)
        << process << ": only the operator's request";
  }

  // No credentials: discovers no topic, its writers never match.
  EXPECT_TRUE(open.error.empty()) << open.error;
  EXPECT_TRUE(open.topics.empty()) << "an unauthenticated participant discovered " << joined(open.topics);
  EXPECT_EQ(open.states_received, 0u);
  EXPECT_EQ(open.max_command_matched, 0);
  EXPECT_EQ(open.max_request_matched, 0);
  // Authenticated, granted only RobotState: it does receive RobotState (so authentication worked), and
  // its own Fast DDS refuses it the JointCommand and OperatorRequest writers.
  EXPECT_GT(reader_only.states_received, 0u) << reader_only.error;
  EXPECT_FALSE(reader_only.command_writer);
  EXPECT_FALSE(reader_only.request_writer);
  // Forged permissions (signed by a foreign CA): it may create its writers, but the stack refuses it.
  EXPECT_TRUE(forged.command_writer) << forged.error;
  EXPECT_EQ(forged.max_command_matched, 0) << "the stack accepted permissions signed by a foreign CA";
  EXPECT_EQ(forged.max_request_matched, 0);
  EXPECT_EQ(forged.states_received, 0u);
  EXPECT_TRUE(forged.topics.empty()) << "a participant with forged permissions discovered "
                                     << joined(forged.topics);
  // A foreign CA's "wbc": never authenticated.
  EXPECT_TRUE(foreign.command_writer) << foreign.error;
  EXPECT_TRUE(foreign.topics.empty()) << "a foreign-CA participant discovered " << joined(foreign.topics);
  EXPECT_EQ(foreign.max_command_matched, 0) << "the bridge matched a foreign-CA wbc";

  EXPECT_EQ(request_rc.value_or(-1), 0) << request;
  EXPECT_NE(request.find("(5 readers)"), std::string::npos) << request;
  EXPECT_EQ(list_rc.value_or(-1), 0) << list;
  EXPECT_NE(list.find("toro/joint_command"), std::string::npos) << list;
  // (It does see the unauthenticated intruder: two open participants.)
  EXPECT_TRUE(open_list_rc.has_value()) << open_list;
  for (const char* process : {"sim_bridge", "state_estimator", "dcm_planner", "cam_optimizer", "wbc "}) {
    EXPECT_EQ(open_list.find(process), std::string::npos)
        << "toro_topic without credentials saw " << process << ":\n"
        << open_list;
  }
}

}  // namespace
