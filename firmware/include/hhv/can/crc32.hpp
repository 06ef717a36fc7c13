// CRC-32/ISO-HDLC (poly 0x04C11DB7 reflected, init and xorout 0xFFFFFFFF; check 0xCBF43926), the
// checksum XCP's BUILD_CHECKSUM (type 0x09) and the UDS calibration-checksum DID report.
#pragma once
#include <cstdint>

namespace hhv::can {

/// CRC-32 register before the first byte.
inline constexpr std::uint32_t kCrc32Init = 0xFFFFFFFFU;

/// The reflected polynomial's remainders of the 16 nibbles (64 bytes of flash).
inline constexpr std::uint32_t kCrc32Nibble[16] = {
    0x00000000U, 0x1DB71064U, 0x3B6E20C8U, 0x26D930ACU, 0x76DC4190U, 0x6B6B51F4U,
    0x4DB26158U, 0x5005713CU, 0xEDB88320U, 0xF00F9344U, 0xD6D6A3E8U, 0xCB61B38CU,
    0x9B64C2B0U, 0x86D3D2D4U, 0xA00AE278U, 0xBDBDF21CU};

/// The register after one more byte `b`, a nibble at a time through kCrc32Nibble. Returns it.
/// Cost: two table steps.
constexpr std::uint32_t crc32_update(std::uint32_t crc, std::uint8_t b) noexcept {
  crc ^= b;
  crc = kCrc32Nibble[crc & 0xFU] ^ (crc >> 4);
  crc = kCrc32Nibble[crc & 0xFU] ^ (crc >> 4);
  return crc;
}

/// The CRC from the register `crc` after the last byte. Returns it. Cost: O(1).
constexpr std::uint32_t crc32_final(std::uint32_t crc) noexcept { return crc ^ 0xFFFFFFFFU; }

/// CRC-32 of `n` bytes at `p`. Returns it. Cost: two table steps per byte.
constexpr std::uint32_t crc32(const std::uint8_t* p, std::uint32_t n) noexcept {
  std::uint32_t crc = kCrc32Init;
  for (std::uint32_t i = 0; i < n; ++i) crc = crc32_update(crc, p[i]);
  return crc32_final(crc);
}

}  // namespace hhv::can
