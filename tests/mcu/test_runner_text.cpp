// Host unit tests of the vector runner's text layer: hex-float printing against glibc's
// printf("%a"), number parsing against strtod, CAN frame text, the record and mode parser, and
// the controller workload's lines in the default and the accumulator mode (and `mode map`).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "can_frame_text.hpp"
#include "controller_workload.hpp"
#include "hex_float_format.hpp"
#include "hhv/can/messages.hpp"
#include "line_writer.hpp"
#include "real_parse.hpp"
#include "vector_record.hpp"

namespace {

using hhv::mcu::format_hex_float;
using hhv::mcu::parse_real;

std::string formatted(double x) {
  char out[hhv::mcu::kHexFloatMaxChars];
  const std::size_t n = format_hex_float(x, out);
  EXPECT_EQ(n, std::strlen(out));
  return out;
}

std::string glibc_a(double x) {
  char out[64];
  std::snprintf(out, sizeof out, "%a", x);
  return out;
}

TEST(HexFloatFormat, MatchesGlibcOnSpecialValues) {
  const double specials[] = {0.0, -0.0, 1.0, -1.5, 0.1, 1e300, -1e-300, 5e-324,
                             std::numeric_limits<double>::denorm_min() * 12345,
                             std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::min(),
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity()};
  for (double x : specials) EXPECT_EQ(formatted(x), glibc_a(x)) << x;
  EXPECT_EQ(formatted(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(formatted(-std::numeric_limits<double>::quiet_NaN()), "-nan");
}

TEST(HexFloatFormat, MatchesGlibcAndRoundTripsOnRandomBitPatterns) {
  std::mt19937_64 random(20111);
  for (int i = 0; i < 100000; ++i) {
    std::uint64_t bits = random();
    double x = 0;
    std::memcpy(&x, &bits, sizeof x);
    if (std::isnan(x)) continue;
    const std::string text = formatted(x);
    ASSERT_EQ(text, glibc_a(x));
    double back = 0;
    const char* end = parse_real(text.c_str(), back);
    ASSERT_NE(end, nullptr) << text;
    ASSERT_EQ(*end, '\0') << text;
    ASSERT_EQ(std::memcmp(&back, &x, sizeof x), 0) << text;
  }
}

TEST(RealParse, FloatHexRoundTripsExactly) {
  std::mt19937 random(3);
  for (int i = 0; i < 100000; ++i) {
    const auto bits = static_cast<std::uint32_t>(random());
    float x = 0;
    std::memcpy(&x, &bits, sizeof x);
    if (std::isnan(x)) continue;
    float back = 0;
    const std::string text = formatted(x);
    ASSERT_NE(parse_real(text.c_str(), back), nullptr);
    ASSERT_EQ(std::memcmp(&back, &x, sizeof x), 0) << text;
  }
}

TEST(RealParse, DecimalIsCorrectlyRoundedOnTheFastPath) {
  std::mt19937_64 random(7);
  std::uniform_int_distribution<long long> mantissa(-999999999999999LL, 999999999999999LL);
  std::uniform_int_distribution<int> exponent(-22, 22);
  for (int i = 0; i < 100000; ++i) {
    char text[64];
    std::snprintf(text, sizeof text, "%llde%d", mantissa(random), exponent(random));
    double mine = 0;
    ASSERT_NE(parse_real(text, mine), nullptr) << text;
    ASSERT_EQ(mine, std::strtod(text, nullptr)) << text;
  }
  double x = 0;
  ASSERT_NE(parse_real("12.5", x), nullptr);
  EXPECT_EQ(x, 12.5);
  ASSERT_NE(parse_real("-.25", x), nullptr);
  EXPECT_EQ(x, -0.25);
  ASSERT_NE(parse_real("1e400", x), nullptr);
  EXPECT_TRUE(std::isinf(x));
  ASSERT_NE(parse_real("NaN", x), nullptr);
  EXPECT_TRUE(std::isnan(x));
  ASSERT_NE(parse_real("-Infinity", x), nullptr);
  EXPECT_EQ(x, -std::numeric_limits<double>::infinity());
}

TEST(RealParse, RejectsWhatIsNotANumberAndLeavesTheOutputAlone) {
  for (const char* bad : {"", "-", ".", "e5", "0x", "0xp3", "1e", "1e+", "abc", "+-1"}) {
    double x = 42;
    EXPECT_EQ(parse_real(bad, x), nullptr) << bad;
    EXPECT_EQ(x, 42) << bad;
  }
}

TEST(CanFrameText, ParsesAndPrintsCandumpStyle) {
  hhv::can::Frame f{};
  ASSERT_NE(hhv::mcu::parse_can_frame("1a3#00FFa5", f), nullptr);
  EXPECT_EQ(f.id, 0x1A3U);
  EXPECT_EQ(f.dlc, 3);
  EXPECT_EQ(f.data[1], 0xFF);
  char out[hhv::mcu::kCanFrameMaxChars];
  hhv::mcu::format_can_frame(f, out);
  EXPECT_STREQ(out, "1A3#00FFA5");
  for (const char* bad : {"#00", "800#", "1234#00", "123#0", "123#001122334455667788", "123"}) {
    hhv::can::Frame g{};
    EXPECT_EQ(hhv::mcu::parse_can_frame(bad, g), nullptr) << bad;
  }
}

TEST(VectorRecord, ParsesEachKindAndClassifiesErrors) {
  using hhv::mcu::LineStatus;
  hhv::mcu::Record<float> r{};
  EXPECT_EQ(hhv::mcu::parse_line("hhv-vector 1", r), LineStatus::header);
  EXPECT_EQ(hhv::mcu::parse_line("hhv-vector 2", r), LineStatus::bad_header);
  EXPECT_EQ(hhv::mcu::parse_line("  # note", r), LineStatus::ignorable);
  EXPECT_EQ(hhv::mcu::parse_line("\t\r", r), LineStatus::ignorable);
  ASSERT_EQ(hhv::mcu::parse_line("18446744073709551615 eval 0x1.8p+3 -1 0.5\r", r),
            LineStatus::record);
  EXPECT_EQ(r.t_us, 18446744073709551615ULL);
  EXPECT_EQ(r.kind, hhv::mcu::RecordKind::eval);
  EXPECT_EQ(r.vehicle_speed_m_s, 12.0f);
  EXPECT_EQ(r.vehicle_accel_m_s2, -1.0f);
  EXPECT_EQ(r.motor_displacement_ratio, 0.5f);
  ASSERT_EQ(hhv::mcu::parse_line("7 frame 0C1#0102", r), LineStatus::record);
  EXPECT_EQ(r.kind, hhv::mcu::RecordKind::frame);
  EXPECT_EQ(r.frame.id, 0xC1U);
  ASSERT_EQ(hhv::mcu::parse_line("8 step", r), LineStatus::record);
  EXPECT_EQ(r.kind, hhv::mcu::RecordKind::step);
  EXPECT_EQ(hhv::mcu::parse_line("18446744073709551616 step", r), LineStatus::bad_time);
  EXPECT_EQ(hhv::mcu::parse_line("1x step", r), LineStatus::bad_time);
  EXPECT_EQ(hhv::mcu::parse_line("1 evaluate 1 2 3", r), LineStatus::bad_kind);
  EXPECT_EQ(hhv::mcu::parse_line("1 eval 1 2", r), LineStatus::bad_number);
  EXPECT_EQ(hhv::mcu::parse_line("1 eval 1 2 3x", r), LineStatus::bad_number);
  EXPECT_EQ(hhv::mcu::parse_line("1 frame 123", r), LineStatus::bad_frame);
  EXPECT_EQ(hhv::mcu::parse_line("1 step now", r), LineStatus::extra_text);
  EXPECT_EQ(r.t_us, 8U);  // failures left the last good record alone
}

TEST(VectorRecord, ParsesXcpAndDaqRecords) {
  using hhv::mcu::LineStatus;
  hhv::mcu::Record<float> r{};
  ASSERT_EQ(hhv::mcu::parse_line("9 xcp 700#FF00", r), LineStatus::record);
  EXPECT_EQ(r.kind, hhv::mcu::RecordKind::xcp);
  EXPECT_EQ(r.frame.id, 0x700U);
  EXPECT_EQ(r.frame.dlc, 2U);
  EXPECT_EQ(r.frame.data[0], 0xFFU);
  ASSERT_EQ(hhv::mcu::parse_line("10 daq", r), LineStatus::record);
  EXPECT_EQ(r.kind, hhv::mcu::RecordKind::daq);
  EXPECT_EQ(hhv::mcu::parse_line("11 xcp FF00", r), LineStatus::bad_frame);
  EXPECT_EQ(hhv::mcu::parse_line("11 daq 2", r), LineStatus::extra_text);
  EXPECT_EQ(r.t_us, 10U);
}

TEST(VectorRecord, ParsesTheModeLineAndLeavesTheModeAloneOnErrors) {
  using hhv::mcu::ControllerMode;
  using hhv::mcu::LineStatus;
  hhv::mcu::Record<float> r{};
  ASSERT_EQ(hhv::mcu::parse_line("9 step", r), LineStatus::record);
  ControllerMode mode = ControllerMode::standard;
  EXPECT_EQ(hhv::mcu::parse_line(" mode\taccumulator \r", r, mode), LineStatus::mode);
  EXPECT_EQ(mode, ControllerMode::accumulator);
  EXPECT_EQ(hhv::mcu::parse_line("mode map", r, mode), LineStatus::mode);
  EXPECT_EQ(mode, ControllerMode::map);
  EXPECT_EQ(hhv::mcu::parse_line("mode maps", r, mode), LineStatus::bad_mode);
  EXPECT_EQ(hhv::mcu::parse_line("mode default", r, mode), LineStatus::mode);
  EXPECT_EQ(mode, ControllerMode::standard);
  mode = ControllerMode::accumulator;
  EXPECT_EQ(hhv::mcu::parse_line("mode", r, mode), LineStatus::bad_mode);
  EXPECT_EQ(hhv::mcu::parse_line("mode turbo", r, mode), LineStatus::bad_mode);
  EXPECT_EQ(hhv::mcu::parse_line("mode accumulators", r, mode), LineStatus::bad_mode);
  EXPECT_EQ(hhv::mcu::parse_line("mode accumulator now", r, mode), LineStatus::extra_text);
  EXPECT_EQ(hhv::mcu::parse_line("modes accumulator", r, mode), LineStatus::bad_time);
  EXPECT_EQ(hhv::mcu::parse_line("1 mode accumulator", r, mode), LineStatus::bad_kind);
  EXPECT_EQ(mode, ControllerMode::accumulator);  // failures left the mode alone
  EXPECT_EQ(r.t_us, 9U);                         // ... and the record
  // The two-argument parser reads a mode line too, and drops its value.
  EXPECT_EQ(hhv::mcu::parse_line("mode default", r), LineStatus::mode);
  EXPECT_STREQ(hhv::mcu::to_string(ControllerMode::accumulator), "accumulator");
  EXPECT_STREQ(hhv::mcu::to_string(ControllerMode::standard), "default");
  EXPECT_STREQ(hhv::mcu::to_string(ControllerMode::map), "map");
  EXPECT_NE(std::string(hhv::mcu::describe(LineStatus::bad_mode)).find("'mode accumulator'"),
            std::string::npos);
}

/// A PLANT_ACCUM frame from the generated codec (E2E-protected), or one with DLC 0 if the
/// codec refused the values.
hhv::can::Frame plant_accum_frame(float pressure_bar, float soc, std::uint8_t counter) {
  hhv::can::PlantAccum<float> m{};
  m.accum_pressure_bar = pressure_bar;
  m.accum_soc = soc;
  m.alive_counter = counter;
  hhv::can::Frame f{};
  EXPECT_EQ(hhv::can::encode(m, f), hhv::can::Status::ok);
  return f;
}

/// Feeds `frames` at 1 ms intervals to `w`, then steps it at `step_us`; returns what it printed.
std::string frames_then_step(hhv::mcu::ControllerWorkload<float>& w,
                             const hhv::can::Frame* frames, int count, std::uint64_t step_us) {
  hhv::mcu::LineWriter out;
  testing::internal::CaptureStdout();
  for (int i = 0; i < count; ++i) {
    hhv::mcu::Record<float> r{};
    r.kind = hhv::mcu::RecordKind::frame;
    r.t_us = 1000U * static_cast<std::uint64_t>(i);
    r.frame = frames[i];
    w.on_frame(r, out);
  }
  hhv::mcu::Record<float> step{};
  step.kind = hhv::mcu::RecordKind::step;
  step.t_us = step_us;
  w.print(step, w.evaluate(step), out);
  out.flush_out();
  std::fflush(stdout);
  return testing::internal::GetCapturedStdout();
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

// Static: the workload's transmit hook points at it, so it must not move.
hhv::mcu::ControllerWorkload<float> g_workload;

TEST(ControllerWorkload, DefaultModeIgnoresPlantAccumAndPrintsNoEnergyLine) {
  g_workload.set_mode(hhv::mcu::ControllerMode::standard);
  EXPECT_EQ(g_workload.mode(), hhv::mcu::ControllerMode::standard);
  const hhv::can::Frame frames[] = {plant_accum_frame(200.0f, 0.4f, 0)};
  const std::string text = frames_then_step(g_workload, frames, 1, 2500);
  EXPECT_NE(text.find("0 rx 140#"), std::string::npos) << text;
  EXPECT_NE(text.find("result=ignored"), std::string::npos) << text;
  EXPECT_EQ(text.find(" energy "), std::string::npos) << text;
  EXPECT_EQ(count_of(text, "2500 step state="), 1U) << text;
}

TEST(ControllerWorkload, AccumulatorModeSupervisesPlantAccumAndPrintsItsCounters) {
  g_workload.set_mode(hhv::mcu::ControllerMode::accumulator);
  EXPECT_EQ(g_workload.mode(), hhv::mcu::ControllerMode::accumulator);
  hhv::can::Frame bad = plant_accum_frame(200.0f, 0.4f, 1);
  bad.data[0] = static_cast<std::uint8_t>(bad.data[0] ^ 0xFFU);
  const hhv::can::Frame frames[] = {plant_accum_frame(200.0f, 0.4f, 0), bad};
  const std::string text = frames_then_step(g_workload, frames, 2, 2500);
  EXPECT_NE(text.find("0 rx 140#"), std::string::npos) << text;
  EXPECT_NE(text.find("result=accepted"), std::string::npos) << text;
  EXPECT_NE(text.find("1000 rx 140#"), std::string::npos) << text;
  EXPECT_NE(text.find("result=crc_mismatch"), std::string::npos) << text;
  const std::size_t energy = text.find("2500 energy alpha_m=");
  ASSERT_NE(energy, std::string::npos) << text;
  EXPECT_LT(energy, text.find("2500 step state=")) << "the energy line comes before the step line";
  for (const char* field : {" equivalence_factor=", " equivalent_fuel_g_s=", " regenerating=0",
                            " accum_accepted=1", " accum_timeouts=0", " accum_crc_errors=1",
                            " accum_counter_errors=0", " accum_dlc_errors=0",
                            " accum_range_errors=0"}) {
    EXPECT_NE(text.find(field, energy), std::string::npos) << field << " in " << text;
  }
  // No PLANT_ACCUM for 100 ms (> the 30 ms timeout): the monitor counts one timeout.
  const std::string later = frames_then_step(g_workload, nullptr, 0, 102500);
  EXPECT_NE(later.find(" accum_timeouts=1"), std::string::npos) << later;
  // Switching back forgets the accumulator mode's counters and lines.
  g_workload.set_mode(hhv::mcu::ControllerMode::standard);
  EXPECT_EQ(frames_then_step(g_workload, nullptr, 0, 2500).find(" energy "), std::string::npos);
}

TEST(ControllerWorkload, PrintsTheAccumulatorCalibrationAsCommentLines) {
  g_workload.set_mode(hhv::mcu::ControllerMode::accumulator);
  hhv::mcu::LineWriter out;
  testing::internal::CaptureStdout();
  g_workload.print_accumulator_calibration(out);
  std::fflush(stdout);
  const std::string text = testing::internal::GetCapturedStdout();
  const hhv::control::ControllerCalibration<float> defaults{};
  char expected[64];
  hhv::mcu::format_hex_float(defaults.accumulator.max_pressure_Pa, expected);
  EXPECT_NE(text.find(std::string("max_pressure_Pa=") + expected), std::string::npos) << text;
  EXPECT_EQ(count_of(text, "# calibration "), 3U) << text;
  EXPECT_EQ(count_of(text, "\n"), 3U) << text;
  const auto accum = hhv::control::index_of(hhv::control::InputId::accum);
  EXPECT_NE(text.find(" accum_timeout_us=" + std::to_string(defaults.timeouts.timeout_us[accum])),
            std::string::npos) << text;
}

}  // namespace
