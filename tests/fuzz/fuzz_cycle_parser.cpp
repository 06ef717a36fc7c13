// libFuzzer target: the EPA cycle-file parser (hhv::sim::load_epa_cycle) fed any bytes through a
// temporary file. It must either return a well-formed Cycle or throw one-line CycleError.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_input.hpp"
#include "sim/cycle.hpp"

namespace {

using hhv_fuzz::require;

// A private temporary file for the whole fuzzing run (removed at exit).
const std::string& temp_path() {
  static const std::string path = [] {
    // /dev/shm (RAM) when there is one: a file per input on a disk is the slow part.
    char name[] = "/dev/shm/hhv-fuzz-cycle-XXXXXX";
    if (access("/dev/shm", W_OK) != 0) std::snprintf(name, sizeof name, "/tmp/hhv-fuzz-cycle-XXXXXX");
    const int fd = mkstemp(name);
    if (fd < 0) std::abort();
    close(fd);
    std::string p = name;
    static const std::string keep = p;
    std::atexit([] { std::remove(keep.c_str()); });
    return p;
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = temp_path();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  try {
    const hhv::sim::Cycle c = hhv::sim::load_epa_cycle(path, hhv::sim::kThesisMphToMs);
    require(c.time_s.size() >= 2 && c.time_s.size() == c.speed_m_s.size());
    for (std::size_t i = 0; i < c.time_s.size(); ++i) {
      require(std::isfinite(c.time_s[i]) && c.time_s[i] >= 0.0);
      require(std::isfinite(c.speed_m_s[i]) && c.speed_m_s[i] >= 0.0);
      if (i > 0) require(c.time_s[i] > c.time_s[i - 1]);
    }
    require(std::isfinite(c.duration_s()) && c.duration_s() > 0.0);
    const std::vector<double> a = hhv::sim::backward_difference_acceleration(c);
    require(a.size() == c.time_s.size());
  } catch (const hhv::sim::CycleError& e) {
    const std::string what = e.what();
    require(!what.empty() && what.find('\n') == std::string::npos);  // one line
    require(what.rfind(path, 0) == 0);                                // names the file
  }
  return 0;
}
