// Unit tests of the generated CAN codec (messages.hpp) and of the E2E layer (crc8.hpp, e2e.hpp):
// every failure status, rounding and range edges, counter sequence checks and the 15 -> 0 wrap.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "../fuzz/reference_codec.hpp"
#include "hhv/can/crc8.hpp"
#include "hhv/can/e2e.hpp"
#include "hhv/can/messages.hpp"

namespace {

using hhv::can::E2eReceiverState;
using hhv::can::E2eStatus;
using hhv::can::Frame;
using hhv::can::Status;
namespace e2e = hhv::can::e2e;

/// Bit-by-bit CRC-8/SAE-J1850, written from the catalogue definition independently of the
/// table-driven implementation under test.
std::uint8_t reference_crc8(const std::uint8_t* bytes, std::size_t size) {
  unsigned reg = 0xFF;
  for (std::size_t i = 0; i < size; ++i) {
    for (int bit = 7; bit >= 0; --bit) {
      const unsigned in = (bytes[i] >> bit) & 1U;
      const unsigned top = (reg >> 7) & 1U;
      reg = (reg << 1) & 0xFFU;
      if ((top ^ in) != 0U) reg ^= 0x1DU;
    }
  }
  return static_cast<std::uint8_t>(reg ^ 0xFFU);
}

Frame frame_of(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  Frame f{};
  f.id = id;
  for (auto b : bytes) f.data[f.dlc++] = b;
  return f;
}

hhv::can::PlantWheel<double> some_wheel(std::uint8_t counter) {
  hhv::can::PlantWheel<double> w{};
  w.rear_wheel_speed_rad_s = 42.42;
  w.vehicle_speed_m_s = 12.94;
  w.alive_counter = counter;
  return w;
}

TEST(Crc8SaeJ1850, GivesTheCatalogueCheckValue) {
  const std::uint8_t ascii[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(hhv::can::crc8_sae_j1850(ascii, sizeof ascii), 0x4B);
  EXPECT_EQ(reference_crc8(ascii, sizeof ascii), 0x4B);
}

TEST(Crc8SaeJ1850, TableMatchesBitwiseDefinitionOnRandomData) {
  std::mt19937 rng(20110501);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> length(0, 16);
  for (int trial = 0; trial < 2000; ++trial) {
    std::uint8_t data[16];
    const auto n = static_cast<std::size_t>(length(rng));
    for (std::size_t i = 0; i < n; ++i) data[i] = static_cast<std::uint8_t>(byte(rng));
    ASSERT_EQ(hhv::can::crc8_sae_j1850(data, n), reference_crc8(data, n)) << "trial " << trial;
  }
}

TEST(E2eProtect, WritesCounterNibbleAndCrcOverDataIdAndBytes1To7) {
  Frame f = frame_of(0x100, {0x00, 0xA0, 1, 2, 3, 4, 5, 6});
  ASSERT_EQ(e2e::protect(f, 0x1234, 9), E2eStatus::ok);
  EXPECT_EQ(f.data[1], 0xA9) << "the high nibble of byte 1 belongs to the message";
  const std::uint8_t covered[] = {0x34, 0x12, 0xA9, 1, 2, 3, 4, 5, 6};
  EXPECT_EQ(f.data[0], reference_crc8(covered, sizeof covered));
}

TEST(E2eProtect, RejectsWrongDlcAndCounterAbove15WithoutTouchingTheFrame) {
  Frame short_frame = frame_of(0x100, {0, 0, 0, 0, 0, 0, 0});
  const Frame before = short_frame;
  EXPECT_EQ(e2e::protect(short_frame, 0x1102, 1), E2eStatus::wrong_dlc);
  EXPECT_EQ(0, std::memcmp(before.data, short_frame.data, 8));
  Frame f = frame_of(0x100, {0, 0, 0, 0, 0, 0, 0, 0});
  EXPECT_EQ(e2e::protect(f, 0x1102, 16), E2eStatus::bad_counter);
  EXPECT_EQ(f.data[0], 0);
  EXPECT_EQ(f.data[1], 0);
}

class E2eCheckTest : public ::testing::Test {
 protected:
  Frame protected_frame(std::uint8_t counter) {
    Frame f = frame_of(0x100, {0, 0, 10, 20, 30, 40, 50, 60});
    EXPECT_EQ(e2e::protect(f, kDataId, counter), E2eStatus::ok);
    return f;
  }
  static constexpr std::uint16_t kDataId = 0x1102;
  E2eReceiverState state{};
};

TEST_F(E2eCheckTest, FirstFrameIsInitialThenConsecutiveFramesAreOk) {
  EXPECT_EQ(e2e::check(protected_frame(4), kDataId, state).status, E2eStatus::initial);
  EXPECT_EQ(e2e::check(protected_frame(5), kDataId, state).status, E2eStatus::ok);
  EXPECT_EQ(e2e::check(protected_frame(6), kDataId, state).status, E2eStatus::ok);
  EXPECT_EQ(state.accepted_frames, 3U);
  EXPECT_EQ(state.last_counter, 6);
}

TEST_F(E2eCheckTest, BadCrcIsRejectedAndDoesNotMoveTheSequence) {
  ASSERT_EQ(e2e::check(protected_frame(0), kDataId, state).status, E2eStatus::initial);
  Frame corrupted = protected_frame(1);
  corrupted.data[5] ^= 0x10;  // one flipped payload bit
  EXPECT_EQ(e2e::check(corrupted, kDataId, state).status, E2eStatus::crc_mismatch);
  Frame bad_crc = protected_frame(1);
  bad_crc.data[0] ^= 0x01;  // a flipped CRC bit
  EXPECT_EQ(e2e::check(bad_crc, kDataId, state).status, E2eStatus::crc_mismatch);
  EXPECT_EQ(state.crc_errors, 2U);
  EXPECT_EQ(state.last_counter, 0) << "a rejected frame must not become the reference";
  EXPECT_EQ(e2e::check(protected_frame(1), kDataId, state).status, E2eStatus::ok);
}

TEST_F(E2eCheckTest, WrongDataIdIsACrcMismatch) {
  Frame f = protected_frame(3);
  EXPECT_EQ(e2e::check(f, kDataId + 1, state).status, E2eStatus::crc_mismatch);
}

TEST_F(E2eCheckTest, RepeatedCounterIsReported) {
  ASSERT_EQ(e2e::check(protected_frame(7), kDataId, state).status, E2eStatus::initial);
  const auto result = e2e::check(protected_frame(7), kDataId, state);
  EXPECT_EQ(result.status, E2eStatus::repeated);
  EXPECT_EQ(result.lost_frames, 0);
  EXPECT_EQ(state.repeated_frames, 1U);
}

TEST_F(E2eCheckTest, SkippedCounterReportsHowManyFramesWereLost) {
  ASSERT_EQ(e2e::check(protected_frame(2), kDataId, state).status, E2eStatus::initial);
  const auto jump = e2e::check(protected_frame(5), kDataId, state);  // 3 and 4 missing
  EXPECT_EQ(jump.status, E2eStatus::skipped);
  EXPECT_EQ(jump.lost_frames, 2);
  const auto wrap_jump = e2e::check(protected_frame(1), kDataId, state);  // 6..15, 0 missing
  EXPECT_EQ(wrap_jump.status, E2eStatus::skipped);
  EXPECT_EQ(wrap_jump.lost_frames, 11);
  EXPECT_EQ(state.skip_events, 2U);
  EXPECT_EQ(state.lost_frames, 13U);
  EXPECT_EQ(e2e::check(protected_frame(2), kDataId, state).status, E2eStatus::ok)
      << "the stream resynchronises on the frame after a jump";
}

TEST_F(E2eCheckTest, WrongDlcIsReportedBeforeTheCrc) {
  Frame f = protected_frame(0);
  f.dlc = 7;
  EXPECT_EQ(e2e::check(f, kDataId, state).status, E2eStatus::wrong_dlc);
  EXPECT_EQ(state.dlc_errors, 1U);
  EXPECT_FALSE(state.has_counter);
}

TEST_F(E2eCheckTest, CounterWrapsFrom15To0) {
  EXPECT_EQ(e2e::next_counter(15), 0);
  EXPECT_EQ(e2e::next_counter(3), 4);
  std::uint8_t counter = 13;
  ASSERT_EQ(e2e::check(protected_frame(counter), kDataId, state).status, E2eStatus::initial);
  for (int i = 0; i < 40; ++i) {  // 13, 14, 15, 0, 1, ... across two wraps
    counter = e2e::next_counter(counter);
    ASSERT_EQ(e2e::check(protected_frame(counter), kDataId, state).status, E2eStatus::ok)
        << "counter " << int(counter);
  }
  EXPECT_EQ(state.skip_events + state.repeated_frames, 0U);
}

TEST_F(E2eCheckTest, ResetMakesTheNextFrameInitialAndKeepsFaultCounters) {
  ASSERT_EQ(e2e::check(protected_frame(0), kDataId, state).status, E2eStatus::initial);
  ASSERT_EQ(e2e::check(protected_frame(0), kDataId, state).status, E2eStatus::repeated);
  e2e::reset(state);
  EXPECT_EQ(e2e::check(protected_frame(9), kDataId, state).status, E2eStatus::initial);
  EXPECT_EQ(state.repeated_frames, 1U);
}

TEST(E2eFaultCounters, SaturateInsteadOfWrapping) {
  std::uint32_t counter = 0xFFFFFFFEU;
  e2e::count_up(counter);
  e2e::count_up(counter);
  e2e::count_up(counter, 7);
  EXPECT_EQ(counter, 0xFFFFFFFFU);
}

TEST(Codec, RoundTripsEveryMessageWithItsDefaults) {
  for (const auto& info : hhv::can::kMessages) {
    hhv::can::visit_message_type<double>(info.id, [&](auto msg) {
      Frame f{};
      ASSERT_EQ(hhv::can::encode(msg, f), Status::ok) << info.name;
      EXPECT_EQ(f.id, info.id);
      EXPECT_EQ(f.dlc, 8);
      E2eReceiverState state{};
      EXPECT_EQ(e2e::check(f, info.e2e_data_id, state).status, E2eStatus::initial) << info.name;
      decltype(msg) back{};
      EXPECT_EQ(hhv::can::decode(f, back), Status::ok) << info.name;
    });
  }
}

TEST(Codec, RoundsToTheNearestRawValue) {
  hhv::can::EcuCommand<double> cmd{};
  Frame f{};
  cmd.cmd_motor_displacement = 0.00006;  // 0.6 LSB -> raw 1
  ASSERT_EQ(hhv::can::encode(cmd, f), Status::ok);
  EXPECT_EQ(hhv::can::get_bits_le(f.data, 16, 16), 1U);
  cmd.cmd_motor_displacement = -0.00014;  // -1.4 LSB -> raw -1
  ASSERT_EQ(hhv::can::encode(cmd, f), Status::ok);
  EXPECT_EQ(hhv::can::sign_extend(hhv::can::get_bits_le(f.data, 16, 16), 16), -1);
  hhv::can::EcuCommand<double> back{};
  ASSERT_EQ(hhv::can::decode(f, back), Status::ok);
  EXPECT_NEAR(back.cmd_motor_displacement, -0.0001, 1e-12);
}

TEST(Codec, EncodeRejectsOutOfRangeValuesAndLeavesTheFrameAlone) {
  auto w = some_wheel(1);
  Frame f = frame_of(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8});
  const Frame before = f;
  w.vehicle_speed_m_s = 60.006;  // 0.6 LSB above the DBC maximum of 60 m/s
  EXPECT_EQ(hhv::can::encode(w, f), Status::out_of_range);
  EXPECT_EQ(f.id, before.id);
  EXPECT_EQ(0, std::memcmp(before.data, f.data, 8));
  w.vehicle_speed_m_s = 60.004;  // rounds to exactly the maximum
  EXPECT_EQ(hhv::can::encode(w, f), Status::ok);
  w.vehicle_speed_m_s = -5.01;
  EXPECT_EQ(hhv::can::encode(w, f), Status::out_of_range);
  w = some_wheel(16);  // alive counter is 4 bits
  EXPECT_EQ(hhv::can::encode(w, f), Status::out_of_range);
  hhv::can::PlantEngine<double> engine{};
  engine.engine_gear = 6;  // 5-speed box
  EXPECT_EQ(hhv::can::encode(engine, f), Status::out_of_range);
  hhv::can::EcuStatus<double> status{};
  status.ecu_state = static_cast<hhv::can::EcuState>(9);  // not in the VAL_ table
  EXPECT_EQ(hhv::can::encode(status, f), Status::out_of_range);
  hhv::can::PlantDemand<double> demand{};
  demand.wheel_torque_demand_nm = 1e300;  // must not reach the integer cast
  EXPECT_EQ(hhv::can::encode(demand, f), Status::out_of_range);
}

template <typename Real>
void expect_not_finite_rejected() {
  const Real specials[] = {std::numeric_limits<Real>::quiet_NaN(),
                           std::numeric_limits<Real>::infinity(),
                           -std::numeric_limits<Real>::infinity()};
  for (Real bad : specials) {
    Frame f{};
    hhv::can::PlantCvt<Real> cvt{};
    cvt.cvt_pressure_bar = bad;
    EXPECT_EQ(hhv::can::encode(cvt, f), Status::not_finite);
    hhv::can::EcuCommand<Real> cmd{};
    cmd.cmd_motor_displacement = bad;
    EXPECT_EQ(hhv::can::encode(cmd, f), Status::not_finite);
    EXPECT_EQ(f.dlc, 0) << "frame written despite a non-finite value";
  }
}

TEST(Codec, EncodeRejectsNanAndInfinityForFloatAndDouble) {
  expect_not_finite_rejected<double>();
  expect_not_finite_rejected<float>();
}

TEST(Codec, DecodeChecksIdDlcCrcAndRange) {
  Frame f{};
  ASSERT_EQ(hhv::can::encode(some_wheel(3), f), Status::ok);
  hhv::can::PlantWheel<double> out{};
  out.vehicle_speed_m_s = -1.0;  // sentinel: must survive every failed decode

  Frame wrong_id = f;
  wrong_id.id = hhv::can::ids::kPlantDemand;
  EXPECT_EQ(hhv::can::decode(wrong_id, out), Status::wrong_id);

  Frame wrong_dlc = f;
  wrong_dlc.dlc = 6;
  EXPECT_EQ(hhv::can::decode(wrong_dlc, out), Status::wrong_dlc);

  Frame bad_crc = f;
  bad_crc.data[3] ^= 0x80;
  EXPECT_EQ(hhv::can::decode(bad_crc, out), Status::crc_mismatch);

  Frame too_fast = f;  // 250 rad/s > 200 rad/s maximum, with a valid CRC
  hhv::can::put_bits_le(too_fast.data, 16, 16, 25000);
  ASSERT_EQ(e2e::protect(too_fast, hhv::can::data_ids::kPlantWheel, 3), E2eStatus::ok);
  EXPECT_EQ(hhv::can::decode(too_fast, out), Status::out_of_range);
  EXPECT_EQ(out.vehicle_speed_m_s, -1.0);

  ASSERT_EQ(hhv::can::decode(f, out), Status::ok);
  EXPECT_NEAR(out.rear_wheel_speed_rad_s, 42.42, 0.005);
  EXPECT_NEAR(out.vehicle_speed_m_s, 12.94, 0.005);
  EXPECT_EQ(out.alive_counter, 3);
}

TEST(Codec, DecodeRejectsAnUndefinedEnumValue) {
  hhv::can::EcuStatus<double> st{};
  Frame f{};
  ASSERT_EQ(hhv::can::encode(st, f), Status::ok);
  hhv::can::put_bits_le(f.data, 41, 4, 7);  // InactiveReason 7 is not in the VAL_ table
  ASSERT_EQ(e2e::protect(f, hhv::can::data_ids::kEcuStatus, 0), E2eStatus::ok);
  EXPECT_EQ(hhv::can::decode(f, st), Status::out_of_range);
}

TEST(Codec, StatusFaultBitsLandOnTheirOwnBits) {
  hhv::can::EcuStatus<float> st{};
  st.flt_demand_crc = true;
  Frame f{};
  ASSERT_EQ(hhv::can::encode(st, f), Status::ok);
  EXPECT_EQ(hhv::can::get_bits_le(f.data, 16, 25), std::uint64_t{1} << (2 * 5 + 1))
      << "input 2 (PLANT_DEMAND) x check 1 (crc)";
  hhv::can::EcuStatus<float> back{};
  ASSERT_EQ(hhv::can::decode(f, back), Status::ok);
  EXPECT_TRUE(back.flt_demand_crc);
  EXPECT_FALSE(back.flt_demand_counter);
}

TEST(Codec, FloatAndDoubleEncodeWithinOneLsbOfEachOther) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> torque(-4000.0, 4000.0);
  for (int i = 0; i < 500; ++i) {
    const double t = torque(rng);
    hhv::can::PlantDemand<double> d{};
    hhv::can::PlantDemand<float> s{};
    d.wheel_torque_demand_nm = t;
    s.wheel_torque_demand_nm = static_cast<float>(t);
    Frame fd{}, fs{};
    ASSERT_EQ(hhv::can::encode(d, fd), Status::ok);
    ASSERT_EQ(hhv::can::encode(s, fs), Status::ok);
    const auto rd = hhv::can::sign_extend(hhv::can::get_bits_le(fd.data, 16, 24), 24);
    const auto rs = hhv::can::sign_extend(hhv::can::get_bits_le(fs.data, 16, 24), 24);
    ASSERT_LE(std::llabs(rd - rs), 1) << t;
  }
}

TEST(Codec, E2eCheckOnEncodedFramesFollowsTheAliveCounter) {
  E2eReceiverState state{};
  std::uint8_t counter = 14;
  Frame f{};
  ASSERT_EQ(hhv::can::encode(some_wheel(counter), f), Status::ok);
  ASSERT_EQ(e2e::check(f, hhv::can::data_ids::kPlantWheel, state).status, E2eStatus::initial);
  counter = e2e::next_counter(counter);
  ASSERT_EQ(hhv::can::encode(some_wheel(counter), f), Status::ok);  // 15
  EXPECT_EQ(e2e::check(f, hhv::can::data_ids::kPlantWheel, state).status, E2eStatus::ok);
  counter = e2e::next_counter(counter);
  ASSERT_EQ(hhv::can::encode(some_wheel(counter), f), Status::ok);  // 0
  EXPECT_EQ(e2e::check(f, hhv::can::data_ids::kPlantWheel, state).status, E2eStatus::ok);
  EXPECT_EQ(e2e::counter_of(f), 0);
}

TEST(Codec, EveryDecodableFrameReencodesToTheSameBytes) {
  // Random payloads (unused bits zero, CRC made valid): whatever decode accepts, encode must
  // give back bit for bit; whatever it refuses must be a range fault, never a crash.
  std::mt19937_64 rng(42);
  for (const auto& info : hhv::can::kMessages) {
    hhv::can::visit_message_type<double>(info.id, [&](auto msg) {
      std::uint64_t used = 0xFF;  // the CRC byte
      hhv::can::for_each_signal(msg, [&](const hhv::can::SignalInfo& s, const auto&) {
        for (unsigned b = s.start_bit; b < s.start_bit + s.length; ++b) used |= 1ULL << b;
      });
      int accepted = 0;
      for (int trial = 0; trial < 3000; ++trial) {
        Frame f{};
        f.id = info.id;
        f.dlc = 8;
        const std::uint64_t bits = rng() & used;
        for (unsigned i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(bits >> (8 * i));
        if (trial % 2 == 0) {  // every other trial: each signal's raw value drawn in range
          hhv::can::for_each_signal(msg, [&](const hhv::can::SignalInfo& s, const auto&) {
            const double lo = std::ceil((s.minimum - s.offset) / s.factor - 1e-9);
            const double hi = std::floor((s.maximum - s.offset) / s.factor + 1e-9);
            std::uniform_int_distribution<std::int64_t> raw(static_cast<std::int64_t>(lo),
                                                            static_cast<std::int64_t>(hi));
            const auto value = static_cast<std::uint64_t>(raw(rng));
            hhv::can::put_bits_le(f.data, s.start_bit, s.length, value);
          });
        }
        ASSERT_EQ(e2e::protect(f, info.e2e_data_id, e2e::counter_of(f)), E2eStatus::ok);
        decltype(msg) decoded{};
        const Status status = hhv::can::decode(f, decoded);
        if (status != Status::ok) {
          ASSERT_EQ(status, Status::out_of_range) << info.name;
          continue;
        }
        ++accepted;
        Frame again{};
        ASSERT_EQ(hhv::can::encode(decoded, again), Status::ok) << info.name;
        ASSERT_EQ(0, std::memcmp(f.data, again.data, 8)) << info.name << " trial " << trial;
      }
      EXPECT_GT(accepted, 0) << info.name << ": no random frame was in range";
    });
  }
}

TEST(Codec, LooksMessagesUpByIdAndName) {
  const auto* wheel = hhv::can::message_by_id(0x100);
  ASSERT_NE(wheel, nullptr);
  EXPECT_STREQ(wheel->name, "PLANT_WHEEL");
  EXPECT_EQ(hhv::can::message_by_id(0x141), nullptr) << "0x141 is reserved, not defined";
  ASSERT_NE(hhv::can::message_by_id(0x140), nullptr);
  EXPECT_STREQ(hhv::can::message_by_id(0x140)->name, "PLANT_ACCUM");
  ASSERT_NE(hhv::can::message_by_name("ECU_STATUS"), nullptr);
  EXPECT_EQ(hhv::can::message_by_name("ECU_STATUS")->id, 0x190U);
  EXPECT_EQ(hhv::can::message_by_name("ECU_STAT"), nullptr);
  EXPECT_EQ(hhv::can::message_by_name(nullptr), nullptr);
  EXPECT_EQ(hhv::can::visit_message_type<double>(0x7FF, [](auto) {}), Status::unknown_id);
}

// ---- the 32-bit path against the 64-bit path it replaced -------------------------------------

/// One raw range and scaling for scale_to_raw32 against scale_to_raw.
struct ScalingCase {
  double factor;
  double offset;
  std::int32_t raw_min;
  std::int32_t raw_max;
};

constexpr std::int32_t kInt32Min = std::numeric_limits<std::int32_t>::min();
constexpr std::int32_t kInt32Max = std::numeric_limits<std::int32_t>::max();

/// The DBC's own scalings plus the ends of the 32-bit path (raw limits ±2^31, offsets).
std::vector<ScalingCase> scaling_cases() {
  std::vector<ScalingCase> cases = {
      {1.0, 0.0, kInt32Min, kInt32Max},      {0.5, 0.0, kInt32Min, kInt32Max},
      {1.0, 0.0, kInt32Min, 0},              {1.0, 0.0, 0, kInt32Max},
      {0.001, -5.0, kInt32Min + 1, kInt32Max - 1}, {1.0, 0.0, -16777217, 16777217},
      {0.25, 100.0, -3, 3},                  {1e-4, 0.0, -10000, 10000}};
  for (const auto& info : hhv::can::kMessages) {
    hhv::can::visit_message_type<double>(info.id, [&](auto msg) {
      hhv::can::for_each_signal(msg, [&](const hhv::can::SignalInfo& s, const auto&) {
        std::int64_t lo = 0;
        std::int64_t hi = 0;
        hhv_test::raw_limits(s, lo, hi);
        if ((s.factor != 1.0 || s.offset != 0.0) && lo >= kInt32Min && hi <= kInt32Max) {
          cases.push_back({s.factor, s.offset, static_cast<std::int32_t>(lo),
                           static_cast<std::int32_t>(hi)});
        }
      });
    });
  }
  return cases;
}

/// Inputs that probe every branch: raw bit patterns, k + 0.5 and one ulp either side of it for k
/// near the limits and near 0, exact raw values, ±0, NaN, ±inf, huge and tiny values.
template <typename Real>
std::vector<Real> scaling_inputs(const ScalingCase& c, std::mt19937_64& rng) {
  std::vector<Real> v;
  const auto physical = [&](double raw) { return static_cast<Real>(raw * c.factor + c.offset); };
  const double ks[] = {static_cast<double>(c.raw_min), static_cast<double>(c.raw_max), 0.0, -1.0,
                       1.0, -2.0, 2.0, static_cast<double>(c.raw_min) - 1.0,
                       static_cast<double>(c.raw_max) + 1.0, 2147483647.0, -2147483648.0,
                       -2147483649.0, 2147483648.0};
  for (double k : ks) {
    for (double frac : {0.0, 0.5, -0.5, 0.25, -0.25}) {
      const Real x = physical(k + frac);
      v.push_back(x);
      v.push_back(std::nextafter(x, std::numeric_limits<Real>::infinity()));
      v.push_back(std::nextafter(x, -std::numeric_limits<Real>::infinity()));
    }
  }
  for (Real special : {Real(0), -Real(0), std::numeric_limits<Real>::quiet_NaN(),
                       std::numeric_limits<Real>::infinity(), -std::numeric_limits<Real>::infinity(),
                       std::numeric_limits<Real>::max(), std::numeric_limits<Real>::lowest(),
                       std::numeric_limits<Real>::denorm_min(), Real(1e30), Real(-1e30)}) {
    v.push_back(special);
  }
  std::uniform_real_distribution<double> in_range(static_cast<double>(c.raw_min) - 3.0,
                                                  static_cast<double>(c.raw_max) + 3.0);
  using Bits = std::conditional_t<sizeof(Real) == 4, std::uint32_t, std::uint64_t>;
  for (int i = 0; i < 2000; ++i) {
    v.push_back(physical(in_range(rng)));
    v.push_back(physical(std::floor(in_range(rng)) + 0.5));  // a half-LSB point
    const Bits bits = static_cast<Bits>(rng());
    Real any;
    std::memcpy(&any, &bits, sizeof any);
    v.push_back(any);
  }
  return v;
}

template <typename Real>
void expect_scale_to_raw32_equals_scale_to_raw() {
  std::mt19937_64 rng(sizeof(Real));
  int ok = 0;
  int refused = 0;
  for (const ScalingCase& c : scaling_cases()) {
    const auto factor = static_cast<Real>(c.factor);
    const auto offset = static_cast<Real>(c.offset);
    for (Real x : scaling_inputs<Real>(c, rng)) {
      std::int64_t wide = -7;
      std::int32_t narrow = -7;
      const Status s64 = hhv::can::scale_to_raw<Real>(x, factor, offset, c.raw_min, c.raw_max, wide);
      const Status s32 = hhv::can::scale_to_raw32<Real>(x, factor, offset, c.raw_min, c.raw_max,
                                                         narrow);
      ASSERT_EQ(s32, s64) << "x=" << x << " factor=" << c.factor << " offset=" << c.offset
                          << " raw=[" << c.raw_min << ", " << c.raw_max << "]";
      ASSERT_EQ(static_cast<std::int64_t>(narrow), wide)
          << "x=" << x << " factor=" << c.factor << " raw=[" << c.raw_min << ", " << c.raw_max << "]";
      (s32 == Status::ok ? ok : refused) += 1;
    }
  }
  EXPECT_GT(ok, 10000) << "the comparison must cover accepted values";
  EXPECT_GT(refused, 10000) << "and refused ones";
}

TEST(Codec32, ScaleToRaw32GivesScaleToRawsStatusAndRawForFloatAndDouble) {
  expect_scale_to_raw32_equals_scale_to_raw<float>();
  expect_scale_to_raw32_equals_scale_to_raw<double>();
}

TEST(Codec32, ScaleToRaw32RoundsHalvesUpAndReachesTheInt32Limits) {
  std::int32_t raw = 0;
  const auto scale = [&raw](double x) {
    return hhv::can::scale_to_raw32<double>(x, 1.0, 0.0, kInt32Min, kInt32Max, raw);
  };
  ASSERT_EQ(scale(2.5), Status::ok);
  EXPECT_EQ(raw, 3);
  ASSERT_EQ(scale(-2.5), Status::ok);
  EXPECT_EQ(raw, -2) << "halves round up, also below zero (floor(x + 0.5))";
  ASSERT_EQ(scale(-0.5), Status::ok);
  EXPECT_EQ(raw, 0);
  ASSERT_EQ(scale(std::nextafter(-0.5, -1.0)), Status::ok);
  EXPECT_EQ(raw, -1);
  ASSERT_EQ(scale(-2147483648.5), Status::ok) << "rounds up onto INT32_MIN";
  EXPECT_EQ(raw, kInt32Min);
  raw = 123;
  EXPECT_EQ(scale(std::nextafter(-2147483648.5, -3e9)), Status::out_of_range);
  EXPECT_EQ(raw, 123) << "untouched when refused";
  ASSERT_EQ(scale(std::nextafter(2147483647.5, 0.0)), Status::ok);
  EXPECT_EQ(raw, kInt32Max);
  EXPECT_EQ(scale(2147483647.5), Status::out_of_range) << "would round to 2^31";
  EXPECT_EQ(scale(std::numeric_limits<double>::quiet_NaN()), Status::not_finite);
  EXPECT_EQ(scale(-std::numeric_limits<double>::infinity()), Status::not_finite);
  // float: 2^31 - 1 is 2^31 in float; the largest float below it is the largest accepted.
  std::int32_t raw_f = 0;
  EXPECT_EQ(hhv::can::scale_to_raw32<float>(2147483648.0f, 1.0f, 0.0f, kInt32Min, kInt32Max, raw_f),
            Status::out_of_range);
  ASSERT_EQ(hhv::can::scale_to_raw32<float>(std::nextafter(2147483648.0f, 0.0f), 1.0f, 0.0f,
                                            kInt32Min, kInt32Max, raw_f),
            Status::ok);
  EXPECT_EQ(raw_f, 2147483520);
}

/// Compares put/get_bits_le32 and sign_extend32 at <Start, Length> with the bit-by-bit path.
template <unsigned Start, unsigned Length>
void expect_bits32_equal_bits64(std::mt19937_64& rng) {
  for (int trial = 0; trial < 200; ++trial) {
    const std::uint64_t word = rng();
    const auto raw = static_cast<std::uint32_t>(word);
    hhv::can::PayloadWords w{};
    hhv::can::put_bits_le32<Start, Length>(w, raw);
    std::uint8_t packed[8] = {};
    hhv::can::store_payload(w, packed);
    std::uint8_t reference[8] = {};
    hhv::can::put_bits_le(reference, Start, Length, raw);
    ASSERT_EQ(0, std::memcmp(packed, reference, 8)) << Start << "|" << Length << " raw " << raw;
    std::uint8_t payload[8];
    for (unsigned i = 0; i < 8; ++i) payload[i] = static_cast<std::uint8_t>(word >> (8 * i));
    if (trial % 2 == 1) {
      for (auto& b : payload) b = static_cast<std::uint8_t>(rng());
    }
    const hhv::can::PayloadWords loaded = hhv::can::load_payload(payload);
    const std::uint32_t got = hhv::can::get_bits_le32<Start, Length>(loaded);
    ASSERT_EQ(static_cast<std::uint64_t>(got), hhv::can::get_bits_le(payload, Start, Length))
        << Start << "|" << Length;
    ASSERT_EQ(static_cast<std::int64_t>(hhv::can::sign_extend32<Length>(got)),
              hhv::can::sign_extend(hhv::can::get_bits_le(payload, Start, Length), Length))
        << Start << "|" << Length;
    std::uint8_t stored[8] = {};
    hhv::can::store_payload(loaded, stored);
    ASSERT_EQ(0, std::memcmp(stored, payload, 8)) << "load/store round trip";
  }
  // The ends of the signed range.
  constexpr std::uint32_t sign = std::uint32_t{1} << (Length - 1U);
  EXPECT_EQ(static_cast<std::int64_t>(hhv::can::sign_extend32<Length>(sign)),
            hhv::can::sign_extend(sign, Length));
  EXPECT_EQ(static_cast<std::int64_t>(hhv::can::sign_extend32<Length>(sign - 1U)),
            hhv::can::sign_extend(sign - 1U, Length));
}

template <std::size_t... I>
void expect_bits32_at_layouts(std::mt19937_64& rng, std::index_sequence<I...>) {
  // Start bits: at byte and word ends, crossing bit 32 by 1 and 31 bits, the last bit.
  constexpr unsigned kStart[] = {0, 1, 7, 8, 12, 16, 31, 31, 24, 16, 1, 33, 32, 40, 45, 54, 63, 0,
                                 17, 20, 9};
  constexpr unsigned kLength[] = {1, 31, 9, 4, 4, 32, 1, 2, 16, 24, 32, 31, 32, 24, 9, 9, 1, 32,
                                  15, 23, 3};
  static_assert(sizeof kStart == sizeof kLength);
  (expect_bits32_equal_bits64<kStart[I], kLength[I]>(rng), ...);
}

TEST(Codec32, WordBitFieldsAreTheBitByBitFields) {
  std::mt19937_64 rng(32);
  expect_bits32_at_layouts(rng, std::make_index_sequence<21>{});
}

/// Sets one field of a message to a value drawn near its range, at a half LSB, or special.
template <typename Field>
void draw_field(const hhv::can::SignalInfo& s, Field& field, std::mt19937_64& rng) {
  std::int64_t lo = 0;
  std::int64_t hi = 0;
  hhv_test::raw_limits(s, lo, hi);
  std::uniform_int_distribution<std::int64_t> raw(lo - 2, hi + 2);
  const int how = static_cast<int>(rng() % 8U);
  if constexpr (std::is_floating_point_v<Field>) {
    const auto k = static_cast<double>(raw(rng));
    switch (how) {
      case 0: field = static_cast<Field>(k * s.factor + s.offset); break;
      case 1:
      case 2: field = static_cast<Field>((k + 0.5) * s.factor + s.offset); break;
      case 3: field = std::nextafter(static_cast<Field>((k + 0.5) * s.factor + s.offset), Field(1e30)); break;
      case 4: field = std::nextafter(static_cast<Field>((k - 0.5) * s.factor + s.offset), Field(-1e30)); break;
      case 5: field = rng() % 2U == 0U ? std::numeric_limits<Field>::quiet_NaN() : Field(1e30); break;
      default: {
        std::uniform_real_distribution<double> any(s.minimum - 0.01 * (s.maximum - s.minimum),
                                                   s.maximum + 0.01 * (s.maximum - s.minimum));
        field = static_cast<Field>(any(rng));
      }
    }
  } else if constexpr (std::is_same_v<Field, bool>) {
    field = (how & 1) != 0;
  } else if constexpr (std::is_enum_v<Field>) {
    // keep the decoded VAL_ value (the reference does not know the tables)
  } else if (how == 0) {
    field = static_cast<Field>(rng());  // anything the type holds
  } else {
    // The type's limits as int64 (a uint64 field's maximum does not fit: take INT64_MAX).
    const auto type_min = static_cast<std::int64_t>(std::numeric_limits<Field>::min());
    const std::int64_t type_max =
        (sizeof(Field) < sizeof(std::int64_t) || std::is_signed_v<Field>)
            ? static_cast<std::int64_t>(std::numeric_limits<Field>::max())
            : std::numeric_limits<std::int64_t>::max();
    field = static_cast<Field>(std::clamp<std::int64_t>(raw(rng), type_min, type_max));
  }
}

template <typename Real>
void expect_generated_encode_is_the_64_bit_encode() {
  std::mt19937_64 rng(64 + sizeof(Real));
  for (const auto& info : hhv::can::kMessages) {
    hhv::can::visit_message_type<Real>(info.id, [&](auto msg) {
      int ok = 0;
      int refused = 0;
      for (int trial = 0; trial < 4000; ++trial) {
        auto m = msg;  // defaults: every enum a VAL_ value
        hhv::can::for_each_signal(m, [&](const hhv::can::SignalInfo& s, auto& field) {
          if (trial % 4 != 0 || rng() % 3U == 0U) draw_field(s, field, rng);
        });
        Frame generated{}, reference{};
        const Status a = hhv::can::encode(m, generated);
        const Status b = hhv_test::reference_encode(m, reference);
        ASSERT_EQ(a, b) << info.name << " trial " << trial;
        if (a == Status::ok) {
          ++ok;
          ASSERT_EQ(0, std::memcmp(generated.data, reference.data, 8)) << info.name << " trial " << trial;
        } else {
          ++refused;
          ASSERT_EQ(generated.dlc, 0) << "frame written although refused";
        }
      }
      EXPECT_GT(ok, 100) << info.name;
      EXPECT_GT(refused, 100) << info.name;
    });
  }
}

TEST(Codec32, EveryMessageEncodesAsThe64BitPathDidForFloatAndDouble) {
  expect_generated_encode_is_the_64_bit_encode<float>();
  expect_generated_encode_is_the_64_bit_encode<double>();
}

TEST(Codec32, SyncStepKeepsAll32BitsBothWays) {
  for (std::uint32_t step : {0U, 1U, 0x7FFFFFFFU, 0x80000000U, 0xFFFFFFFEU, 0xFFFFFFFFU}) {
    hhv::can::PlantSync<float> sync{};
    sync.sync_step = step;
    Frame f{};
    ASSERT_EQ(hhv::can::encode(sync, f), Status::ok);
    EXPECT_EQ(hhv::can::get_bits_le(f.data, 16, 32), step);
    hhv::can::PlantSync<float> back{};
    ASSERT_EQ(hhv::can::decode(f, back), Status::ok);
    EXPECT_EQ(back.sync_step, step);
  }
}

}  // namespace
