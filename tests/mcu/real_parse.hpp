// Reads a number written as text (hexadecimal or decimal floating literal) without strtod,
// whose newlib version allocates; the same code runs on the MCU and on the host.
#pragma once
#include <cmath>
#include <cstdint>
#include <limits>

namespace hhv::mcu {
namespace detail {

/// Value of a hex digit, or -1. Costs O(1).
constexpr int hex_digit_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// Case-insensitive match of `word` (lower case) at `text`; returns the pointer past it or
/// nullptr. Costs O(length of word).
inline const char* match_word(const char* text, const char* word) noexcept {
  for (; *word != '\0'; ++word, ++text) {
    const char c = (*text >= 'A' && *text <= 'Z') ? static_cast<char>(*text - 'A' + 'a') : *text;
    if (c != *word) return nullptr;
  }
  return text;
}

/// Reads an optional sign and decimal digits of an exponent, clamped to ±100000 so that
/// absurd exponents saturate instead of overflowing. Returns the pointer past the digits or
/// nullptr when there is no digit. Costs O(number of digits).
inline const char* parse_exponent(const char* text, long& exponent) noexcept {
  bool negative = false;
  if (*text == '+' || *text == '-') negative = *text++ == '-';
  if (*text < '0' || *text > '9') return nullptr;
  long value = 0;
  for (; *text >= '0' && *text <= '9'; ++text) {
    if (value < 100000) value = value * 10 + (*text - '0');
  }
  exponent = negative ? -value : value;
  return text;
}

/// 10^k for k = 0..22, each exact in a double.
constexpr double kExactPowersOfTen[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                          1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                          1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/// mantissa · 10^exponent10 in double. Correctly rounded when mantissa ≤ 2^53 and
/// |exponent10| ≤ 22 (Clinger's fast path); otherwise within a few ulp. Costs O(|exp|/22).
inline double scale_by_power_of_ten(std::uint64_t mantissa, long exponent10) noexcept {
  double value = static_cast<double>(mantissa);
  if (mantissa == 0U) return 0.0;
  if (exponent10 > 400) exponent10 = 400;  // saturates to inf below
  if (exponent10 < -400) exponent10 = -400;
  while (exponent10 > 22) {
    value *= 1e22;
    exponent10 -= 22;
  }
  while (exponent10 < -22) {
    value /= 1e22;
    exponent10 += 22;
  }
  return exponent10 >= 0 ? value * kExactPowersOfTen[exponent10]
                         : value / kExactPowersOfTen[-exponent10];
}

/// Parses an unsigned hex floating literal after its "0x": digits, optional '.', optional
/// p-exponent. Exact for up to 15 significant hex digits. Returns the pointer past it or
/// nullptr. Costs O(length).
inline const char* parse_hex_body(const char* text, double& out) noexcept {
  std::uint64_t mantissa = 0;
  long exponent2 = 0;
  bool any_digit = false;
  bool after_point = false;
  for (;; ++text) {
    if (*text == '.' && !after_point) {
      after_point = true;
      continue;
    }
    const int digit = hex_digit_value(*text);
    if (digit < 0) break;
    any_digit = true;
    if (mantissa < (std::uint64_t{1} << 59)) {
      mantissa = mantissa * 16U + static_cast<unsigned>(digit);
      if (after_point) exponent2 -= 4;
    } else if (!after_point) {
      exponent2 += 4;  // digits past 15 significant ones are dropped (truncation)
    }
  }
  if (!any_digit) return nullptr;
  if (*text == 'p' || *text == 'P') {
    long written = 0;
    const char* end = parse_exponent(text + 1, written);
    if (end == nullptr) return nullptr;
    exponent2 += written;
    text = end;
  }
  if (exponent2 > 100000) exponent2 = 100000;
  if (exponent2 < -100000) exponent2 = -100000;
  out = std::ldexp(static_cast<double>(mantissa), static_cast<int>(exponent2));
  return text;
}

/// Parses an unsigned decimal literal: digits, optional '.', digits, optional e-exponent.
/// Returns the pointer past it or nullptr. Costs O(length).
inline const char* parse_decimal_body(const char* text, double& out) noexcept {
  std::uint64_t mantissa = 0;
  long exponent10 = 0;
  bool any_digit = false;
  bool after_point = false;
  for (;; ++text) {
    if (*text == '.' && !after_point) {
      after_point = true;
      continue;
    }
    if (*text < '0' || *text > '9') break;
    any_digit = true;
    if (mantissa < 1000000000000000000ULL) {  // keep 19 significant digits
      mantissa = mantissa * 10U + static_cast<unsigned>(*text - '0');
      if (after_point) --exponent10;
    } else if (!after_point) {
      ++exponent10;
    }
  }
  if (!any_digit) return nullptr;
  if (*text == 'e' || *text == 'E') {
    long written = 0;
    const char* end = parse_exponent(text + 1, written);
    if (end == nullptr) return nullptr;
    exponent10 += written;
    text = end;
  }
  out = scale_by_power_of_ten(mantissa, exponent10);
  return text;
}

}  // namespace detail

/// Parses one number at `text`: an optional sign, then a C99 hex floating literal
/// ("0x1.99999ap+3", exact for ≤ 15 significant hex digits — use it for bit-exact vectors), a
/// decimal literal ("-12.5", "3e-2"; correctly rounded for ≤ 15 significant digits and
/// |exponent| ≤ 22), "inf"/"infinity" or "nan". The number is read into a double, then
/// rounded once to Real. On success stores it in `out` and returns the pointer just past it;
/// on failure returns nullptr and leaves `out` alone. Does not skip leading blanks and does
/// not look at what follows. Costs O(length of the number), no allocation.
template <typename Real>
const char* parse_real(const char* text, Real& out) noexcept {
  if (text == nullptr) return nullptr;
  bool negative = false;
  if (*text == '+' || *text == '-') negative = *text++ == '-';
  double magnitude = 0.0;
  const char* end = nullptr;
  if (text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
    end = detail::parse_hex_body(text + 2, magnitude);
  } else if ((end = detail::match_word(text, "infinity")) != nullptr ||
             (end = detail::match_word(text, "inf")) != nullptr) {
    magnitude = std::numeric_limits<double>::infinity();
  } else if ((end = detail::match_word(text, "nan")) != nullptr) {
    magnitude = std::numeric_limits<double>::quiet_NaN();
  } else {
    end = detail::parse_decimal_body(text, magnitude);
  }
  if (end == nullptr) return nullptr;
  out = static_cast<Real>(negative ? -magnitude : magnitude);
  return end;
}

}  // namespace hhv::mcu
