// Unit tests of the drive-cycle loader and the built-in ECE-15 cycle: parsing EPA's format,
// one clear error per malformed line, and the cycle's published distance and duration.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "sim/cycle.hpp"

namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("hhv_cycle_" + name);
  std::ofstream(path) << text;
  return path.string();
}

std::string error_of(const std::string& text) {
  const std::string p = write_temp("bad.txt", text);
  try {
    hhv::sim::load_epa_cycle(p, 1.0);
  } catch (const hhv::sim::CycleError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Cycle, ParsesEpaFormatWithQuotedHeaders) {
  const auto p = write_temp("ok.txt",
                            "\"DEMO.TXT\tDemo\"\n\"Test Time, secs Target Speed, mph\"\n0\t0\n1\t10\n2\t20.5\r\n\n");
  const auto c = hhv::sim::load_epa_cycle(p, 0.45);
  ASSERT_EQ(c.time_s.size(), 3u);
  EXPECT_DOUBLE_EQ(c.speed_m_s[2], 20.5 * 0.45);
  const auto a = hhv::sim::backward_difference_acceleration(c);
  EXPECT_DOUBLE_EQ(a[0], 0.0);
  EXPECT_DOUBLE_EQ(a[1], 4.5);
}

TEST(Cycle, EveryMalformedLineGetsFileLineAndReason) {
  const std::string h = "T\nH\n";
  EXPECT_NE(error_of(h + "0\t0\n1\tabc\n").find(":4: speed: not a number"), std::string::npos);
  EXPECT_NE(error_of(h + "0\t0\n0\t1\n").find(":4: time does not increase"), std::string::npos);
  EXPECT_NE(error_of(h + "0\t0\n1\tnan\n").find(":4: speed: NaN"), std::string::npos);
  EXPECT_NE(error_of(h + "0\t0\n1\n").find(":4: missing speed column"), std::string::npos);
  EXPECT_NE(error_of(h + "-1\t0\n").find(":3: negative time"), std::string::npos);
  EXPECT_NE(error_of(h + "0\t-3\n").find(":3: negative speed"), std::string::npos);
  EXPECT_NE(error_of(h + "0\t1e999\n").find(":3: speed: number out of range"), std::string::npos);
  EXPECT_NE(error_of(h + "0\tinf\n").find(":3: speed: number out of range"), std::string::npos);
  EXPECT_NE(error_of(h + "0\t1\t2\n").find(":3: unexpected third column"), std::string::npos);
  EXPECT_NE(error_of("").find("too short"), std::string::npos);
  EXPECT_NE(error_of(h + "0\t1\n").find("fewer than two samples"), std::string::npos);
}

TEST(Cycle, DirectoryAndMissingFileAreClearErrors) {
  try {
    hhv::sim::load_epa_cycle(std::filesystem::temp_directory_path().string(), 1.0);
    FAIL();
  } catch (const hhv::sim::CycleError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos);
  }
  EXPECT_THROW(hhv::sim::resolve_cycle("/no/such/file.txt", 1.0), hhv::sim::CycleError);
  EXPECT_THROW(hhv::sim::builtin_cycle("nope"), hhv::sim::CycleError);
}

TEST(Cycle, Ece15MatchesItsPublishedFigures) {
  // UN R83 Annex 4a: 195 s, theoretical distance 1.013 km, 60 s idling, max 50 km/h.
  const auto c = hhv::sim::builtin_cycle("ece15");
  EXPECT_DOUBLE_EQ(c.duration_s(), 195.0);
  double distance = 0, vmax = 0;
  int idle = 0;
  for (std::size_t i = 1; i < c.time_s.size(); ++i) {
    distance += 0.5 * (c.speed_m_s[i] + c.speed_m_s[i - 1]);  // trapezoid, 1 s steps
    vmax = std::max(vmax, c.speed_m_s[i]);
    if (c.speed_m_s[i] == 0 && c.speed_m_s[i - 1] == 0) ++idle;
  }
  EXPECT_NEAR(distance, 1013.0, 1013.0 * 0.005);
  EXPECT_NEAR(vmax * 3.6, 50.0, 1e-9);
  EXPECT_EQ(idle, 60);
}

TEST(Cycle, EpaFilesFromSharedFolder) {
  const std::string dir = std::string(HHV_SHARED_DIR) + "/cycles/";
  if (!std::filesystem::exists(dir + "nycccol.txt")) {
    GTEST_SKIP() << "EPA cycles absent: expected " << dir << "nycccol.txt (../shared/cycles)";
  }
  const auto nycc = hhv::sim::load_epa_cycle(dir + "nycccol.txt", 0.45);
  const auto hwy = hhv::sim::load_epa_cycle(dir + "hwycol.txt", 0.45);
  EXPECT_EQ(nycc.name, "NYCC");
  EXPECT_EQ(nycc.time_s.size(), 599u);
  EXPECT_EQ(hwy.time_s.size(), 766u);
}
