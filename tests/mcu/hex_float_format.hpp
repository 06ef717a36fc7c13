// Prints a float or double exactly, as a C99 hexadecimal floating literal (printf "%a" style).
// The vector runner prints with it on the MCU and on the host, so equal values give equal text.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace hhv::mcu {

/// Room format_hex_float needs, with the terminating NUL: "-0x1.fffffffffffffp-1022" + NUL.
inline constexpr std::size_t kHexFloatMaxChars = 25;

/// Writes `value` into `out` exactly (no rounding), the way glibc's printf("%a") prints a
/// double: "0x1.8p+3", "-0x1p-2", "0x0p+0", "-0x0p+0", "0x0.0000000000001p-1022" (subnormal),
/// "inf", "-inf", "nan", "-nan". A float argument is promoted to double first, which is exact.
/// Returns the number of characters written, not counting the NUL that follows them.
/// `out` must hold kHexFloatMaxChars characters. Costs O(1): at most 13 hex digits.
inline std::size_t format_hex_float(double value, char* out) noexcept {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  const bool negative = (bits >> 63) != 0U;
  const unsigned biased_exponent = static_cast<unsigned>((bits >> 52) & 0x7FFU);
  std::uint64_t fraction = bits & ((std::uint64_t{1} << 52) - 1U);
  static constexpr char kDigits[] = "0123456789abcdef";

  std::size_t n = 0;
  if (negative) out[n++] = '-';
  if (biased_exponent == 0x7FFU) {  // infinity or NaN
    const char* word = fraction == 0U ? "inf" : "nan";
    for (int i = 0; i < 3; ++i) out[n++] = word[i];
    out[n] = '\0';
    return n;
  }
  out[n++] = '0';
  out[n++] = 'x';
  int exponent = 0;
  if (biased_exponent == 0U) {  // zero or subnormal: 0x0.<fraction>p-1022
    out[n++] = '0';
    exponent = fraction == 0U ? 0 : -1022;
  } else {
    out[n++] = '1';
    exponent = static_cast<int>(biased_exponent) - 1023;
  }
  if (fraction != 0U) {
    out[n++] = '.';
    int digits = 13;  // 52 fraction bits = 13 hex digits; drop the trailing zero digits
    while ((fraction & 0xFU) == 0U) {
      fraction >>= 4;
      --digits;
    }
    for (int i = digits - 1; i >= 0; --i) {
      out[n + static_cast<std::size_t>(i)] = kDigits[fraction & 0xFU];
      fraction >>= 4;
    }
    n += static_cast<std::size_t>(digits);
  }
  out[n++] = 'p';
  out[n++] = exponent < 0 ? '-' : '+';
  unsigned magnitude = static_cast<unsigned>(exponent < 0 ? -exponent : exponent);
  char reversed[5];
  int count = 0;
  do {
    reversed[count++] = static_cast<char>('0' + magnitude % 10U);
    magnitude /= 10U;
  } while (magnitude != 0U);
  while (count > 0) out[n++] = reversed[--count];
  out[n] = '\0';
  return n;
}

}  // namespace hhv::mcu
