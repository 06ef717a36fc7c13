// The result of encoding or decoding one frame of the HIL bus: a plain enum, no exceptions.
// Shared by the generated codec (messages.hpp) and everyone who calls it.
#pragma once
#include <cstdint>

namespace hhv::can {

/// Outcome of encode() / decode() of a message. Anything but `ok` leaves the output untouched.
enum class Status : std::uint8_t {
  ok = 0,            ///< the frame / the message was written
  wrong_id = 1,      ///< decode: the frame's identifier is not this message's
  wrong_dlc = 2,     ///< decode: the frame's DLC is not the message's length (8)
  out_of_range = 3,  ///< a value outside the DBC's [min, max] (or an undefined enum value)
  not_finite = 4,    ///< encode: a NaN or an infinity in a physical value
  crc_mismatch = 5,  ///< decode: the E2E CRC in byte 0 does not match the payload
  unknown_id = 6,    ///< dispatch: no message of the DBC has this identifier
};

/// Name of a status, for logs and error lines. Returns a static string. Cost: one switch.
constexpr const char* to_string(Status status) noexcept {
  switch (status) {
    case Status::ok: return "ok";
    case Status::wrong_id: return "wrong_id";
    case Status::wrong_dlc: return "wrong_dlc";
    case Status::out_of_range: return "out_of_range";
    case Status::not_finite: return "not_finite";
    case Status::crc_mismatch: return "crc_mismatch";
    case Status::unknown_id: return "unknown_id";
  }
  return "invalid_status";
}

}  // namespace hhv::can
