// Unit tests of the candump log writer and the tracing bus: the exact can-utils line format
// (3 or 8 hex ID digits, uppercase data, error flag) and one line per frame sent or received.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "can/candump_log.hpp"
#include "can/loopback_bus.hpp"
#include "can/tracing_bus.hpp"

namespace {

using hhv::can::candump_line;
using hhv::can::Frame;

Frame frame_of(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  Frame f;
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(bytes.size());
  std::uint8_t i = 0;
  for (auto b : bytes) f.data[i++] = b;
  return f;
}

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(CandumpLog, StandardFrameLineMatchesCandumpL) {
  EXPECT_EQ(candump_line(1436509052249713ULL, "vcan0",
                         frame_of(0x44, {0x2A, 0x36, 0x6C, 0x2A, 0x36, 0x6C, 0x2A, 0x36})),
            "(1436509052.249713) vcan0 044#2A366C2A366C2A36");
}

TEST(CandumpLog, SmallTimesArePaddedAndDataIsUppercase) {
  EXPECT_EQ(candump_line(10000, "loopback", frame_of(0x190, {0xab, 0x0c})),
            "(0000000000.010000) loopback 190#AB0C");
  EXPECT_EQ(candump_line(0, "can0", frame_of(0x7FF, {})), "(0000000000.000000) can0 7FF#");
}

TEST(CandumpLog, ExtendedAndErrorFramesUseEightDigits) {
  EXPECT_EQ(candump_line(1, "can0", frame_of(0x18DAF110, {0x01})),
            "(0000000000.000001) can0 18DAF110#01");
  EXPECT_EQ(candump_line(1, "can0", frame_of(0x004, {0, 0, 0, 0, 0, 0, 0, 0}), true),
            "(0000000000.000001) can0 20000004#0000000000000000");
}

TEST(CandumpLog, WriterWritesOneLinePerFrame) {
  const auto path = std::filesystem::temp_directory_path() / "hhv_test_candump.log";
  {
    hhv::can::CandumpLogWriter log(path.string(), "vcan0");
    log.write(1000, frame_of(0x80, {1, 2, 3, 4, 5, 6, 7, 8}));
    log.write(2000, frame_of(0x90, {0xFF}));
    EXPECT_EQ(log.lines(), 2U);
  }
  EXPECT_EQ(read_all(path),
            "(0000000000.001000) vcan0 080#0102030405060708\n"
            "(0000000000.002000) vcan0 090#FF\n");
  std::filesystem::remove(path);
}

TEST(CandumpLog, AnUnwritablePathIsOneClearError) {
  try {
    hhv::can::CandumpLogWriter log("/nonexistent-folder/x.log", "vcan0");
    FAIL() << "expected BusError";
  } catch (const hhv::can::BusError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/nonexistent-folder/x.log"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos);
  }
}

TEST(TracingBus, LogsSentFramesWithTheClockAndReceivedOnesWithTheirStamp) {
  const auto path = std::filesystem::temp_directory_path() / "hhv_test_tracing.log";
  hhv::can::LoopbackHub hub;
  hub.set_clock([] { return std::uint64_t{5000}; });
  auto plant = hub.connect();
  auto ecu = hub.connect();
  {
    hhv::can::CandumpLogWriter log(path.string(), plant->interface_name());
    hhv::can::TracingBus traced(*plant, log, [] { return std::uint64_t{7000}; });
    traced.send(frame_of(0x100, {0x11}));
    ecu->send(frame_of(0x90, {0x22}));
    ASSERT_TRUE(traced.receive(std::chrono::microseconds(0)).has_value());
    EXPECT_FALSE(traced.receive(std::chrono::microseconds(0)).has_value());
  }
  EXPECT_EQ(read_all(path),
            "(0000000000.007000) loopback 100#11\n"
            "(0000000000.005000) loopback 090#22\n");
  std::filesystem::remove(path);
}

}  // namespace
