// Regression tests of bugs the hardening work (issue 8) found with fuzzers and hostile input:
// each test names the input that once crashed, hung or slipped through, and what it must get now.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "can/socketcan_bus.hpp"
#include "sim/cycle.hpp"

namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() /
                     ("hhv-hardening-" + std::to_string(::getpid()) + "-" +
                      ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

// The CycleError message of loading `path`, or "" if it loaded.
std::string load_error(const std::string& path) {
  try {
    hhv::sim::load_epa_cycle(path, hhv::sim::kThesisMphToMs);
  } catch (const hhv::sim::CycleError& e) {
    return e.what();
  }
  return "";
}

// A FIFO as the cycle file used to block in open() forever; now it is refused at once. The load
// runs in a child with an alarm, so a regression fails the test instead of hanging it.
TEST(HardeningRegression, CycleFileThatIsAFifoIsRefusedNotWaitedOn) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const fs::path fifo = temp_dir() / "cycle.fifo";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EXIT(
      {
        ::alarm(5);
        const std::string e = load_error(fifo.string());
        std::_Exit(e.find("not a regular file") != std::string::npos ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
  fs::remove_all(fifo.parent_path());
}

// /dev/zero never ends and has no newline: getline grew without bound. Now: refused at once.
TEST(HardeningRegression, CycleFileThatIsADeviceIsRefused) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::alarm(5);
        const std::string e = load_error("/dev/zero");
        std::_Exit(e.find("not a regular file") != std::string::npos ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

// "12<NUL>garbage" parsed as 12 (strtod stops at the NUL, which looked like the field's end).
TEST(HardeningRegression, EmbeddedNulInANumberIsNotANumber) {
  const fs::path f = temp_dir() / "nul.txt";
  {
    std::ofstream out(f, std::ios::binary);
    out << "title\nnames\n0\t0\n1\t1";
    out.put('\0');
    out << "7\n2\t3\n";
  }
  const std::string e = load_error(f.string());
  EXPECT_NE(e.find(":4: speed: not a number"), std::string::npos) << e;
  EXPECT_EQ(e.find('\0'), std::string::npos);
  fs::remove_all(f.parent_path());
}

// Binary garbage in a field was echoed whole into the error line (escape codes, megabytes).
TEST(HardeningRegression, GarbageIsQuotedShortAndPrintable) {
  const fs::path f = temp_dir() / "garbage.txt";
  {
    std::ofstream out(f, std::ios::binary);
    out << "title\nnames\n0\t\x1b[2J" << std::string(5000, 'x') << "\n";
  }
  const std::string e = load_error(f.string());
  ASSERT_FALSE(e.empty());
  EXPECT_LT(e.size(), f.string().size() + 120) << e;
  for (char c : e) EXPECT_TRUE(std::isprint(static_cast<unsigned char>(c))) << int(c);
  fs::remove_all(f.parent_path());
}

// A newline in --bus split the one error line in two ("CAN interface 'vcan<LF>0' does not
// exist"); names with whitespace, control characters, '/' or ':' are now refused up front.
TEST(HardeningRegression, InterfaceNameWithAControlCharacterIsOneLine) {
  for (const std::string& name : {std::string("vcan\n0"), std::string("vc an0"),
                                 std::string("../../x"), std::string("can:0"),
                                 std::string("vcan0\x1b[2J")}) {
    try {
      hhv::can::SocketCanBus bus(name, hhv::can::SocketCanOptions{});
      ADD_FAILURE() << "opened '" << name << "'";
    } catch (const hhv::can::BusError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("not a valid interface name"), std::string::npos) << what;
      for (char c : what) EXPECT_TRUE(std::isprint(static_cast<unsigned char>(c))) << what;
    }
  }
}

}  // namespace
