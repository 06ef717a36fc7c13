// Host unit tests of the vector runner's text layer: hex-float printing against glibc's
// printf("%a"), number parsing against strtod, CAN frame text and the record parser.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "can_frame_text.hpp"
#include "hex_float_format.hpp"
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

}  // namespace
