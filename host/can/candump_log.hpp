// A writer of can-utils' candump log format, `(seconds.micros) IFACE ID#DATA` one frame a line,
// as `candump -l` writes and canplayer and python-can's can.LogReader read.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>

#include "can/bus.hpp"
#include "hhv/can/frame.hpp"

namespace hhv::can {

/// One candump log line without the newline: 3 hex digits for standard IDs (≤ 0x7FF), 8 for
/// extended ones, 8 with CAN_ERR_FLAG (0x20000000) set for error frames; data in uppercase hex.
std::string candump_line(std::uint64_t timestamp_us, const std::string& interface,
                         const Frame& frame, bool error_frame = false);

/// Appends frames to a candump log file; the file is flushed and closed by the destructor.
class CandumpLogWriter {
 public:
  /// Creates (truncates) `path`. Throws BusError with one line if it cannot be written.
  CandumpLogWriter(const std::string& path, std::string interface);
  CandumpLogWriter(const CandumpLogWriter&) = delete;
  CandumpLogWriter& operator=(const CandumpLogWriter&) = delete;
  ~CandumpLogWriter();

  /// Writes one line. Cost: one formatted write into a buffered file.
  void write(std::uint64_t timestamp_us, const Frame& frame, bool error_frame = false);

  /// Lines written so far.
  std::uint64_t lines() const { return lines_; }

 private:
  std::FILE* file_ = nullptr;
  std::string interface_;
  std::uint64_t lines_ = 0;
};

}  // namespace hhv::can
