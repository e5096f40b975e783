#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "toro/dds/health.hpp"
#include "toro/dds/types.hpp"
#include "toro/testing/wait.hpp"

using namespace std::chrono_literals;
using toro::dds::Notifier;
using toro::dds::Participant;
using toro::testing::waitUntil;

namespace {

int testDomain() {
  return 120 + static_cast<int>(getpid() % 100);
}

// A writer and a reader of `topic` with the QoS profile `profile`, on two participants of the test domain;
// the reader wakes `wake` if given.
template <class Msg>
struct Link {
  Link(const char* topic, const std::string& profile, Notifier* wake = nullptr)
      : writer(pub.makeWriter<Msg>(topic, profile)), reader(sub.makeReader<Msg>(topic, profile, wake)) {}
  /// Waits up to 5 s for the reader to match the writer.
  bool readerMatched() {
    return waitUntil([&] { return reader->matched() == 1; }, 5000ms);
  }
  /// Waits up to 5 s for the writer and the reader to match each other.
  bool matched() {
    return waitUntil([&] { return writer->matched() == 1 && reader->matched() == 1; }, 5000ms);
  }
  Participant pub{"dds_test_pub", testDomain()};
  Participant sub{"dds_test_sub", testDomain()};
  std::unique_ptr<toro::dds::Writer<Msg>> writer;
  std::unique_ptr<toro::dds::Reader<Msg>> reader;
};

TEST(DdsPlumbing, WriterReaderRoundTripCarriesHeaderAndSequences) {
  Notifier wake;
  Link<toro::msg::JointCommand> link(toro::dds::topics::kJointCommand, "lockstep.periodic", &wake);
  auto& w = link.writer;
  auto& r = link.reader;
  ASSERT_TRUE(link.matched()) << "no discovery";
  EXPECT_TRUE(r->takeEvents() & toro::dds::kEventMatched);

  toro::msg::JointCommand out;
  out.header().tick(41);
  out.header().time(0.041);
  out.torque().assign(27, 0.0);
  for (int i = 0; i < 27; ++i) out.torque()[i] = 0.5 * i;
  out.mode(toro::msg::COMMAND_DAMPING);
  ASSERT_TRUE(w->write(out));

  toro::msg::JointCommand in;
  ASSERT_TRUE(waitUntil([&] { return r->take(in); }, 2000ms));
  EXPECT_EQ(in.header().tick(), 41u);
  ASSERT_EQ(in.torque().size(), 27u);
  EXPECT_DOUBLE_EQ(in.torque()[26], 13.0);
  EXPECT_EQ(in.mode(), toro::msg::COMMAND_DAMPING);
  EXPECT_EQ(r->stats().samples.load(), 1u);
  EXPECT_FALSE(r->take(in)) << "a sample must be taken once";
}

// In place: every notify runs the handler on the notifying thread; never two runs at once, never during
// exclusive(); no notify is lost (each notify after the handler's last run is followed by a run); after
// stopInPlace the handler never runs and notify wakes waitFor again.
TEST(DdsNotifier, InPlaceHandlerRunsOnceAtATimeAndLosesNoNotify) {
  Notifier n;
  std::atomic<int> inside{0}, overlaps{0};
  std::atomic<std::uint64_t> runs{0};
  std::atomic<std::uint64_t> produced{0}, consumed{0};
  n.runInPlace([&] {
    if (inside.fetch_add(1) != 0) overlaps.fetch_add(1);
    consumed.store(produced.load());  // everything notified so far is seen by this run
    runs.fetch_add(1);
    inside.fetch_sub(1);
  });
  constexpr int kPerThread = 20000;
  auto producer = [&] {
    for (int i = 0; i < kPerThread; ++i) {
      produced.fetch_add(1);
      n.notify();
    }
  };
  std::thread a(producer), b(producer);
  for (int i = 0; i < 2000; ++i) {
    n.exclusive([&] {
      if (inside.load() != 0) overlaps.fetch_add(1);
    });
  }
  a.join();
  b.join();
  EXPECT_EQ(overlaps.load(), 0) << "the handler overlapped itself or exclusive()";
  EXPECT_EQ(consumed.load(), 2u * kPerThread) << "the last notifies were never followed by a run";
  EXPECT_GT(runs.load(), 0u);
  EXPECT_LE(runs.load(), 2u * kPerThread + 2000u);

  n.stopInPlace();
  const auto before = runs.load();
  n.notify();
  EXPECT_EQ(runs.load(), before) << "the handler ran after stopInPlace";
  EXPECT_TRUE(n.waitFor(1ms)) << "after stopInPlace a notify must wake waitFor";
}

// In place, a sample's handler runs on the thread Fast DDS delivers it on: the writer's own thread here
// (both participants are in this process, so Fast DDS delivers intra-process, inside write()); between
// processes it is the receive thread. Nobody calls take() in a loop of its own.
TEST(DdsNotifier, InPlaceHandlerTakesSamplesOnTheDeliveringThread) {
  Notifier wake;
  Link<toro::msg::JointCommand> link(toro::dds::topics::kJointCommand, "lockstep.periodic", &wake);
  auto& w = link.writer;
  auto& r = link.reader;
  std::atomic<std::uint64_t> taken{0}, last_tick{0};
  std::atomic<bool> on_test_thread{false};
  const auto test_thread = std::this_thread::get_id();
  toro::msg::JointCommand in;
  wake.runInPlace([&] {
    while (r->take(in)) {
      taken.fetch_add(1);
      last_tick.store(in.header().tick());
      if (std::this_thread::get_id() == test_thread) on_test_thread.store(true);
    }
  });
  ASSERT_TRUE(link.matched()) << "no discovery";
  std::atomic<int> written{0};
  std::thread writer([&] {
    toro::msg::JointCommand out;
    out.torque().assign(27, 0.0);
    for (std::uint64_t k = 1; k <= 50; ++k) {
      out.header().tick(k);
      written.fetch_add(w->write(out) ? 1 : 0);
    }
  });
  writer.join();
  EXPECT_EQ(written.load(), 50);
  ASSERT_TRUE(waitUntil([&] { return taken.load() == 50; }, 5000ms)) << "taken " << taken.load();
  EXPECT_EQ(last_tick.load(), 50u);
  EXPECT_FALSE(on_test_thread.load());
  wake.stopInPlace();
}

// The RobotState link of the deadline tests.
struct RobotStateLink : Link<toro::msg::RobotState> {
  explicit RobotStateLink(const std::string& profile) : Link(toro::dds::topics::kRobotState, profile) {}
};

TEST(DdsPlumbing, DeadlineMissIsCountedAndRaisedAsEvent) {
  RobotStateLink link("realtime.periodic");  // the DDS deadline QoS, 10 ms
  ASSERT_TRUE(link.readerMatched());
  auto& w = link.writer;
  auto& r = link.reader;
  EXPECT_EQ(r->livenessBound().count(), 0)
      << "realtime is supervised by the DDS deadline, not the application";
  toro::msg::RobotState s;
  w->write(s);  // the reader's deadline timer starts with its first sample
  toro::msg::RobotState in;
  ASSERT_TRUE(waitUntil([&] { return r->take(in); }, 2000ms));
  ASSERT_TRUE(waitUntil([&] { return r->stats().deadline_missed.load() > 0; }, 2000ms));
  EXPECT_TRUE(r->takeEvents() & toro::dds::kEventDeadlineMissed);
  // The writer's own timer runs apart from the reader's (it started at the write, the reader's at the
  // sample's arrival): under load either may fire first, so the writer is given the same bounded wait.
  EXPECT_TRUE(waitUntil([&] { return w->stats().deadline_missed.load() > 0; }, 2000ms))
      << "the writer offered the same deadline";
}

// Lockstep's periodic topics have no DDS deadline: the application checks a 1 s liveness bound instead,
// with the DDS deadline's counts and event (here shortened to 200 ms to keep the test short).
TEST(DdsPlumbing, LivenessBoundMissesAreCountedLikeDeadlineMisses) {
  EXPECT_EQ(toro::dds::livenessBound("lockstep.periodic"), 1s);
  EXPECT_EQ(toro::dds::livenessBound("realtime.periodic").count(), 0);
  RobotStateLink link("lockstep.periodic");
  EXPECT_EQ(link.reader->livenessBound(), 1s) << "makeReader applies the profile's bound";
  EXPECT_EQ(link.writer->livenessBound(), 1s) << "makeWriter applies the profile's bound";
  ASSERT_TRUE(link.readerMatched());
  auto& w = link.writer;
  auto& r = link.reader;
  w->setLivenessBound(200ms);
  r->setLivenessBound(200ms);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(r->takeEvents() & toro::dds::kEventDeadlineMissed, 0u) << "no miss before the first sample";
  EXPECT_EQ(w->takeEvents() & toro::dds::kEventDeadlineMissed, 0u) << "no miss before the first sample";
  toro::msg::RobotState s, in;
  // Samples every 20 ms for 0.4 s: no miss (unless this loop itself stalls for a whole bound).
  auto last = std::chrono::steady_clock::now();
  std::chrono::nanoseconds max_gap{0};
  for (int k = 0; k < 20; ++k) {
    s.header().tick(k);
    w->write(s);
    ASSERT_TRUE(waitUntil([&] { return r->take(in); }, 2000ms));
    const auto now = std::chrono::steady_clock::now();
    max_gap = std::max<std::chrono::nanoseconds>(max_gap, now - last);
    last = now;
    r->takeEvents();
    std::this_thread::sleep_for(20ms);
  }
  if (max_gap < 150ms) {
    EXPECT_EQ(r->stats().deadline_missed.load(), 0u) << "max gap " << max_gap.count() / 1000 << " us";
    EXPECT_EQ(w->stats().deadline_missed.load(), 0u);
  }
  const std::uint32_t before_r = r->stats().deadline_missed.load();
  const std::uint32_t before_w = w->stats().deadline_missed.load();
  // Silent for 2.5 bounds since the last sample (20 ms ago): two misses, found when the events are taken.
  std::this_thread::sleep_for(480ms);
  EXPECT_TRUE(r->takeEvents() & toro::dds::kEventDeadlineMissed);
  EXPECT_TRUE(w->takeEvents() & toro::dds::kEventDeadlineMissed);
  EXPECT_EQ(r->stats().deadline_missed.load() - before_r, 2u);
  EXPECT_EQ(w->stats().deadline_missed.load() - before_w, 2u);
  EXPECT_EQ(r->takeEvents() & toro::dds::kEventDeadlineMissed, 0u) << "a miss is reported once";
  // A sample restarts the bound: no miss within it.
  w->write(s);
  ASSERT_TRUE(waitUntil([&] { return r->take(in); }, 2000ms));
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(r->takeEvents() & toro::dds::kEventDeadlineMissed, 0u);
  EXPECT_EQ(r->stats().deadline_missed.load() - before_r, 2u);
}

TEST(DdsPlumbing, NoDeadlineMissWhilePublishingOnTime) {
  RobotStateLink link("realtime.periodic");
  ASSERT_TRUE(link.readerMatched());
  auto& w = link.writer;
  auto& r = link.reader;
  toro::msg::RobotState s, in;
  auto last = std::chrono::steady_clock::now();
  std::chrono::nanoseconds max_gap{0};
  for (int k = 0; k < 300; ++k) {  // 1 kHz for 0.3 s, against a 10 ms deadline
    s.header().tick(k);
    w->write(s);
    const auto now = std::chrono::steady_clock::now();
    max_gap = std::max<std::chrono::nanoseconds>(max_gap, now - last);
    last = now;
    while (r->take(in)) {
    }
    std::this_thread::sleep_for(1ms);
  }
  // A miss is only false if the writer really kept its period; on an overloaded machine the sleep itself
  // can overrun the deadline, and then a miss is the correct report.
  if (max_gap > 7ms) GTEST_SKIP() << "writer loop itself stalled for " << max_gap.count() / 1000 << " us";
  EXPECT_EQ(r->stats().deadline_missed.load(), 0u)
      << "false deadline miss; max write gap " << max_gap.count() / 1000 << " us";
  EXPECT_GT(r->stats().samples.load(), 250u);
}

TEST(DdsPlumbing, LivelinessLostWhenWriterParticipantGoes) {
  Participant sub("dds_test_sub", testDomain());
  auto r = sub.makeReader<toro::msg::RobotState>(toro::dds::topics::kRobotState, "lockstep.periodic");
  {
    Participant pub("dds_test_pub", testDomain());
    auto w = pub.makeWriter<toro::msg::RobotState>(toro::dds::topics::kRobotState, "lockstep.periodic");
    ASSERT_TRUE(waitUntil([&] { return r->matched() == 1; }, 5000ms));
    toro::msg::RobotState s;
    w->write(s);
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(waitUntil([&] { return r->matched() == 0; }, 5000ms));
  EXPECT_TRUE(r->takeEvents() & toro::dds::kEventUnmatched);
}

TEST(DdsPlumbing, BadQosFileAndProfileAreNamed) {
  try {
    Participant p("dds_test_bad", testDomain(), "/nonexistent/qos.xml");
    FAIL() << "a missing QoS file must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/qos.xml"), std::string::npos) << e.what();
  }
  const std::string bad = ::testing::TempDir() + "/bad_qos.xml";
  std::ofstream(bad) << "<dds><profiles><participant profile_name=\"x\"><rtps><oops>";
  EXPECT_THROW(Participant("dds_test_bad", testDomain(), bad), std::runtime_error);

  Participant p("dds_test_ok", testDomain());
  try {
    auto w = p.makeWriter<toro::msg::RobotState>(toro::dds::topics::kRobotState, "no.such.profile");
    FAIL() << "an unknown profile must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no.such.profile"), std::string::npos) << e.what();
  }
}

// CPU per tick covers the ticks between the first health sample with progress and the last one: the work
// done before the first tick (start-up) is left out, the CPU burnt between the samples is divided by
// their ticks.
TEST(DdsHealth, CpuPerTickCoversTheTicksBetweenHealthSamples) {
  const std::string run_dir = ::testing::TempDir() + "/dds_health_cpu_" + std::to_string(getpid());
  Participant p("dds_test_health", testDomain());
  toro::dds::HealthPublisher health(p, "cpu_test", run_dir);
  toro::StepStats steps;
  auto burn = [](std::chrono::milliseconds cpu) {  // busy for `cpu` of this thread's CPU time
    timespec t0{}, t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
    volatile double x = 1.0;
    do {
      for (int i = 0; i < 1000; ++i) x = x * 1.0000001 + 1e-9;
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    } while ((t.tv_sec - t0.tv_sec) * 1000 + (t.tv_nsec - t0.tv_nsec) / 1'000'000 < cpu.count());
  };
  burn(100ms);  // "start-up": must not count
  // Nor the steps before the first sample.
  for (int i = 0; i < 10; ++i) steps.record(900'000, 800'000);
  health.update(toro::msg::PROCESS_RUNNING, 0, 10, 10, steps, "");
  burn(50ms);
  // Mean 200 us (p50 100 or 300), of which 40 us of the thread's CPU: the rest it waited (preempted).
  // The CPU time is carried by one step in four only (as StepStats::cpuSampleDue samples it): the steps'
  // CPU per tick is their sampled mean times the steps, not the sum of the samples.
  for (int i = 0; i < 50; ++i) steps.record(i % 2 == 0 ? 100'000 : 300'000, i % 4 == 1 ? 40'000 : -1);
  std::this_thread::sleep_for(110ms);  // the next update publishes (10 Hz)
  health.update(toro::msg::PROCESS_RUNNING, 0, 60, 60, steps, "");
  const auto cpu = health.cpuPerTick();
  EXPECT_EQ(cpu.ticks, 50u);
  EXPECT_DOUBLE_EQ(cpu.step_us_per_tick, 200.0) << "the mean step of the window's ticks";
  EXPECT_DOUBLE_EQ(cpu.step_cpu_us_per_tick, 40.0) << "the steps' CPU time per tick of the window";
  // 50 ms over 50 ticks = 1000 us per tick, plus DDS's own threads and the update itself.
  EXPECT_GT(cpu.us_per_tick, 950.0);
  EXPECT_LT(cpu.us_per_tick, 1800.0) << "start-up CPU must not be counted";
  EXPECT_GT(cpu.total_s, 0.14);

  health.writeFinalReport(toro::msg::PROCESS_STOPPING, 0, 60, 60, steps, "");
  std::stringstream text;
  text << std::ifstream(run_dir + "/health/cpu_test.json").rdbuf();
  std::smatch m;
  const std::string json = text.str();
  ASSERT_TRUE(std::regex_search(json, m, std::regex("\"cpu_us_per_tick\": ([0-9.e+]+)"))) << json;
  EXPECT_NEAR(std::stod(m[1]), cpu.us_per_tick, 1.0);
  EXPECT_TRUE(std::regex_search(json, std::regex("\"voluntary_switches_per_tick\": [0-9.e+]+"))) << json;
  ASSERT_TRUE(std::regex_search(json, m, std::regex("\"step_time_us_mean\": ([0-9.e+]+)"))) << json;
  EXPECT_DOUBLE_EQ(std::stod(m[1]), 200.0);
  ASSERT_TRUE(std::regex_search(json, m, std::regex("\"step_cpu_us_per_tick\": ([0-9.e+]+)"))) << json;
  EXPECT_DOUBLE_EQ(std::stod(m[1]), 40.0);
  std::filesystem::remove_all(run_dir);
}

}  // namespace
