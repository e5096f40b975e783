// SDO client against the drive model served from a thread over an in-memory bus: expedited and
// segmented transfers, abort decoding, timeout with abort 0x05040000 on the wire.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "toro_can/memory_bus.hpp"
#include "toro_canopen/drive_model.hpp"
#include "toro_canopen/sdo_client.hpp"

using namespace toro::canopen;
using namespace std::chrono_literals;

namespace {
struct Server {
  explicit Server(std::shared_ptr<toro::can::MemoryBusMedium> medium) : bus(medium->attach("drive")) {
    DriveModelConfig c;
    c.nodeId = 7;
    c.deviceName = "segmented name of thirty bytes";
    drive = std::make_unique<Cia402Drive>(c);
    OutFrame out[8];
    drive->powerOn(Cia402Drive::Clock::now(), out, 8);
    th = std::thread([this] {
      toro::can::RxFrame rx;
      OutFrame out[8];
      while (!stop) {
        if (bus->receive(rx, 5ms) != toro::can::CanStatus::Ok) continue;
        const std::size_t n = drive->onFrame(rx.frame, rx.format, Cia402Drive::Clock::now(), out, 8);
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
  EXPECT_EQ(r.status, SdoStatus::Aborted);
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
  EXPECT_EQ(r.status, SdoStatus::Timeout);
  EXPECT_EQ(r.abortCode, 0x05040000u);
  toro::can::RxFrame rx;
  ASSERT_EQ(sniffer->receive(rx, 0ms), toro::can::CanStatus::Ok);  // the request
  ASSERT_EQ(sniffer->receive(rx, 0ms), toro::can::CanStatus::Ok);  // the abort
  EXPECT_EQ(rx.id(), 0x609u);
  const SdoMessage m = decodeSdo(rx.frame, false);
  EXPECT_EQ(m.kind, SdoMessage::Kind::Abort);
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
  encodeHeartbeat(5, NmtState::PreOperational, hb);
  other->send(hb, FrameFormat::Classic);
  EXPECT_EQ(sdo.download(9, 0x1017, 0, 100, 2).status, SdoStatus::Timeout);
  EXPECT_EQ(seen, 1);
}
