// node::Stage on DDS: what the join tests (stage_test.cpp, no DDS) cannot show.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "toro/core/shutdown.hpp"
#include "toro/node/stage.hpp"
#include "toro/testing/wait.hpp"

namespace {
using namespace toro;
using namespace std::chrono_literals;
using toro::testing::waitUntil;

// The first computed tick is held until its writer knows a reader (Stage::holdFirstPublishUntilMatched):
// the reader of the stage's output appears 300 ms after the input that the stage computes, and still gets
// that tick's output, which best effort would otherwise have sent to nobody (TwoHostsTest, CI 2026-12-18).
TEST(StageDds, TheFirstAnswerIsHeldUntilItsWriterKnowsAReader) {
  NodeOptions o;
  o.process_name = "stage_dds_test";
  o.domain = 140 + static_cast<int>(getpid() % 80);
  o.mode = RunMode::kLockstep;
  node::Runtime rt(o);
  node::Input<msg::RobotState> state(rt, dds::topics::kRobotState);
  auto command =
      rt.participant().makeWriter<msg::JointCommand>(dds::topics::kJointCommand, rt.periodicProfile());
  node::Stage stage(rt, state);
  stage.holdFirstPublishUntilMatched(*command);
  msg::JointCommand out;
  node::StageHooks hooks;
  hooks.compute = [&](std::uint64_t k) { out.header().tick(k); };
  hooks.publish = [&] { command->write(out); };
  std::thread loop([&] { stage.run(hooks); });

  dds::Participant peer("stage_dds_test_peer", o.domain);
  auto state_writer = peer.makeWriter<msg::RobotState>(dds::topics::kRobotState, rt.periodicProfile());
  // Both ends of the input matched, so that the stage takes tick 0 (the match this test is about, on
  // the other topic).
  ASSERT_TRUE(waitUntil([&] { return state_writer->matched() > 0 && state.matchedWriters() > 0; }, 5000ms));
  msg::RobotState s;
  s.header().tick(0);
  // In one process Fast DDS delivers the sample in the writer's call, so the stage's tick runs here.
  std::thread input([&] { state_writer->write(s); });
  std::this_thread::sleep_for(300ms);  // the stage has tick 0 and no reader of its output
  // The new reader matches the stage's writer at once (this participant knows it already); the writer
  // learns of the reader when the reader's announcement arrives.
  auto command_reader = peer.makeReader<msg::JointCommand>(dds::topics::kJointCommand, rt.periodicProfile());
  msg::JointCommand got;
  const bool arrived = waitUntil([&] { return command_reader->take(got); }, 3000ms);
  EXPECT_TRUE(arrived) << "the first tick's output was lost";
  if (arrived) {
    EXPECT_EQ(got.header().tick(), 0u);
  }
  std::this_thread::sleep_for(50ms);
  EXPECT_FALSE(command_reader->take(got)) << "the held answer was published twice";
  input.join();
  requestShutdown();
  loop.join();
}

}  // namespace
