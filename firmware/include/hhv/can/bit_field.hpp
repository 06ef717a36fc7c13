// Reading and writing little-endian (Intel) bit fields of a CAN payload, the DBC's `@1` layout.
// Bit n of the payload is bit (n % 8) of byte (n / 8); a field's LSB sits at its start bit.
#pragma once
#include <cstdint>

namespace hhv::can {

/// Writes the low `length` bits of `raw` into `data` starting at bit `start` (Intel order).
/// Other bits are kept. The caller guarantees start + length <= 64 and 1 <= length <= 64
/// (the generator checks this against the DBC). Returns nothing. Cost: `length` bit steps.
constexpr void put_bits_le(std::uint8_t (&data)[8], unsigned start, unsigned length,
                           std::uint64_t raw) noexcept {
  for (unsigned i = 0; i < length && i < 64U; ++i) {
    const unsigned pos = start + i;
    if (pos >= 64U) {
      break;
    }
    const auto mask = static_cast<std::uint8_t>(1U << (pos % 8U));
    if (((raw >> i) & 1U) != 0U) {
      data[pos / 8U] = static_cast<std::uint8_t>(data[pos / 8U] | mask);
    } else {
      data[pos / 8U] = static_cast<std::uint8_t>(data[pos / 8U] & ~mask);
    }
  }
}

/// Reads `length` bits of `data` starting at bit `start` (Intel order).
/// Returns them as an unsigned value (LSB = bit `start`). Cost: `length` bit steps.
constexpr std::uint64_t get_bits_le(const std::uint8_t (&data)[8], unsigned start,
                                    unsigned length) noexcept {
  std::uint64_t raw = 0;
  for (unsigned i = 0; i < length && i < 64U; ++i) {
    const unsigned pos = start + i;
    if (pos >= 64U) {
      break;
    }
    if (((data[pos / 8U] >> (pos % 8U)) & 1U) != 0U) {
      raw |= std::uint64_t{1} << i;
    }
  }
  return raw;
}

/// Two's-complement sign extension of a `length`-bit field (1..64).
/// Returns the signed value. Cost: a few integer operations.
constexpr std::int64_t sign_extend(std::uint64_t raw, unsigned length) noexcept {
  if (length == 0U || length >= 64U) {
    return static_cast<std::int64_t>(raw);
  }
  const std::uint64_t sign = std::uint64_t{1} << (length - 1U);
  const std::uint64_t mask = (std::uint64_t{1} << length) - 1U;
  raw &= mask;
  return (raw & sign) != 0U ? static_cast<std::int64_t>(raw | ~mask)
                            : static_cast<std::int64_t>(raw);
}

}  // namespace hhv::can
