// The join logic of a stage (node::TickJoin) on inputs without DDS.
#include <gtest/gtest.h>

#include <vector>

#include "toro/node/stage.hpp"

namespace {
using toro::RunMode;
using toro::node::InputBase;
using toro::node::JoinRule;
using toro::node::TickJoin;
using Action = TickJoin::Action;
using namespace std::chrono_literals;

// An input whose "samples" are the ticks queued by the test.
class FakeInput final : public InputBase {
 public:
  bool drain() noexcept override {
    const bool got = !queue.empty();
    for (std::uint64_t t : queue) {
      ++taken;
      if (!has_ || t >= tick_) {
        tick_ = t;
        has_ = true;
      }
    }
    queue.clear();
    return got;
  }
  std::size_t matchedWriters() const noexcept override { return matched; }
  const char* topic() const noexcept override { return "toro/fake"; }
  void send(std::uint64_t t) { queue.push_back(t); }

  std::vector<std::uint64_t> queue;
  std::size_t matched = 1;
  int taken = 0;
};

// Computes tick k when next() says so (what Stage does).
Action step(TickJoin& j) {
  const Action a = j.next();
  if (a == Action::kCompute) j.done(j.primary().tick());
  return a;
}

TEST(TickJoin, ComputesEachNewTickOnceAndAnswersResentTicks) {
  FakeInput primary;
  TickJoin j(RunMode::kLockstep, "test", primary);
  EXPECT_EQ(step(j), Action::kNone);  // nothing yet
  primary.send(3);
  EXPECT_EQ(step(j), Action::kCompute);
  EXPECT_EQ(step(j), Action::kNone);  // nothing new arrived
  primary.send(3);                    // the bridge re-sends tick 3
  EXPECT_EQ(step(j), Action::kRepublish);
  primary.send(2);  // an old tick: the newest kept is still 3, answered as a repeat
  EXPECT_EQ(step(j), Action::kRepublish);
  primary.send(4);
  EXPECT_EQ(step(j), Action::kCompute);
  EXPECT_EQ(j.progress().processed, 2u);
  EXPECT_EQ(j.progress().last, 4u);
}

TEST(TickJoin, LockstepWaitsForTheSameTickOfAJoinedInputUntilItComes) {
  FakeInput primary, estimate;
  TickJoin j(RunMode::kLockstep, "test", primary);
  j.join(estimate, {});
  estimate.send(4);
  primary.send(5);
  EXPECT_EQ(step(j), Action::kNone);
  EXPECT_EQ(step(j), Action::kNone);  // still waiting, however long
  estimate.send(5);
  EXPECT_EQ(step(j), Action::kCompute);
  EXPECT_EQ(j.timeouts(0), 0u);
}

TEST(TickJoin, RealtimeNeverWaitsButARequiredInputMustHaveArrivedOnce) {
  FakeInput primary, optional_in, required_in;
  TickJoin j(RunMode::kRealtime, "test", primary);
  j.join(optional_in, {});
  j.join(required_in, {.required = true});
  primary.send(1);
  EXPECT_EQ(step(j), Action::kNone);  // the required input has never arrived
  required_in.send(0);                // any tick will do in realtime
  EXPECT_EQ(step(j), Action::kCompute);
  primary.send(2);
  EXPECT_EQ(step(j), Action::kCompute);  // optional_in never came: not waited for
}

TEST(TickJoin, BoundedWaitTimesOutCountsAndGivesUpOnASilentWriterUntilItIsBack) {
  FakeInput primary, status;
  TickJoin j(RunMode::kLockstep, "test", primary);
  const std::size_t i = j.join(status, {.tick = JoinRule::Tick::kPrevious,
                                        .lockstep_wait = 0ns,
                                        .only_while_matched = true,
                                        .give_up_after = 3});
  primary.send(0);
  EXPECT_EQ(step(j), Action::kCompute);  // tick 0 has no previous tick: no wait
  EXPECT_EQ(j.timeouts(i), 0u);
  for (std::uint64_t k = 1; k <= 3; ++k) {
    primary.send(k);
    EXPECT_EQ(step(j), Action::kCompute);  // a zero bound runs out at once
  }
  EXPECT_EQ(j.timeouts(i), 3u);
  EXPECT_TRUE(j.silent(i));
  primary.send(4);
  EXPECT_EQ(step(j), Action::kCompute);
  EXPECT_EQ(j.timeouts(i), 3u);  // given up: no more waits
  status.send(4);                // the previous tick of 5: the writer is back
  primary.send(5);
  EXPECT_EQ(step(j), Action::kCompute);
  EXPECT_FALSE(j.silent(i));
  primary.send(7);  // status 4 is not tick 6: waited for again (and timed out at once)
  EXPECT_EQ(step(j), Action::kCompute);
  EXPECT_EQ(j.timeouts(i), 4u);
}

TEST(TickJoin, BoundedWaitHoldsTheTickWhileTheBoundHasNotRunOut) {
  FakeInput primary, truth;
  TickJoin j(RunMode::kLockstep, "test", primary);
  j.join(truth, {.lockstep_wait = 3600s});
  primary.send(1);
  EXPECT_EQ(step(j), Action::kNone);
  truth.send(1);
  EXPECT_EQ(step(j), Action::kCompute);
  EXPECT_EQ(j.timeouts(0), 0u);
}

TEST(TickJoin, AnInputWithoutMatchedWriterIsNotWaitedForWhenTheRuleSaysSo) {
  FakeInput primary, status;
  status.matched = 0;
  TickJoin j(RunMode::kLockstep, "test", primary);
  j.join(status, {.tick = JoinRule::Tick::kPrevious, .lockstep_wait = 3600s, .only_while_matched = true});
  primary.send(8);
  EXPECT_EQ(step(j), Action::kCompute);
  EXPECT_EQ(j.timeouts(0), 0u);
  status.matched = 1;
  primary.send(9);
  EXPECT_EQ(step(j), Action::kNone);  // now it is there: waited for
}

TEST(TickJoin, DrainedOnlyInputsAreTakenButNeverWaitedFor) {
  FakeInput primary, truth;
  TickJoin j(RunMode::kLockstep, "test", primary);
  j.drainAlso(truth);
  truth.send(1);
  truth.send(2);
  primary.send(5);
  EXPECT_EQ(step(j), Action::kCompute);
  EXPECT_EQ(truth.taken, 2);
  EXPECT_EQ(truth.tick(), 2u);
}

TEST(TickJoin, MoreThanMaxJoinsIsAProgrammingError) {
  FakeInput primary;
  std::vector<FakeInput> others(TickJoin::kMaxJoins + 1);
  TickJoin j(RunMode::kLockstep, "test", primary);
  for (std::size_t i = 0; i < TickJoin::kMaxJoins; ++i) j.join(others[i], {});
  EXPECT_THROW(j.join(others.back(), {}), std::logic_error);
}

}  // namespace
