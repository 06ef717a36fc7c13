// CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF, not reflected; check 0x4B), the E2E CRC.
// Table-driven and constexpr: the 256-byte table is built at compile time, no heap, no I/O.
#pragma once
#include <cstddef>
#include <cstdint>

namespace hhv::can {

/// Generator polynomial x^8 + x^4 + x^3 + x^2 + 1 of CRC-8/SAE-J1850, without the x^8 term.
inline constexpr std::uint8_t kCrc8Polynomial = 0x1D;
/// Start value of the CRC register.
inline constexpr std::uint8_t kCrc8Init = 0xFF;
/// Value XORed into the register to give the final CRC.
inline constexpr std::uint8_t kCrc8XorOut = 0xFF;
/// CRC of the ASCII bytes "123456789" (the catalogue's check value).
inline constexpr std::uint8_t kCrc8Check = 0x4B;

/// The 256-entry lookup table of CRC-8/SAE-J1850 (MSB first).
struct Crc8Table {
  std::uint8_t entry[256] = {};
};

/// Builds the lookup table. Returns the table. Cost: 256 x 8 shift/xor steps, at compile time.
constexpr Crc8Table make_crc8_table() noexcept {
  Crc8Table table{};
  for (unsigned byte = 0; byte < 256U; ++byte) {
    auto reg = static_cast<std::uint8_t>(byte);
    for (int bit = 0; bit < 8; ++bit) {
      reg = (reg & 0x80U) != 0U ? static_cast<std::uint8_t>((reg << 1U) ^ kCrc8Polynomial)
                                : static_cast<std::uint8_t>(reg << 1U);
    }
    table.entry[byte] = reg;
  }
  return table;
}

/// The table, in read-only memory (256 bytes).
inline constexpr Crc8Table kCrc8Table = make_crc8_table();

/// Feeds `size` bytes into a running CRC register `reg` (no init, no final XOR).
/// Returns the updated register. Cost: one table look-up per byte.
constexpr std::uint8_t crc8_update(std::uint8_t reg, const std::uint8_t* bytes,
                                   std::size_t size) noexcept {
  for (std::size_t i = 0; i < size; ++i) {
    reg = kCrc8Table.entry[static_cast<std::uint8_t>(reg ^ bytes[i])];
  }
  return reg;
}

/// CRC-8/SAE-J1850 of `size` bytes: init 0xFF, final XOR 0xFF.
/// Returns the CRC. Cost: one table look-up per byte.
constexpr std::uint8_t crc8_sae_j1850(const std::uint8_t* bytes, std::size_t size) noexcept {
  return static_cast<std::uint8_t>(crc8_update(kCrc8Init, bytes, size) ^ kCrc8XorOut);
}

/// The catalogue's check input, ASCII "123456789".
inline constexpr std::uint8_t kCrc8CheckInput[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
static_assert(crc8_sae_j1850(kCrc8CheckInput, 9) == kCrc8Check,
              "CRC-8/SAE-J1850 must give its catalogue check value 0x4B over \"123456789\"");

}  // namespace hhv::can
