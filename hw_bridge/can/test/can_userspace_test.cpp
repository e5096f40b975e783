// User-space bus: broadcast between processes with frame boundaries kept, bus-time accounting,
// fault injection (drop / error frames / bus-off), filters.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "toro/testing/alloc_counter.hpp"
#include "toro_can/userspace_bus.hpp"

using namespace toro::can;
using namespace std::chrono_literals;

namespace {

std::string uniqueName(const char* tag) {
  static int n = 0;
  return std::string("test_") + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(n++);
}

BusConfig cfgFor(const std::string& name, bool hub) {
  BusConfig c;
  c.kind = BusConfig::Kind::kUserSpace;
  c.name = name;
  c.startHub = hub;
  c.nominalBitrate = 1'000'000;
  c.dataBitrate = 5'000'000;
  return c;
}

canfd_frame frameWith(canid_t id, std::size_t len, uint8_t seed, FrameFormat fmt) {
  uint8_t p[64];
  for (std::size_t i = 0; i < len; ++i) p[i] = static_cast<uint8_t>(seed + i);
  canfd_frame f;
  EXPECT_EQ(buildFrame(id, false, std::span<const uint8_t>(p, len), fmt, fmt == FrameFormat::kFd, f),
            CanStatus::kOk);
  return f;
}

// Attach with retries: the hub may not be up yet in the other process.
std::unique_ptr<CanBus> attachRetry(const BusConfig& c) {
  for (int i = 0; i < 400; ++i) {
    try {
      return makeBus(c);
    } catch (const std::exception&) {
      std::this_thread::sleep_for(5ms);
    }
  }
  return nullptr;
}

// The hub accepts connections asynchronously; frames sent before a receiver is attached are not
// delivered to it (broadcast medium), so tests wait until the hub has seen every endpoint.
void waitForClients(CanBus& hub_owner, std::size_t n) {
  UserSpaceBusHub& hub = *static_cast<UserSpaceBus&>(hub_owner).hub();
  for (int i = 0; i < 1000 && hub.stats().clients < n; ++i) std::this_thread::sleep_for(5ms);
  ASSERT_GE(hub.stats().clients, n) << "hub did not accept all endpoints";
}

// Receive data frames until `count` arrived or 2 s without traffic.
std::vector<RxFrame> receiveN(CanBus& bus, std::size_t count) {
  std::vector<RxFrame> out;
  RxFrame rx;
  while (out.size() < count && bus.receive(rx, 2s) == CanStatus::kOk) out.push_back(rx);
  return out;
}

}  // namespace

TEST(CanUserSpace, TwoProcessesKeepFrameBoundariesBothWays) {
  const std::string name = uniqueName("fork");
  // Fork before any thread exists; the child attaches once the parent's hub is up.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    auto bus = attachRetry(cfgFor(name, false));
    if (!bus) ::_exit(10);
    // Handshake: announce (0x7E5) until the parent answers (0x7E6), so that it is attached.
    RxFrame hs;
    bool go = false;
    for (int i = 0; i < 1000 && !go; ++i) {
      bus->send(frameWith(0x7E5, 0, 0, FrameFormat::kClassic), FrameFormat::kClassic);
      go = bus->receive(hs, 5ms) == CanStatus::kOk && hs.id() == 0x7E6;
    }
    if (!go) ::_exit(9);
    // Three different sizes back to back: classic 3 bytes, FD 12, FD 64.
    if (bus->send(frameWith(0x181, 3, 1, FrameFormat::kClassic), FrameFormat::kClassic) != CanStatus::kOk)
      ::_exit(11);
    if (bus->send(frameWith(0x281, 12, 2, FrameFormat::kFd), FrameFormat::kFd) != CanStatus::kOk) ::_exit(12);
    if (bus->send(frameWith(0x381, 64, 3, FrameFormat::kFd), FrameFormat::kFd) != CanStatus::kOk) ::_exit(13);
    RxFrame rx;
    if (bus->receive(rx, 5s) != CanStatus::kOk) ::_exit(14);
    if (rx.id() != 0x201 || rx.frame.len != 20 || rx.format != FrameFormat::kFd ||
        rx.frame.data[19] != 9 + 19)
      ::_exit(15);
    // Ask the hub (in the other process) to go bus-off.
    HubControlMessage m;
    m.op = HubControlMessage::kSetBusOff;
    m.arg = 1;
    if (static_cast<UserSpaceBus&>(*bus).sendHubControl(m) != CanStatus::kOk) ::_exit(16);
    if (bus->receive(rx, 5s) != CanStatus::kOk || !rx.isError() || bus->state() != BusState::kBusOff)
      ::_exit(17);
    ::_exit(0);
  }
  auto bus = makeBus(cfgFor(name, true));
  RxFrame hs;
  ASSERT_EQ(bus->receive(hs, 10s), CanStatus::kOk);
  ASSERT_EQ(hs.id(), 0x7E5u);
  ASSERT_EQ(bus->send(frameWith(0x7E6, 0, 0, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  std::vector<RxFrame> got;
  while (got.size() < 3 && bus->receive(hs, 5s) == CanStatus::kOk)
    if (hs.id() != 0x7E5) got.push_back(hs);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].id(), 0x181u);
  EXPECT_EQ(got[0].format, FrameFormat::kClassic);
  EXPECT_EQ(got[0].frame.len, 3);
  EXPECT_EQ(got[0].frame.data[2], 3);
  EXPECT_EQ(got[1].id(), 0x281u);
  EXPECT_EQ(got[1].format, FrameFormat::kFd);
  EXPECT_EQ(got[1].frame.len, 12);
  EXPECT_EQ(got[1].frame.data[11], 2 + 11);
  EXPECT_EQ(got[2].frame.len, 64);
  EXPECT_EQ(got[2].frame.data[63], 3 + 63);
  ASSERT_EQ(bus->send(frameWith(0x201, 20, 9, FrameFormat::kFd), FrameFormat::kFd), CanStatus::kOk);
  RxFrame rx;
  ASSERT_EQ(bus->receive(rx, 5s), CanStatus::kOk);
  EXPECT_TRUE(rx.isError());
  EXPECT_EQ(rx.frame.can_id & CAN_ERR_BUSOFF, static_cast<canid_t>(CAN_ERR_BUSOFF));
  EXPECT_EQ(bus->state(), BusState::kBusOff);
  EXPECT_EQ(bus->send(frameWith(0x201, 4, 0, FrameFormat::kFd), FrameFormat::kFd), CanStatus::kBusOff);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "child failed at step " << WEXITSTATUS(status);
}

TEST(CanUserSpace, BroadcastToAllOthersNotToSender) {
  const std::string name = uniqueName("bcast");
  auto a = makeBus(cfgFor(name, true));
  auto b = makeBus(cfgFor(name, false));
  auto c = makeBus(cfgFor(name, false));
  waitForClients(*a, 3);
  ASSERT_EQ(a->send(frameWith(0x100, 8, 0, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  RxFrame rx;
  ASSERT_EQ(b->receive(rx, 2s), CanStatus::kOk);
  EXPECT_EQ(rx.id(), 0x100u);
  ASSERT_EQ(c->receive(rx, 2s), CanStatus::kOk);
  EXPECT_EQ(rx.id(), 0x100u);
  EXPECT_EQ(a->receive(rx, 50ms), CanStatus::kTimeout);
}

TEST(CanUserSpace, BusTimeAccountingFollowsBitTimeModel) {
  const std::string name = uniqueName("pace");
  auto a = makeBus(cfgFor(name, true));
  auto b = makeBus(cfgFor(name, false));
  waitForClients(*a, 2);
  constexpr int kFrames = 20;
  for (int i = 0; i < kFrames; ++i)
    ASSERT_EQ(a->send(frameWith(0x181, 12, static_cast<uint8_t>(i), FrameFormat::kFd), FrameFormat::kFd),
              CanStatus::kOk);
  auto got = receiveN(*b, kFrames);
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) EXPECT_EQ(got[i].frame.data[0], i) << "order kept";
  const HubStats s = static_cast<UserSpaceBus&>(*a).hub()->stats();
  // 12-byte FD frame with BRS: 33 nominal + 154 data bits (hand count in can_frame_test) = 63.8 us.
  EXPECT_EQ(s.framesOnBus, static_cast<uint64_t>(kFrames));
  EXPECT_EQ(s.nominalBits, 33u * kFrames);
  EXPECT_EQ(s.dataBits, 154u * kFrames);
  EXPECT_EQ(s.busyTime.count(), 63'800 * kFrames);
  // A burst is faster than the bus: frames had to wait for their slot.
  EXPECT_GE(s.maxQueueDepth, 2u);
}

TEST(CanUserSpace, DropEveryNthIsExact) {
  const std::string name = uniqueName("dropn");
  BusConfig hc = cfgFor(name, true);
  hc.faults.dropEveryNth = 3;
  auto a = makeBus(hc);
  auto b = makeBus(cfgFor(name, false));
  waitForClients(*a, 2);
  for (int i = 1; i <= 31; ++i)  // frame 31 is not a multiple of 3: it ends the run
    ASSERT_EQ(
        a->send(frameWith(0x181, 1, static_cast<uint8_t>(i), FrameFormat::kClassic), FrameFormat::kClassic),
        CanStatus::kOk);
  std::vector<int> seen;
  RxFrame rx;
  while (b->receive(rx, 2s) == CanStatus::kOk) {
    seen.push_back(rx.frame.data[0]);
    if (rx.frame.data[0] == 31) break;
  }
  std::vector<int> expected;
  for (int i = 1; i <= 31; ++i)
    if (i % 3 != 0) expected.push_back(i);
  EXPECT_EQ(seen, expected);
  EXPECT_EQ(static_cast<UserSpaceBus&>(*a).hub()->stats().framesDropped, 10u);
}

TEST(CanUserSpace, RandomDropIsDeterministicPerSeed) {
  auto run = [](uint64_t seed) {
    const std::string name = uniqueName("dropp");
    BusConfig hc = cfgFor(name, true);
    hc.faults.dropProbability = 0.3;
    hc.faults.seed = seed;
    auto a = makeBus(hc);
    auto b = makeBus(cfgFor(name, false));
    waitForClients(*a, 2);
    for (int i = 0; i < 100; ++i)
      EXPECT_EQ(
          a->send(frameWith(0x181, 1, static_cast<uint8_t>(i), FrameFormat::kClassic), FrameFormat::kClassic),
          CanStatus::kOk);
    // Wait (bounded) until the hub has put all 100 frames on the bus and delivered or dropped each,
    // then collect exactly the delivered ones: no timing assumption.
    UserSpaceBusHub& hub = *static_cast<UserSpaceBus&>(*a).hub();
    for (int i = 0; i < 2000; ++i) {
      const HubStats st = hub.stats();
      if (st.framesOnBus == 100 && st.framesDelivered + st.framesDropped == 100) break;
      std::this_thread::sleep_for(2ms);
    }
    const HubStats st = hub.stats();
    EXPECT_EQ(st.framesDelivered + st.framesDropped, 100u);
    std::vector<int> seen;
    RxFrame rx;
    while (seen.size() < st.framesDelivered && b->receive(rx, 5s) == CanStatus::kOk)
      seen.push_back(rx.frame.data[0]);
    return seen;
  };
  const auto r1 = run(42), r2 = run(42), r3 = run(7);
  EXPECT_EQ(r1, r2);
  EXPECT_NE(r1, r3);
  // 100 draws at p = 0.3: 30 expected drops; [10, 50] is > 6 sigma wide.
  EXPECT_GT(r1.size(), 50u);
  EXPECT_LT(r1.size(), 90u);
}

TEST(CanUserSpace, InjectedErrorFramesAndBusOffRecovery) {
  const std::string name = uniqueName("err");
  auto a = makeBus(cfgFor(name, true));
  BusConfig quiet = cfgFor(name, false);
  quiet.errorMask = 0;  // this endpoint does not subscribe to error frames
  auto b = makeBus(quiet);
  waitForClients(*a, 2);
  UserSpaceBusHub& hub = *static_cast<UserSpaceBus&>(*a).hub();
  const uint8_t passive[CAN_ERR_DLC] = {0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 130, 0};
  hub.injectErrorFrame(CAN_ERR_CRTL | CAN_ERR_CNT, passive);
  RxFrame rx;
  ASSERT_EQ(a->receive(rx, 2s), CanStatus::kOk);
  ASSERT_TRUE(rx.isError());
  EXPECT_EQ(a->state(), BusState::kErrorPassive);

  hub.setBusOff(true);
  ASSERT_EQ(a->receive(rx, 2s), CanStatus::kOk);
  EXPECT_EQ(a->state(), BusState::kBusOff);
  // b did not see the error frame (mask 0) so it still sends; the hub refuses while bus-off.
  ASSERT_EQ(b->send(frameWith(0x181, 2, 0, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  EXPECT_EQ(a->receive(rx, 100ms), CanStatus::kTimeout);
  EXPECT_EQ(hub.stats().framesRefusedBusOff, 1u);
  // b's mask discards the two error frames (passive, bus-off) when it reads the medium.
  EXPECT_EQ(b->receive(rx, 100ms), CanStatus::kTimeout);
  EXPECT_EQ(b->counters().rxErrorFrames, 0u);
  EXPECT_EQ(b->counters().rxFiltered, 2u);
  EXPECT_EQ(b->state(), BusState::kErrorActive) << "masked error classes are invisible, as with SocketCAN";

  hub.setBusOff(false);
  ASSERT_EQ(a->receive(rx, 2s), CanStatus::kOk);
  EXPECT_EQ(a->state(), BusState::kRestarted);
  ASSERT_EQ(b->send(frameWith(0x182, 2, 0, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  ASSERT_EQ(a->receive(rx, 2s), CanStatus::kOk);
  EXPECT_EQ(rx.id(), 0x182u);
}

TEST(CanUserSpace, FiltersApplyOnEndpoint) {
  const std::string name = uniqueName("filt");
  auto a = makeBus(cfgFor(name, true));
  BusConfig fc = cfgFor(name, false);
  fc.filters = {can_filter{0x181, CAN_SFF_MASK}};
  auto b = makeBus(fc);
  waitForClients(*a, 2);
  ASSERT_EQ(a->send(frameWith(0x182, 1, 0, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  ASSERT_EQ(a->send(frameWith(0x181, 1, 0, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  RxFrame rx;
  ASSERT_EQ(b->receive(rx, 2s), CanStatus::kOk);
  EXPECT_EQ(rx.id(), 0x181u);
  EXPECT_EQ(b->counters().rxFiltered, 1u);
}

TEST(CanUserSpace, AttachWithoutHubFailsClearly) {
  try {
    makeBus(cfgFor(uniqueName("nohub"), false));
    FAIL() << "attached to a bus that has no hub";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no hub"), std::string::npos) << e.what();
  }
}

// In-process medium used by the CANopen tests: same broadcast / bus-off semantics, no timing.
#include "toro_can/memory_bus.hpp"

TEST(CanMemoryBus, BroadcastBusOffAndFilters) {
  auto m = MemoryBusMedium::create(4);
  auto a = m->attach("a");
  auto b = m->attach("b");
  auto c = m->attach("c");
  c->setFilters({can_filter{0x200, 0x700}}, 0);
  RxFrame rx;
  ASSERT_EQ(a->send(frameWith(0x181, 12, 1, FrameFormat::kFd), FrameFormat::kFd), CanStatus::kOk);
  ASSERT_EQ(b->receive(rx, 0ms), CanStatus::kOk);
  EXPECT_EQ(rx.frame.len, 12);
  EXPECT_EQ(a->receive(rx, 0ms), CanStatus::kTimeout) << "not delivered to the sender";
  EXPECT_EQ(c->receive(rx, 0ms), CanStatus::kTimeout) << "0x181 filtered";
  for (int i = 0; i < 6; ++i)
    a->send(frameWith(0x201, 1, static_cast<uint8_t>(i), FrameFormat::kClassic), FrameFormat::kClassic);
  int got = 0;
  while (c->receive(rx, 0ms) == CanStatus::kOk) ++got;
  EXPECT_EQ(got, 4) << "bounded queue of 4 keeps the first 4";
  while (b->receive(rx, 0ms) == CanStatus::kOk) {  // b's queue is full of 0x201 frames
  }
  m->setBusOff(true);
  ASSERT_EQ(b->receive(rx, 0ms), CanStatus::kOk);
  EXPECT_TRUE(rx.isError());
  EXPECT_EQ(b->state(), BusState::kBusOff);
  EXPECT_EQ(b->send(frameWith(0x100, 1, 0, FrameFormat::kClassic), FrameFormat::kClassic),
            CanStatus::kBusOff);
  EXPECT_EQ(c->send(frameWith(0x100, 1, 0, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kBusOff)
      << "the medium refuses even for endpoints that masked the error frame";
}

TEST(CanUserSpace, RunDirSocketPath) {
  char tmpl[] = "/tmp/toro_can_test_XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  BusConfig hc = cfgFor("rundir_bus", true);
  hc.runDir = tmpl;
  {
    auto a = makeBus(hc);
    BusConfig cc = hc;
    cc.startHub = false;
    auto b = makeBus(cc);
    waitForClients(*a, 2);
    EXPECT_TRUE(std::filesystem::exists(std::string(tmpl) + "/rundir_bus.canbus"));
    ASSERT_EQ(a->send(frameWith(0x123, 2, 7, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
    RxFrame rx;
    ASSERT_EQ(b->receive(rx, 2s), CanStatus::kOk);
    EXPECT_EQ(rx.id(), 0x123u);
  }
  EXPECT_FALSE(std::filesystem::exists(std::string(tmpl) + "/rundir_bus.canbus")) << "hub removes its socket";
  std::filesystem::remove_all(tmpl);
}

TEST(CanUserSpace, ExtraDelayHoldsFramesBack) {
  // Robust in both directions under load: the frame may not arrive early (hub holds it), and it
  // arrives eventually; no upper bound on lateness is asserted.
  BusConfig hc = cfgFor(uniqueName("delay"), true);
  hc.faults.extraDelay = 300ms;
  auto a = makeBus(hc);
  BusConfig cc = hc;
  cc.startHub = false;
  auto b = makeBus(cc);
  waitForClients(*a, 2);
  const auto sent = std::chrono::steady_clock::now();
  ASSERT_EQ(a->send(frameWith(0x181, 1, 0, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  RxFrame rx;
  ASSERT_EQ(b->receive(rx, 5s), CanStatus::kOk);
  EXPECT_GE(rx.stamp - sent, 300ms);
}

// With a delivery quantum the hub delivers at most once per quantum: a frame due right after a
// delivery waits for the quantum (never less), and the frames due by then come together. Lower
// bounds only (robust under load), plus the batching: the two later frames arrive in one delivery.
TEST(CanUserSpace, DeliveryQuantumBatchesFramesAndNeverDeliversEarly) {
  BusConfig hc = cfgFor(uniqueName("quantum"), true);
  hc.deliveryQuantum = 300ms;
  auto a = makeBus(hc);
  BusConfig cc = hc;
  cc.startHub = false;
  auto b = makeBus(cc);
  waitForClients(*a, 2);
  ASSERT_EQ(a->send(frameWith(0x181, 8, 0, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  RxFrame first, second, third;
  ASSERT_EQ(b->receive(first, 5s), CanStatus::kOk);
  ASSERT_EQ(a->send(frameWith(0x182, 8, 1, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  ASSERT_EQ(a->send(frameWith(0x183, 8, 2, FrameFormat::kClassic), FrameFormat::kClassic), CanStatus::kOk);
  ASSERT_EQ(b->receive(second, 5s), CanStatus::kOk);
  ASSERT_EQ(b->receive(third, 5s), CanStatus::kOk);
  EXPECT_EQ(second.frame.can_id, 0x182u);
  EXPECT_EQ(third.frame.can_id, 0x183u);
  EXPECT_GE(second.stamp - first.stamp, 250ms) << "delivered before the quantum ended";
  // Both were due (bus time ~0.1 ms each) when the quantum ended: one batch, not two quanta apart.
  EXPECT_LT(third.stamp - second.stamp, 250ms);
}

// A hub thread that does not read for a while (starved on a loaded machine) must not make the
// endpoint refuse frames: 1000 frames (~30 ticks of the master's 32 RPDO + SYNC frames) queue up in
// the socket. Here the hub is bound but its thread never runs.
TEST(CanUserSpace, EndpointQueuesFramesWhileTheHubIsNotReading) {
  std::FILE* f = std::fopen("/proc/sys/net/core/wmem_max", "r");
  long wmemMax = 0;
  if (f) {
    if (std::fscanf(f, "%ld", &wmemMax) != 1) wmemMax = 0;
    std::fclose(f);
  }
  if (::geteuid() != 0 && wmemMax < kUserSpaceSendBufferBytes)
    GTEST_SKIP() << "net.core.wmem_max " << wmemMax << " < " << kUserSpaceSendBufferBytes
                 << " and not root: the larger send buffer cannot be granted here";
  const std::string name = uniqueName("stall");
  UserSpaceBusHub hub(cfgFor(name, false));  // not started: nobody reads the endpoint's socket
  UserSpaceBus ep(cfgFor(name, false));
  const canfd_frame fr = frameWith(0x201, 8, 1, FrameFormat::kFd);
  int sent = 0;
  for (int i = 0; i < 1000 && ep.send(fr, FrameFormat::kFd) == CanStatus::kOk; ++i) ++sent;
  EXPECT_EQ(sent, 1000);
  EXPECT_EQ(ep.counters().txWouldBlock, 0u);
}

// ---------------------------------------------------------------------------------------- batching

namespace {

// Frame `seq` of a burst: its number in the identifier and in the first two payload bytes.
TxFrame burstFrame(std::size_t seq) {
  TxFrame t;
  t.format = FrameFormat::kFd;
  t.frame =
      frameWith(static_cast<canid_t>(0x100 + seq % 0x600), 8, static_cast<uint8_t>(seq), FrameFormat::kFd);
  t.frame.data[0] = static_cast<uint8_t>(seq & 0xFF);
  t.frame.data[1] = static_cast<uint8_t>(seq >> 8);
  return t;
}

// Expects `bus` to receive frames 0..count-1 of a burst, each once, in order, and nothing more.
void expectBurstInOrder(CanBus& bus, std::size_t count, const char* who) {
  RxFrame rx;
  for (std::size_t seq = 0; seq < count; ++seq) {
    ASSERT_EQ(bus.receive(rx, 2s), CanStatus::kOk)
        << who << ": frame " << seq << " of " << count << " missing";
    const TxFrame want = burstFrame(seq);
    ASSERT_EQ(rx.frame.can_id, want.frame.can_id) << who << ": frame " << seq << " out of order";
    ASSERT_EQ(rx.frame.len, want.frame.len) << who << ": frame " << seq;
    ASSERT_EQ(std::memcmp(rx.frame.data, want.frame.data, want.frame.len), 0) << who << ": frame " << seq;
  }
  EXPECT_EQ(bus.receive(rx, 50ms), CanStatus::kTimeout) << who << ": more frames than were sent";
}

}  // namespace

TEST(CanUserSpaceBatch, SendBatchLargerThanOneSystemCallArrivesInOrderAtEveryOtherEndpoint) {
  const std::string name = uniqueName("batch");
  auto a = makeBus(cfgFor(name, true));
  auto b = makeBus(cfgFor(name, false));
  auto c = makeBus(cfgFor(name, false));
  waitForClients(*a, 3);
  constexpr std::size_t kN = 5 * kUserSpaceBatch + 7;  // several sendmmsg calls and hub batches
  std::vector<TxFrame> burst;
  for (std::size_t i = 0; i < kN; ++i) burst.push_back(burstFrame(i));
  std::vector<CanStatus> status(kN, CanStatus::kIoError);
  EXPECT_EQ(b->sendBatch(burst.data(), kN, status.data()), kN);
  for (std::size_t i = 0; i < kN; ++i) ASSERT_EQ(status[i], CanStatus::kOk) << "frame " << i;
  EXPECT_EQ(b->counters().txFrames, kN);
  expectBurstInOrder(*a, kN, "a");
  expectBurstInOrder(*c, kN, "c");
  RxFrame rx;
  EXPECT_EQ(b->receive(rx, 50ms), CanStatus::kTimeout) << "a frame came back to its sender";
  const HubStats s = static_cast<UserSpaceBus&>(*a).hub()->stats();
  EXPECT_EQ(s.framesOnBus, kN);
  EXPECT_EQ(s.framesDelivered, 2 * kN);
  EXPECT_EQ(s.deliveryOverflows, 0u);
}

TEST(CanUserSpaceBatch, BurstOfSingleSendsIsDrainedCompletelyAndInOrder) {
  // 1000 frames sent one by one as fast as possible: the hub reads them kUserSpaceBatch at a time (256
  // per wake-up at most) and must lose or reorder none of them.
  const std::string name = uniqueName("burst");
  auto a = makeBus(cfgFor(name, true));
  auto b = makeBus(cfgFor(name, false));
  auto c = makeBus(cfgFor(name, false));
  waitForClients(*a, 3);
  constexpr std::size_t kN = 1000;
  for (std::size_t i = 0; i < kN; ++i) {
    const TxFrame t = burstFrame(i);
    ASSERT_EQ(b->send(t.frame, t.format), CanStatus::kOk) << "frame " << i;
  }
  expectBurstInOrder(*a, kN, "a");
  expectBurstInOrder(*c, kN, "c");
}

TEST(CanUserSpaceBatch, MoreDueFramesThanOneDeliveryBatchAreAllDelivered) {
  // With a 30 ms delivery quantum the whole burst (~14 ms of bus time) falls due at once: the hub hands
  // it to each receiver in several sendmmsg calls of kUserSpaceBatch frames.
  const std::string name = uniqueName("due");
  BusConfig hc = cfgFor(name, true);
  hc.deliveryQuantum = 30ms;
  auto a = makeBus(hc);
  auto b = makeBus(cfgFor(name, false));
  auto c = makeBus(cfgFor(name, false));
  waitForClients(*a, 3);
  constexpr std::size_t kN = 3 * kUserSpaceBatch + 1;
  std::vector<TxFrame> burst;
  for (std::size_t i = 0; i < kN; ++i) burst.push_back(burstFrame(i));
  std::vector<CanStatus> status(kN);
  ASSERT_EQ(a->sendBatch(burst.data(), kN, status.data()), kN);
  expectBurstInOrder(*b, kN, "b");
  expectBurstInOrder(*c, kN, "c");
  EXPECT_GT(static_cast<UserSpaceBus&>(*a).hub()->stats().maxQueueDepth, kUserSpaceBatch)
      << "the burst never waited as one batch: the test did not exercise a due batch above the batch size";
}

TEST(CanUserSpaceBatch, SendBatchGivesEachFrameTheStatusSendWould) {
  const std::string name = uniqueName("bstat");
  auto a = makeBus(cfgFor(name, true));
  auto b = makeBus(cfgFor(name, false));
  waitForClients(*a, 2);
  std::vector<TxFrame> burst;
  for (std::size_t i = 0; i < 6; ++i) burst.push_back(burstFrame(i));
  burst[2].frame.can_id |= CAN_ERR_FLAG;  // error frames cannot be sent
  burst[4].format = FrameFormat::kClassic;
  burst[4].frame.len = 9;  // not a classic length
  std::vector<CanStatus> status(burst.size(), CanStatus::kIoError);
  EXPECT_EQ(b->sendBatch(burst.data(), burst.size(), status.data()), 4u);
  const CanStatus want[] = {CanStatus::kOk, CanStatus::kOk,       CanStatus::kBadFrame,
                            CanStatus::kOk, CanStatus::kBadFrame, CanStatus::kOk};
  for (std::size_t i = 0; i < burst.size(); ++i) EXPECT_EQ(status[i], want[i]) << "frame " << i;
  EXPECT_EQ(b->counters().txFrames, 4u);
  EXPECT_EQ(b->counters().txRejected, 2u);
  RxFrame rx;
  for (const std::size_t seq : {std::size_t{0}, std::size_t{1}, std::size_t{3},
                                std::size_t{5}}) {  // the others in order, the refused ones not on the bus
    ASSERT_EQ(a->receive(rx, 2s), CanStatus::kOk) << "frame " << seq;
    EXPECT_EQ(rx.frame.can_id, burstFrame(seq).frame.can_id) << "frame " << seq;
  }
  EXPECT_EQ(a->receive(rx, 50ms), CanStatus::kTimeout);

  // Bus-off (seen by the endpoint): every frame of a batch is refused with BusOff, as by send().
  static_cast<UserSpaceBus&>(*a).hub()->setBusOff(true);
  ASSERT_EQ(b->receive(rx, 2s), CanStatus::kOk);
  ASSERT_TRUE(rx.isError());
  ASSERT_EQ(b->state(), BusState::kBusOff);
  EXPECT_EQ(b->sendBatch(burst.data(), 2, status.data()), 0u);
  EXPECT_EQ(status[0], CanStatus::kBusOff);
  EXPECT_EQ(status[1], CanStatus::kBusOff);
  EXPECT_EQ(b->counters().txRejected, 4u);
}

TEST(CanUserSpaceBatch, SendBatchToAFullSocketCountsEveryFrameAsWouldBlock) {
  const std::string name = uniqueName("bfull");
  UserSpaceBusHub hub(cfgFor(name, false));  // not started: nobody reads the endpoint's socket
  UserSpaceBus ep(cfgFor(name, false));
  const TxFrame t = burstFrame(1);
  std::size_t sent = 0;
  while (sent < 200000 && ep.send(t.frame, t.format) == CanStatus::kOk) ++sent;
  ASSERT_LT(sent, 200000u) << "the socket never filled";
  const uint64_t blocked = ep.counters().txWouldBlock;
  const TxFrame burst[3] = {burstFrame(1), burstFrame(2), burstFrame(3)};
  CanStatus status[3] = {CanStatus::kOk, CanStatus::kOk, CanStatus::kOk};
  EXPECT_EQ(ep.sendBatch(burst, 3, status), 0u);
  for (CanStatus s : status) EXPECT_EQ(s, CanStatus::kWouldBlock);
  EXPECT_EQ(ep.counters().txWouldBlock, blocked + 3);
  EXPECT_EQ(ep.counters().txFrames, sent);
}

TEST(CanUserSpaceBatch, SendBatchReceiveAndTheHubDoNotAllocate) {
  const std::string name = uniqueName("balloc");
  auto a = makeBus(cfgFor(name, true));
  auto b = makeBus(cfgFor(name, false));
  auto c = makeBus(cfgFor(name, false));
  waitForClients(*a, 3);
  constexpr std::size_t kN = 40;  // a cycle's worth and more
  TxFrame burst[kN];
  for (std::size_t i = 0; i < kN; ++i) burst[i] = burstFrame(i);
  CanStatus status[kN];
  RxFrame rx;
  auto cycle = [&] {
    std::size_t got = b->sendBatch(burst, kN, status);
    for (std::size_t i = 0; i < kN; ++i) got += a->receive(rx, 2s) == CanStatus::kOk;
    for (std::size_t i = 0; i < kN; ++i) got += c->receive(rx, 2s) == CanStatus::kOk;
    return got;
  };
  ASSERT_EQ(cycle(), 3 * kN);  // warm-up: the hub thread's poll list has grown to its clients
  long allocations = 0;
  std::size_t got = 0;
  {
    toro::testing::AllocationCounter counter;  // counts the hub thread's allocations too
    for (int k = 0; k < 5; ++k) got += cycle();
    allocations = counter.count();
  }
  EXPECT_EQ(got, 5 * 3 * kN);
  EXPECT_EQ(allocations, 0) << "the send / hub / receive path allocated";
}
