// A classical CAN frame as a plain struct: the only CAN type the controller adapter sees.
// No heap, no OS: the same struct travels through the firmware, the host buses and the tests.
#pragma once
#include <cstdint>

namespace hhv::can {

/// One classical CAN 2.0 frame with an 11-bit standard identifier.
/// `dlc` is the data length code (0..8); bytes past `dlc` are unspecified.
struct Frame {
  std::uint32_t id = 0;       ///< 11-bit standard identifier (0..0x7FF)
  std::uint8_t dlc = 0;       ///< payload length in bytes (0..8)
  std::uint8_t data[8] = {};  ///< payload, byte 0 first on the wire
};

}  // namespace hhv::can
