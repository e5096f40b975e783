// SocketCAN bus: opening must fail with a clear error where the kernel has no AF_CAN; the loopback
// tests need a real vcan0 and are skipped otherwise.
#include <gtest/gtest.h>

#include <string>

#include "toro_can/socketcan_bus.hpp"

using namespace toro::can;

TEST(CanSocketCan, OpenFailsClearlyWithoutKernelSupport) {
  std::string why;
  if (SocketCanBus::kernelSupportsCan(&why)) GTEST_SKIP() << "kernel supports AF_CAN; nothing to check here";
  BusConfig cfg;
  cfg.kind = BusConfig::Kind::kSocketCan;
  cfg.name = "can0";
  try {
    auto bus = makeBus(cfg);
    FAIL() << "makeBus succeeded without AF_CAN support";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("can0"), std::string::npos) << msg;
    EXPECT_NE(msg.find("AF_CAN"), std::string::npos) << msg;
    EXPECT_NE(msg.find("no CAN support"), std::string::npos) << msg;
  }
}

TEST(CanSocketCan, VcanLoopbackFdAndFilters) {
  std::string why;
  if (!SocketCanBus::kernelSupportsCan(&why)) GTEST_SKIP() << "no SocketCAN on this kernel: " << why;
  BusConfig cfg;
  cfg.kind = BusConfig::Kind::kSocketCan;
  cfg.name = "vcan0";
  std::unique_ptr<CanBus> a, b;
  try {
    a = makeBus(cfg);
    cfg.filters = {can_filter{0x181, CAN_SFF_MASK}};
    b = makeBus(cfg);
  } catch (const std::exception& e) {
    GTEST_SKIP() << "vcan0 not available: " << e.what();
  }
  canfd_frame f;
  const uint8_t p[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  ASSERT_EQ(buildFrame(0x182, false, p, FrameFormat::kFd, true, f), CanStatus::kOk);
  ASSERT_EQ(a->send(f, FrameFormat::kFd), CanStatus::kOk);
  ASSERT_EQ(buildFrame(0x181, false, p, FrameFormat::kFd, true, f), CanStatus::kOk);
  ASSERT_EQ(a->send(f, FrameFormat::kFd), CanStatus::kOk);
  RxFrame rx;
  ASSERT_EQ(b->receive(rx, std::chrono::milliseconds(200)), CanStatus::kOk);
  EXPECT_EQ(rx.id(), 0x181u);  // 0x182 filtered by the kernel
  EXPECT_EQ(rx.format, FrameFormat::kFd);
  EXPECT_EQ(rx.frame.len, 12);
}
