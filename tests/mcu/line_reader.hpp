// Splits the vector file into lines through a fixed buffer, with no heap: the runner reads
// its input the same way on the MCU (semihosting reads) and on the host.
#pragma once
#include <cstddef>

#include "runner_platform.hpp"

namespace hhv::mcu {

/// Outcome of LineReader::next.
enum class ReadStatus : unsigned char {
  line,        ///< a line is available through LineReader::line()
  end,         ///< the file is finished
  too_long,    ///< a line is longer than LineReader::kMaxLineChars
  read_error,  ///< the platform reported a read error
};

/// Reads lines of at most kMaxLineChars characters from platform::read_vector.
/// Static footprint: kMaxLineChars + 1 + kChunkChars bytes; no heap.
class LineReader {
 public:
  static constexpr std::size_t kMaxLineChars = 255;  ///< longest accepted line, without '\n'
  static constexpr std::size_t kChunkChars = 512;    ///< bytes asked of each read

  /// Reads the next line (without '\n' and NUL-terminated); a last line without '\n' counts.
  /// Returns what happened. Costs O(line length) plus one read per kChunkChars bytes.
  ReadStatus next() noexcept {
    std::size_t length = 0;
    bool have_any = false;
    for (;;) {  // bounded by the file size: every iteration consumes a byte or reads
      if (position_ == filled_) {
        if (at_end_) break;
        const long got = platform::read_vector(chunk_, kChunkChars);
        if (got < 0) return ReadStatus::read_error;
        if (got == 0) {
          at_end_ = true;
          break;
        }
        filled_ = static_cast<std::size_t>(got);
        position_ = 0;
      }
      const char c = chunk_[position_++];
      have_any = true;
      if (c == '\n') {
        line_[length] = '\0';
        ++line_number_;
        return ReadStatus::line;
      }
      if (length == kMaxLineChars) {
        ++line_number_;
        return ReadStatus::too_long;
      }
      line_[length++] = c;
    }
    if (!have_any) return ReadStatus::end;
    line_[length] = '\0';
    ++line_number_;
    return ReadStatus::line;
  }

  /// The current line, NUL-terminated. Valid until the next call of next(). Costs O(1).
  const char* line() const noexcept { return line_; }

  /// 1-based number of the line last returned (0 before the first). Costs O(1).
  unsigned long line_number() const noexcept { return line_number_; }

 private:
  char line_[kMaxLineChars + 1] = {};
  char chunk_[kChunkChars] = {};
  std::size_t filled_ = 0;
  std::size_t position_ = 0;
  unsigned long line_number_ = 0;
  bool at_end_ = false;
};

}  // namespace hhv::mcu
