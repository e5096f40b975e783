// SDO client against the drive model served from a thread over an in-memory bus: expedited and
// segmented transfers, abort decoding, timeout with abort 0x05040000 on the wire, retries after a
// lost answer, late answers never taken for the next request.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "toro_can/memory_bus.hpp"
#include "toro_canopen/drive_model.hpp"
#include "toro_canopen/sdo_client.hpp"

using namespace toro::canopen;
using namespace std::chrono_literals;

namespace {
// Decides per SDO request (counted from 1) what the server does with its answer.
struct AnswerPolicy {
  int drop = 0;   ///< this request's answer is lost
  int delay = 0;  ///< this request's answer is sent late
  std::chrono::milliseconds lateBy{0};
};

struct Server {
  explicit Server(std::shared_ptr<toro::can::MemoryBusMedium> medium, AnswerPolicy policy = {})
      : bus(medium->attach("drive")) {
    DriveModelConfig c;
    c.nodeId = 7;
    c.deviceName = "segmented name of thirty bytes";
    drive = std::make_unique<Cia402Drive>(c);
    OutFrame out[8];
    drive->powerOn(Cia402Drive::Clock::now(), out, 8);
    th = std::thread([this, policy] {
      toro::can::RxFrame rx;
      OutFrame out[8];
      while (!stop) {
        if (bus->receive(rx, 5ms) != toro::can::CanStatus::kOk) continue;
        const bool request =
            rx.id() == sdoRxCobId(7) && decodeSdo(rx.frame, false).kind != SdoMessage::Kind::kAbort;
        const int k = request ? ++requests : 0;
        const std::size_t n = drive->onFrame(rx.frame, rx.format, Cia402Drive::Clock::now(), out, 8);
        if (k != 0 && k == policy.drop) continue;
        if (k != 0 && k == policy.delay) std::this_thread::sleep_for(policy.lateBy);
        for (std::size_t i = 0; i < n; ++i) bus->send(out[i].frame, out[i].format);
      }
    });
  }
  ~Server() {
    stop = true;
    th.join();
  }
  std::unique_ptr<toro::can::MemoryBus> bus;
  std::unique_ptr<Cia402Drive> drive;
  std::atomic<int> requests{0};
  std::atomic<bool> stop{false};
  std::thread th;
};
}  // namespace

TEST(CanopenSdoClient, ExpeditedAndSegmented) {
  auto medium = toro::can::MemoryBusMedium::create();
  auto master = medium->attach("master");
  Server server(medium);
  SdoClient sdo(*master, 500ms);
  uint32_t v = 0;
  ASSERT_TRUE(sdo.uploadU32(7, 0x1000, 0, v).ok());
  EXPECT_EQ(v, 0x00020192u);
  ASSERT_TRUE(sdo.download(7, 0x6060, 0, 10, 1).ok());
  ASSERT_TRUE(sdo.uploadU32(7, 0x6061, 0, v).ok());
  EXPECT_EQ(v, 10u);
  std::vector<uint8_t> name;
  ASSERT_TRUE(sdo.upload(7, 0x1008, 0, name).ok());
  EXPECT_EQ(std::string(name.begin(), name.end()), "segmented name of thirty bytes");
}

TEST(CanopenSdoClient, AbortIsDecoded) {
  auto medium = toro::can::MemoryBusMedium::create();
  auto master = medium->attach("master");
  Server server(medium);
  SdoClient sdo(*master, 500ms);
  const SdoResult r = sdo.download(7, 0x6060, 0, 4, 1);
  EXPECT_EQ(r.status, SdoStatus::kAborted);
  EXPECT_EQ(r.abortCode, 0x06090030u);
  const std::string d = r.describe(7, 0x6060, 0);
  EXPECT_NE(d.find("node 7 object 0x6060:00"), std::string::npos) << d;
  EXPECT_NE(d.find("invalid value for parameter"), std::string::npos) << d;
}

TEST(CanopenSdoClient, TimeoutSendsAbort) {
  auto medium = toro::can::MemoryBusMedium::create();
  auto master = medium->attach("master");
  auto sniffer = medium->attach("sniffer");
  SdoClient sdo(*master, 20ms);
  const SdoResult r = sdo.download(9, 0x6060, 0, 10, 1);  // nobody is node 9
  EXPECT_EQ(r.status, SdoStatus::kTimeout);
  EXPECT_EQ(r.abortCode, 0x05040000u);
  toro::can::RxFrame rx;
  ASSERT_EQ(sniffer->receive(rx, 0ms), toro::can::CanStatus::kOk);  // the request
  ASSERT_EQ(sniffer->receive(rx, 0ms), toro::can::CanStatus::kOk);  // the abort
  EXPECT_EQ(rx.id(), 0x609u);
  const SdoMessage m = decodeSdo(rx.frame, false);
  EXPECT_EQ(m.kind, SdoMessage::Kind::kAbort);
  EXPECT_EQ(m.abortCode, 0x05040000u);
  EXPECT_EQ(m.index, 0x6060);
}

TEST(CanopenSdoClient, OtherFramesGoToSink) {
  auto medium = toro::can::MemoryBusMedium::create();
  auto master = medium->attach("master");
  auto other = medium->attach("other");
  SdoClient sdo(*master, 20ms);
  int seen = 0;
  sdo.setOtherFrameSink([&](const toro::can::RxFrame& rx) { seen += rx.id() == 0x705u; });
  canfd_frame hb;
  encodeHeartbeat(5, NmtState::kPreOperational, hb);
  other->send(hb, FrameFormat::kClassic);
  EXPECT_EQ(sdo.download(9, 0x1017, 0, 100, 2).status, SdoStatus::kTimeout);
  EXPECT_EQ(seen, 1);
}

// The answer to the first request is lost on the bus: the client times out, aborts, starts the same
// transfer again and succeeds, telling the caller about the retry.
TEST(CanopenSdoClient, LostAnswerIsRetried) {
  auto medium = toro::can::MemoryBusMedium::create();
  auto master = medium->attach("master");
  Server server(medium, AnswerPolicy{.drop = 1});
  SdoClient sdo(*master, 30ms, 2);
  std::vector<int> attempts;
  sdo.setRetryNotice([&](uint8_t node, uint16_t index, uint8_t sub, int attempt, int of) {
    EXPECT_EQ(node, 7);
    EXPECT_EQ(index, 0x6060);
    EXPECT_EQ(sub, 0);
    EXPECT_EQ(of, 3);
    attempts.push_back(attempt);
  });
  const SdoResult r = sdo.download(7, 0x6060, 0, 10, 1);
  ASSERT_TRUE(r.ok()) << r.describe(7, 0x6060, 0);
  EXPECT_EQ(server.drive->modeOfOperation(), 10);
  EXPECT_EQ(sdo.retriesDone(), 1u);
  EXPECT_EQ(attempts, std::vector<int>{2});
  EXPECT_EQ(server.requests, 2);
}

TEST(CanopenSdoClient, LostUploadAnswerIsRetried) {
  auto medium = toro::can::MemoryBusMedium::create();
  auto master = medium->attach("master");
  Server server(medium, AnswerPolicy{.drop = 1});
  SdoClient sdo(*master, 30ms, 1);
  uint32_t v = 0;
  const SdoResult r = sdo.uploadU32(7, 0x1000, 0, v);
  ASSERT_TRUE(r.ok()) << r.describe(7, 0x1000, 0);
  EXPECT_EQ(v, 0x00020192u);
  EXPECT_EQ(sdo.retriesDone(), 1u);
  EXPECT_EQ(server.requests, 2);
}

// With retries, an absent node still ends in a timeout after retries + 1 requests, each aborted.
TEST(CanopenSdoClient, RetriesAreBounded) {
  auto medium = toro::can::MemoryBusMedium::create();
  auto master = medium->attach("master");
  auto sniffer = medium->attach("sniffer");
  SdoClient sdo(*master, 10ms, 2);
  int notices = 0;
  sdo.setRetryNotice([&](uint8_t, uint16_t, uint8_t, int, int) { ++notices; });
  uint32_t v = 0;
  const SdoResult r = sdo.uploadU32(9, 0x1000, 0, v);
  EXPECT_EQ(r.status, SdoStatus::kTimeout);
  EXPECT_EQ(notices, 2);
  int requests = 0, aborts = 0;
  toro::can::RxFrame rx;
  while (sniffer->receive(rx, 0ms) == toro::can::CanStatus::kOk) {
    ASSERT_EQ(rx.id(), 0x609u);
    const SdoMessage m = decodeSdo(rx.frame, false);
    requests += m.kind == SdoMessage::Kind::kUploadInitiate;
    aborts += m.kind == SdoMessage::Kind::kAbort;
  }
  EXPECT_EQ(requests, 3);
  EXPECT_EQ(aborts, 3);
}

// The first answer comes after the client gave up: the retry takes it (same object), and the
// server's answer to the retry, arriving later, is skipped instead of being taken for the answer of
// the next request (another object).
TEST(CanopenSdoClient, LateAnswerIsNotTakenForTheNextRequest) {
  auto medium = toro::can::MemoryBusMedium::create();
  auto master = medium->attach("master");
  Server server(medium, AnswerPolicy{.delay = 1, .lateBy = 60ms});
  SdoClient sdo(*master, 40ms, 3);
  ASSERT_TRUE(sdo.download(7, 0x6060, 0, 10, 1).ok());
  EXPECT_EQ(sdo.retriesDone(), 1u);
  uint32_t v = 0;
  const SdoResult r = sdo.uploadU32(7, 0x6061, 0, v);
  ASSERT_TRUE(r.ok()) << r.describe(7, 0x6061, 0);
  EXPECT_EQ(v, 10u);
  EXPECT_EQ(sdo.staleAnswers(), 1u);
  EXPECT_EQ(sdo.retriesDone(), 1u) << "the second transfer needed no retry";
}
