// Unit tests of the SocketCAN transport: each way opening fails gives one clear line; where the
// kernel has SocketCAN and vcan0 exists (e.g. under tools/vcan-vm), two sockets exchange frames.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "can/socketcan_bus.hpp"

namespace {

using hhv::can::BusError;
using hhv::can::SocketCanBus;
using namespace std::chrono_literals;

std::string open_error(const std::string& name) {
  try {
    SocketCanBus bus(name);
  } catch (const BusError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(SocketCanBus, ANameOfIfnamsizCharactersIsRejected) {
  const std::string message = open_error("vcan0123456789ab");  // 16 characters
  EXPECT_TRUE(contains(message, "IFNAMSIZ")) << message;
  EXPECT_TRUE(contains(message, "16 characters")) << message;
  EXPECT_FALSE(contains(message, "\n"));
}

TEST(SocketCanBus, AnUnknownInterfaceSaysHowToCreateVcanOrUseTheVm) {
  const std::string message = open_error("hhvnosuch7");
  EXPECT_TRUE(contains(message, "'hhvnosuch7' does not exist")) << message;
  EXPECT_TRUE(contains(message, "tools/vcan-vm --")) << message;
  if (hhv::can::kernel_has_socketcan()) {
    EXPECT_TRUE(contains(message, "ip link add dev hhvnosuch7 type vcan")) << message;
  } else {
    EXPECT_TRUE(contains(message, "no SocketCAN")) << message;
  }
  EXPECT_FALSE(contains(message, "\n"));
}

TEST(SocketCanBus, ANonCanInterfaceIsRejected) {
  const std::string message = open_error("lo");
  ASSERT_FALSE(message.empty());
  if (hhv::can::kernel_has_socketcan()) {
    EXPECT_TRUE(contains(message, "not a CAN interface")) << message;
  } else {
    EXPECT_TRUE(contains(message, "no SocketCAN")) << message;
    EXPECT_TRUE(contains(message, "tools/vcan-vm")) << message;
  }
}

TEST(SocketCanBus, TwoSocketsOnVcan0ExchangeFramesWithTimestamps) {
  if (!hhv::can::kernel_has_socketcan()) {
    GTEST_SKIP() << "this kernel has no SocketCAN; run under tools/vcan-vm -- to test it";
  }
  std::unique_ptr<SocketCanBus> a, b;
  try {
    a = std::make_unique<SocketCanBus>("vcan0");
    b = std::make_unique<SocketCanBus>("vcan0");
  } catch (const BusError& e) {
    GTEST_SKIP() << e.what();
  }
  hhv::can::Frame f;
  f.id = 0x100;  // PLANT_WHEEL: passes the DBC filter
  f.dlc = 8;
  f.data[7] = 0xA5;
  hhv::can::Frame outside = f;
  outside.id = 0x555;  // not in the DBC: filtered by the kernel
  ASSERT_TRUE(a->send(outside));
  ASSERT_TRUE(a->send(f));
  auto got = b->receive(1s);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->frame.id, 0x100U);
  EXPECT_EQ(got->frame.data[7], 0xA5);
  EXPECT_GT(got->timestamp_us, 0U);
  EXPECT_FALSE(b->receive(50ms).has_value());
  EXPECT_FALSE(a->receive(0us).has_value());  // no echo of its own frames
  b->shutdown();
  EXPECT_FALSE(b->receive(1s).has_value());
}

}  // namespace
