// Reading and writing little-endian (Intel) bit fields of a CAN payload, the DBC's `@1` layout.
// Bit n of the payload is bit (n % 8) of byte (n / 8); a field's LSB sits at its start bit.
#pragma once
#include <cstdint>

namespace hhv::can {

// ---- 32-bit path: fields of 1..32 bits in the payload held as two 32-bit words ----------------
// What the generated codec uses for every field that fits 32 bits: a field costs a shift, a mask
// and an OR (two of each where it crosses bit 32), all in 32-bit registers, so a 32-bit MCU never
// needs libgcc's 64-bit helpers. Same bits as put_bits_le/get_bits_le below.

/// The 8 payload bytes as two little-endian 32-bit words: `lo` = bytes 0..3 (bit n of the payload
/// is bit n of lo), `hi` = bytes 4..7 (bit n is bit n - 32 of hi). Independent of the host's byte
/// order.
struct PayloadWords {
  std::uint32_t lo = 0;  ///< payload bits 0..31
  std::uint32_t hi = 0;  ///< payload bits 32..63
};

/// Reads the payload into words. Returns them. Cost: 8 byte loads, shifts and ORs (one or two
/// word loads once the compiler merges them).
constexpr PayloadWords load_payload(const std::uint8_t (&data)[8]) noexcept {
  PayloadWords w{};
  w.lo = static_cast<std::uint32_t>(data[0]) | (static_cast<std::uint32_t>(data[1]) << 8U) |
         (static_cast<std::uint32_t>(data[2]) << 16U) | (static_cast<std::uint32_t>(data[3]) << 24U);
  w.hi = static_cast<std::uint32_t>(data[4]) | (static_cast<std::uint32_t>(data[5]) << 8U) |
         (static_cast<std::uint32_t>(data[6]) << 16U) | (static_cast<std::uint32_t>(data[7]) << 24U);
  return w;
}

/// Writes the words into all 8 payload bytes. Returns nothing. Cost: 8 shifts and byte stores.
constexpr void store_payload(const PayloadWords& w, std::uint8_t (&data)[8]) noexcept {
  for (unsigned i = 0; i < 4U; ++i) {
    data[i] = static_cast<std::uint8_t>(w.lo >> (8U * i));
    data[4U + i] = static_cast<std::uint8_t>(w.hi >> (8U * i));
  }
}

/// Mask of the low `Length` bits (1..32). Returns it. Cost: none (a constant).
template <unsigned Length>
constexpr std::uint32_t low_bits_mask32() noexcept {
  static_assert(Length >= 1U && Length <= 32U, "a 32-bit field has 1..32 bits");
  if constexpr (Length == 32U) {
    return 0xFFFFFFFFU;
  } else {
    return (std::uint32_t{1} << Length) - 1U;
  }
}

/// ORs the low `Length` bits of `raw` into the field at bit `Start` (Intel order) of `w`. The
/// field's bits must be 0 in `w` (the codec starts from a zero payload; its fields never overlap).
/// Start + Length <= 64 and 1 <= Length <= 32 are checked at compile time. Returns nothing.
/// Cost: a mask, one or two shifts and ORs.
template <unsigned Start, unsigned Length>
constexpr void put_bits_le32(PayloadWords& w, std::uint32_t raw) noexcept {
  static_assert(Length >= 1U && Length <= 32U && Start + Length <= 64U, "field leaves the payload");
  const std::uint32_t bits = raw & low_bits_mask32<Length>();
  if constexpr (Start >= 32U) {
    w.hi |= bits << (Start - 32U);
  } else if constexpr (Start + Length <= 32U) {
    w.lo |= bits << Start;
  } else {  // crosses bit 32: Start >= 1 here, so both shifts are below 32
    w.lo |= bits << Start;
    w.hi |= bits >> (32U - Start);
  }
}

/// Reads the `Length`-bit field at bit `Start` (Intel order) of `w`; the range is checked at
/// compile time as for put_bits_le32. Returns it as an unsigned value (LSB = bit `Start`).
/// Cost: one or two shifts, an OR and a mask.
template <unsigned Start, unsigned Length>
constexpr std::uint32_t get_bits_le32(const PayloadWords& w) noexcept {
  static_assert(Length >= 1U && Length <= 32U && Start + Length <= 64U, "field leaves the payload");
  if constexpr (Start >= 32U) {
    return (w.hi >> (Start - 32U)) & low_bits_mask32<Length>();
  } else if constexpr (Start + Length <= 32U) {
    return (w.lo >> Start) & low_bits_mask32<Length>();
  } else {
    return ((w.lo >> Start) | (w.hi << (32U - Start))) & low_bits_mask32<Length>();
  }
}

/// Two's-complement sign extension of a `Length`-bit field (1..32) held in the low bits of `raw`
/// (higher bits ignored), without implementation-defined conversions. Returns the signed value.
/// Cost: a mask, an XOR and a subtraction (a compare for Length 32).
template <unsigned Length>
constexpr std::int32_t sign_extend32(std::uint32_t raw) noexcept {
  static_assert(Length >= 1U && Length <= 32U, "a 32-bit field has 1..32 bits");
  if constexpr (Length == 32U) {
    return raw >= 0x80000000U ? -static_cast<std::int32_t>(~raw) - 1 : static_cast<std::int32_t>(raw);
  } else {
    constexpr std::uint32_t sign = std::uint32_t{1} << (Length - 1U);
    // (raw ^ sign) < 2^Length <= 2^31 and sign <= 2^30: both fit int32.
    return static_cast<std::int32_t>((raw & low_bits_mask32<Length>()) ^ sign) -
           static_cast<std::int32_t>(sign);
  }
}

// ---- 64-bit path: any field of 1..64 bits, one bit at a time ----------------------------------
// Kept for fields longer than 32 bits and as the reference the 32-bit path is tested against.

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
