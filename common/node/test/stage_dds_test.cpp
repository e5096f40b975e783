// node::Stage on DDS: what the join tests (stage_test.cpp, no DDS) cannot show.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "toro/core/shutdown.hpp"
#include "toro/node/stage.hpp"
#include "toro/testing/wait.hpp"

namespace {
using namespace toro;
using namespace std::chrono_literals;
using toro::testing::waitUntil;

// A stage whose first answer is held (Stage::holdFirstPublishUntilMatched), its input written by a peer
// participant (the bridge's stand-in) on a domain of its own, its loop on a thread.
struct HeldStage {
  HeldStage(int domain_offset, RunMode mode)
      : options(makeOptions(domain_offset, mode)),
        rt(options),
        state(rt, dds::topics::kRobotState),
        command(
            rt.participant().makeWriter<msg::JointCommand>(dds::topics::kJointCommand, rt.periodicProfile())),
        stage(rt, state),
        peer("stage_dds_test_peer", options.domain),
        state_writer(peer.makeWriter<msg::RobotState>(dds::topics::kRobotState, rt.periodicProfile())) {
    stage.holdFirstPublishUntilMatched(*command);
    hooks.compute = [this](std::uint64_t k) {
      out.header().tick(k);
      ++computed;
    };
    hooks.publish = [this] { command->write(out); };
    loop = std::thread([this] { stage.run(hooks); });
  }
  static NodeOptions makeOptions(int domain_offset, RunMode mode) {
    NodeOptions o;
    o.process_name = "stage_dds_test";
    o.domain = 140 + 3 * static_cast<int>(getpid() % 26) + domain_offset;
    o.mode = mode;
    return o;
  }
  // Tick 0 in, once both ends of the input know each other (the match under test is the other topic's);
  // Fast DDS delivers in the writer's call within one process, so the stage's tick runs on `input`.
  bool sendTickZero() {
    if (!waitUntil([&] { return state_writer->matched() > 0 && state.matchedWriters() > 0; }, 5000ms))
      return false;
    input = std::thread([this] {
      msg::RobotState s;
      s.header().tick(0);
      state_writer->write(s);
    });
    input.join();
    return waitUntil([&] { return computed.load() == 1; }, 2000ms);
  }
  std::uint64_t written() const { return command->stats().samples.load(); }

  NodeOptions options;
  node::Runtime rt;
  node::Input<msg::RobotState> state;
  std::unique_ptr<dds::Writer<msg::JointCommand>> command;
  node::Stage stage;
  dds::Participant peer;
  std::unique_ptr<dds::Writer<msg::RobotState>> state_writer;
  msg::JointCommand out;
  node::StageHooks hooks;
  std::atomic<int> computed{0};
  std::thread loop, input;
};

// Lockstep: the first computed tick is held until its writer knows a reader. The reader of the stage's
// output appears 300 ms after tick 0 was computed and still gets that answer, once (best effort would have
// sent it to nobody: TwoHostsTest, CI 2026-12-18); without any reader the answer goes out after
// kFirstPublishHold. Realtime never holds: the answer is written at once, to nobody. (One test: the
// stages' loops end with the process-wide shutdown request.)
TEST(StageDds, TheFirstLockstepAnswerIsHeldUntilItsWriterKnowsAReaderAtMostTwoSeconds) {
  HeldStage held(0, RunMode::kLockstep), unread(1, RunMode::kLockstep), realtime(2, RunMode::kRealtime);
  ASSERT_TRUE(held.sendTickZero());
  ASSERT_TRUE(unread.sendTickZero());
  ASSERT_TRUE(realtime.sendTickZero());
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(held.written(), 0u) << "published before its writer knew a reader";
  EXPECT_EQ(realtime.written(), 1u) << "realtime held its answer";
  // The new reader matches the stage's writer at once (the peer knows it already); the writer learns of
  // the reader when the reader's announcement arrives.
  auto reader =
      held.peer.makeReader<msg::JointCommand>(dds::topics::kJointCommand, held.rt.periodicProfile());
  auto realtime_reader =
      realtime.peer.makeReader<msg::JointCommand>(dds::topics::kJointCommand, realtime.rt.periodicProfile());
  msg::JointCommand got;
  const bool arrived = waitUntil([&] { return reader->take(got); }, 3000ms);
  EXPECT_TRUE(arrived) << "the first tick's answer was lost";
  if (arrived) {
    EXPECT_EQ(got.header().tick(), 0u);
  }
  std::this_thread::sleep_for(50ms);
  EXPECT_FALSE(reader->take(got)) << "the held answer was published twice";
  EXPECT_EQ(held.written(), 1u);
  EXPECT_FALSE(realtime_reader->take(got)) << "realtime's answer went out before any reader, as it should";
  // No reader ever: written once the hold ran out.
  const auto hold = node::Stage::kFirstPublishHold;
  EXPECT_TRUE(waitUntil([&] { return unread.written() == 1; }, hold + 1000ms)) << "held forever";
  requestShutdown();
  for (HeldStage* h : {&held, &unread, &realtime}) h->loop.join();
}

}  // namespace
