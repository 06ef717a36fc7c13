// A CAN frame as candump/cansend text, "123#DEADBEEF" (hex id, '#', 0..8 hex bytes), both ways.
// Used by the vector runner for `frame` records it reads and `tx` lines it prints.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hhv/can/frame.hpp"

namespace hhv::mcu {

/// Room format_can_frame needs, with the NUL: 3 id digits, '#', 16 data digits, NUL.
inline constexpr std::size_t kCanFrameMaxChars = 21;

/// Parses "ID#DATA" at `text`: ID is 1..3 hex digits (≤ 0x7FF, a standard identifier), DATA
/// is 0..16 hex digits, an even number (one byte = two digits). On success fills `out`
/// (dlc = number of bytes, unused bytes zero) and returns the pointer past the text; on failure
/// returns nullptr and leaves `out` alone. Costs O(length), at most 20 characters read.
inline const char* parse_can_frame(const char* text, hhv::can::Frame& out) noexcept {
  auto digit_value = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  hhv::can::Frame frame{};
  int id_digits = 0;
  for (; id_digits < 4 && digit_value(*text) >= 0; ++id_digits, ++text) {
    frame.id = frame.id * 16U + static_cast<std::uint32_t>(digit_value(*text));
  }
  if (id_digits == 0 || id_digits > 3 || frame.id > 0x7FFU || *text != '#') return nullptr;
  ++text;
  int data_digits = 0;
  for (; data_digits < 17 && digit_value(*text) >= 0; ++data_digits, ++text) {
    const auto nibble = static_cast<std::uint8_t>(digit_value(*text));
    std::uint8_t& byte = frame.data[data_digits / 2];
    byte = static_cast<std::uint8_t>((byte << 4) | nibble);
  }
  if (data_digits > 16 || data_digits % 2 != 0) return nullptr;
  frame.dlc = static_cast<std::uint8_t>(data_digits / 2);
  out = frame;
  return text;
}

/// Writes `frame` as "ID#DATA" (3 upper-case id digits, dlc bytes) into `out`, NUL-terminated.
/// Returns the number of characters written without the NUL. `out` must hold
/// kCanFrameMaxChars. A dlc above 8 is printed as 8 bytes. Costs O(dlc).
inline std::size_t format_can_frame(const hhv::can::Frame& frame, char* out) noexcept {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  std::size_t n = 0;
  out[n++] = kDigits[(frame.id >> 8) & 0x7U];
  out[n++] = kDigits[(frame.id >> 4) & 0xFU];
  out[n++] = kDigits[frame.id & 0xFU];
  out[n++] = '#';
  const unsigned length = frame.dlc > 8U ? 8U : frame.dlc;
  for (unsigned i = 0; i < length; ++i) {
    out[n++] = kDigits[frame.data[i] >> 4];
    out[n++] = kDigits[frame.data[i] & 0xFU];
  }
  out[n] = '\0';
  return n;
}

}  // namespace hhv::mcu
