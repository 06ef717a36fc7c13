// Unit tests of the in-process loopback bus: every other endpoint gets each frame in order, the
// sender does not, timeouts and shutdown return, overflow and error frames are counted.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "can/loopback_bus.hpp"

namespace {

using hhv::can::Frame;
using hhv::can::LoopbackHub;
using namespace std::chrono_literals;

Frame frame_with(std::uint32_t id, std::uint8_t first_byte) {
  Frame f;
  f.id = id;
  f.dlc = 8;
  f.data[0] = first_byte;
  return f;
}

TEST(LoopbackBus, EveryOtherEndpointReceivesInOrderAndTheSenderDoesNot) {
  LoopbackHub hub;
  auto a = hub.connect();
  auto b = hub.connect();
  auto c = hub.connect();
  for (std::uint8_t i = 0; i < 5; ++i) ASSERT_TRUE(a->send(frame_with(0x100U + i, i)));
  EXPECT_FALSE(a->receive(0us).has_value());
  for (auto* endpoint : {b.get(), c.get()}) {
    for (std::uint8_t i = 0; i < 5; ++i) {
      auto got = endpoint->receive(0us);
      ASSERT_TRUE(got.has_value());
      EXPECT_EQ(got->frame.id, 0x100U + i);
      EXPECT_EQ(got->frame.data[0], i);
      EXPECT_FALSE(got->error_frame);
    }
    EXPECT_FALSE(endpoint->receive(0us).has_value());
    EXPECT_EQ(endpoint->counters().received, 5U);
  }
  EXPECT_EQ(a->counters().sent, 5U);
  EXPECT_EQ(b->counters().sent, 0U);
}

TEST(LoopbackBus, FramesCarryTheHubClock) {
  LoopbackHub hub;
  std::uint64_t now = 1234567;
  hub.set_clock([&now] { return now; });
  auto a = hub.connect();
  auto b = hub.connect();
  a->send(frame_with(0x80, 1));
  now = 2000000;
  a->send(frame_with(0x80, 2));
  EXPECT_EQ(b->receive(0us)->timestamp_us, 1234567U);
  EXPECT_EQ(b->receive(0us)->timestamp_us, 2000000U);
}

TEST(LoopbackBus, ReceiveTimesOutWhenNothingIsSent) {
  LoopbackHub hub;
  auto a = hub.connect();
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(a->receive(20ms).has_value());
  EXPECT_GE(std::chrono::steady_clock::now() - start, 20ms);
}

TEST(LoopbackBus, ABlockedReceiveWakesForAFrameFromAnotherThread) {
  LoopbackHub hub;
  auto a = hub.connect();
  auto b = hub.connect();
  std::thread sender([&] {
    std::this_thread::sleep_for(10ms);
    a->send(frame_with(0x90, 7));
  });
  auto got = b->receive(std::chrono::microseconds(10s));
  sender.join();
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->frame.data[0], 7);
}

TEST(LoopbackBus, ShutdownWakesABlockedReceiveAndStopsSending) {
  LoopbackHub hub;
  auto a = hub.connect();
  auto b = hub.connect();
  std::thread stopper([&] {
    std::this_thread::sleep_for(10ms);
    b->shutdown();
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(b->receive(std::chrono::microseconds(10s)).has_value());
  stopper.join();
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  EXPECT_FALSE(b->send(frame_with(0x90, 1)));
  a->send(frame_with(0x90, 1));  // a shut-down endpoint gets nothing
  EXPECT_FALSE(b->receive(0us).has_value());
}

TEST(LoopbackBus, AFullQueueDropsAndCountsNewFrames) {
  LoopbackHub hub(3);
  auto a = hub.connect();
  auto b = hub.connect();
  for (std::uint8_t i = 0; i < 5; ++i) a->send(frame_with(0x100, i));
  EXPECT_EQ(b->pending(), 3U);
  EXPECT_EQ(b->counters().dropped, 2U);
  EXPECT_EQ(b->receive(0us)->frame.data[0], 0);  // the oldest survive
}

TEST(LoopbackBus, ErrorFramesAreReportedAsSuchAndCounted) {
  LoopbackHub hub;
  auto a = hub.connect();
  Frame error_class;
  error_class.id = 0x004;  // CAN_ERR_CRTL
  error_class.dlc = 8;
  hub.inject_error_frame(error_class);
  auto got = a->receive(0us);
  ASSERT_TRUE(got.has_value());
  EXPECT_TRUE(got->error_frame);
  EXPECT_EQ(got->frame.id, 0x004U);
  EXPECT_EQ(a->counters().error_frames, 1U);
  EXPECT_EQ(a->counters().received, 0U);
}

TEST(LoopbackBus, ADestroyedEndpointLeavesTheHub) {
  LoopbackHub hub;
  auto a = hub.connect();
  {
    auto b = hub.connect();
    EXPECT_EQ(hub.endpoint_count(), 2U);
  }
  EXPECT_EQ(hub.endpoint_count(), 1U);
  EXPECT_TRUE(a->send(frame_with(0x80, 0)));
}

}  // namespace
