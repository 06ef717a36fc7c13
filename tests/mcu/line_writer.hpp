// Builds one output line of the vector runner in a fixed buffer and hands it to the platform;
// numbers go out as exact hex floats so the MCU and the host print identical text.
#pragma once
#include <cstddef>
#include <cstdint>

#include "can_frame_text.hpp"
#include "hex_float_format.hpp"
#include "runner_platform.hpp"

namespace hhv::mcu {

/// A line of at most kCapacity characters; text past that is dropped and counted in
/// truncated(). Static footprint: kCapacity + 1 bytes; no heap.
class LineWriter {
 public:
  static constexpr std::size_t kCapacity = 511;

  /// Appends a NUL-terminated string. Costs O(length).
  LineWriter& text(const char* s) noexcept {
    while (*s != '\0') put(*s++);
    return *this;
  }

  /// Appends an unsigned decimal integer. Costs O(digits).
  LineWriter& integer(std::uint64_t value) noexcept {
    char reversed[20];
    int count = 0;
    do {
      reversed[count++] = static_cast<char>('0' + value % 10U);
      value /= 10U;
    } while (value != 0U);
    while (count > 0) put(reversed[--count]);
    return *this;
  }

  /// Appends a number exactly as a hex float ("0x1.8p+3"). Costs O(1).
  LineWriter& real(double value) noexcept {
    char digits[kHexFloatMaxChars];
    format_hex_float(value, digits);
    return text(digits);
  }

  /// Appends a CAN frame as ID#DATA. Costs O(dlc).
  LineWriter& frame(const hhv::can::Frame& f) noexcept {
    char digits[kCanFrameMaxChars];
    format_can_frame(f, digits);
    return text(digits);
  }

  /// Ends the line with '\n', writes it to standard output and starts a new one. Costs one
  /// platform write.
  void flush_out() noexcept { flush(false); }

  /// Ends the line with '\n', writes it to standard error and starts a new one.
  void flush_err() noexcept { flush(true); }

  /// Lines that lost characters because they were longer than kCapacity (only grows).
  std::uint32_t truncated() const noexcept { return truncated_; }

  /// Lines the platform did not write out in full (only grows).
  std::uint32_t lost() const noexcept { return lost_; }

 private:
  void put(char c) noexcept {
    if (length_ < kCapacity) {
      buffer_[length_++] = c;
    } else {
      overflowed_ = true;
    }
  }

  void flush(bool to_err) noexcept {
    if (overflowed_) ++truncated_;
    buffer_[length_++] = '\n';
    const bool written = to_err ? platform::write_err(buffer_, length_)
                                : platform::write_out(buffer_, length_);
    if (!written) ++lost_;
    length_ = 0;
    overflowed_ = false;
  }

  char buffer_[kCapacity + 1] = {};
  std::size_t length_ = 0;
  std::uint32_t truncated_ = 0;
  std::uint32_t lost_ = 0;
  bool overflowed_ = false;
};

}  // namespace hhv::mcu
