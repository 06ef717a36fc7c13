// The candump log writer: formats frames exactly as can-utils' `candump -l` does
// (lib.c: sprint_canframe) with the `(%010llu.%06llu)` timestamp in front.
#include "can/candump_log.hpp"

#include <cerrno>
#include <cstring>

namespace hhv::can {
namespace {

constexpr std::uint32_t kErrFlag = 0x20000000U;
constexpr std::uint32_t kSffMask = 0x7FFU;
constexpr std::uint32_t kEffMask = 0x1FFFFFFFU;

// Formats into `out` (at least 64 bytes); returns the length.
int format_line(char* out, std::size_t size, std::uint64_t timestamp_us, const char* interface,
                const Frame& frame, bool error_frame) {
  const auto seconds = static_cast<unsigned long long>(timestamp_us / 1000000U);
  const auto micros = static_cast<unsigned long long>(timestamp_us % 1000000U);
  int n = std::snprintf(out, size, "(%010llu.%06llu) %s ", seconds, micros, interface);
  if (n < 0) return 0;
  auto at = static_cast<std::size_t>(n);
  if (error_frame) {
    n = std::snprintf(out + at, size - at, "%08X#", (frame.id & kEffMask) | kErrFlag);
  } else if (frame.id > kSffMask) {
    n = std::snprintf(out + at, size - at, "%08X#", frame.id & kEffMask);
  } else {
    n = std::snprintf(out + at, size - at, "%03X#", frame.id);
  }
  at += static_cast<std::size_t>(n);
  static constexpr char kHex[] = "0123456789ABCDEF";
  const unsigned dlc = frame.dlc > 8 ? 8U : frame.dlc;
  for (unsigned i = 0; i < dlc && at + 3 < size; ++i) {
    out[at++] = kHex[frame.data[i] >> 4U];
    out[at++] = kHex[frame.data[i] & 0x0FU];
  }
  out[at] = '\0';
  return static_cast<int>(at);
}

}  // namespace

std::string candump_line(std::uint64_t timestamp_us, const std::string& interface,
                         const Frame& frame, bool error_frame) {
  char line[128];
  const int n = format_line(line, sizeof line, timestamp_us, interface.c_str(), frame, error_frame);
  return std::string(line, static_cast<std::size_t>(n));
}

CandumpLogWriter::CandumpLogWriter(const std::string& path, std::string interface)
    : interface_(std::move(interface)) {
  if (interface_.size() > 32) interface_.resize(32);
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    throw BusError("cannot write the trace '" + path + "': " + std::strerror(errno) +
                   " (check the folder exists and is writable)");
  }
}

CandumpLogWriter::~CandumpLogWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void CandumpLogWriter::write(std::uint64_t timestamp_us, const Frame& frame, bool error_frame) {
  char line[128];
  const int n = format_line(line, sizeof line - 1, timestamp_us, interface_.c_str(), frame,
                            error_frame);
  line[n] = '\n';
  std::fwrite(line, 1, static_cast<std::size_t>(n) + 1, file_);
  ++lines_;
}

}  // namespace hhv::can
