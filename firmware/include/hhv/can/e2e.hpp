// End-to-end protection of HIL-bus frames in the style of AUTOSAR E2E profile 1: a 4-bit alive
// counter and a CRC-8/SAE-J1850 over a per-message data ID and the payload. See docs/can-contract.md.
#pragma once
#include <cstdint>

#include "hhv/can/crc8.hpp"
#include "hhv/can/frame.hpp"

namespace hhv::can {

/// Every protected frame is 8 bytes long.
inline constexpr std::uint8_t kE2eDlc = 8;
/// Byte holding the CRC.
inline constexpr unsigned kE2eCrcByte = 0;
/// Byte whose low nibble holds the alive counter (the high nibble belongs to the message).
inline constexpr unsigned kE2eCounterByte = 1;
/// Mask of the alive counter in its byte.
inline constexpr std::uint8_t kE2eCounterMask = 0x0F;
/// The counter counts 0, 1, ..., 15, 0, ...
inline constexpr std::uint8_t kE2eCounterModulo = 16;

/// Outcome of e2e::protect() and e2e::check().
enum class E2eStatus : std::uint8_t {
  ok = 0,            ///< check: CRC good, counter = previous + 1 (mod 16); protect: written
  initial = 1,       ///< check: CRC good, first frame since reset (no counter to compare with)
  repeated = 2,      ///< check: CRC good, counter equals the previous one (stale frame)
  skipped = 3,       ///< check: CRC good, counter jumped; E2eCheck::lost_frames tells how far
  crc_mismatch = 4,  ///< check: the CRC in byte 0 does not match; the frame must be dropped
  wrong_dlc = 5,     ///< protect / check: the frame's DLC is not 8
  bad_counter = 6,   ///< protect: the counter argument is > 15
};

/// Name of an E2E status. Returns a static string. Cost: one switch.
constexpr const char* to_string(E2eStatus status) noexcept {
  switch (status) {
    case E2eStatus::ok: return "ok";
    case E2eStatus::initial: return "initial";
    case E2eStatus::repeated: return "repeated";
    case E2eStatus::skipped: return "skipped";
    case E2eStatus::crc_mismatch: return "crc_mismatch";
    case E2eStatus::wrong_dlc: return "wrong_dlc";
    case E2eStatus::bad_counter: return "bad_counter";
  }
  return "invalid_status";
}

/// What a receiver remembers of one message stream, plus fault counters that only grow
/// (they saturate at 2^32 - 1). Zero-initialise one per received message; no heap.
struct E2eReceiverState {
  bool has_counter = false;         ///< false until the first good frame (and after e2e::reset)
  std::uint8_t last_counter = 0;    ///< alive counter of the last accepted frame (0..15)
  std::uint32_t accepted_frames = 0;   ///< frames with a good CRC and DLC (any counter)
  std::uint32_t crc_errors = 0;        ///< frames dropped for a CRC mismatch
  std::uint32_t dlc_errors = 0;        ///< frames dropped for a DLC other than 8
  std::uint32_t repeated_frames = 0;   ///< good frames whose counter did not advance
  std::uint32_t skip_events = 0;       ///< good frames whose counter jumped by 2..15
  std::uint32_t lost_frames = 0;       ///< sum of the frames missing across all jumps
};

/// Result of e2e::check(): the status and, for `skipped`, how many frames were lost (1..14).
struct E2eCheck {
  E2eStatus status = E2eStatus::ok;
  std::uint8_t lost_frames = 0;
};

namespace e2e {

/// Next alive counter after `counter`: (counter + 1) mod 16. Returns it. Cost: O(1).
constexpr std::uint8_t next_counter(std::uint8_t counter) noexcept {
  return static_cast<std::uint8_t>((counter + 1U) & kE2eCounterMask);
}

/// The E2E CRC of a frame: CRC-8/SAE-J1850 over data_id low byte, data_id high byte, then
/// payload bytes 1..7 (byte 0, the CRC itself, is skipped). Ignores the DLC (callers check it).
/// Returns the CRC. Cost: 9 table look-ups.
constexpr std::uint8_t crc_of(const Frame& frame, std::uint16_t data_id) noexcept {
  const std::uint8_t id_bytes[2] = {static_cast<std::uint8_t>(data_id & 0xFFU),
                                    static_cast<std::uint8_t>(data_id >> 8U)};
  std::uint8_t reg = crc8_update(kCrc8Init, id_bytes, 2);
  reg = crc8_update(reg, &frame.data[1], 7);
  return static_cast<std::uint8_t>(reg ^ kCrc8XorOut);
}

/// Sender side: writes `counter` into the low nibble of byte 1 (the high nibble is kept) and
/// then the CRC into byte 0. Returns wrong_dlc if frame.dlc != 8, bad_counter if counter > 15
/// (the frame is then untouched), else ok. Cost: 9 table look-ups.
constexpr E2eStatus protect(Frame& frame, std::uint16_t data_id, std::uint8_t counter) noexcept {
  if (frame.dlc != kE2eDlc) {
    return E2eStatus::wrong_dlc;
  }
  if (counter > kE2eCounterMask) {
    return E2eStatus::bad_counter;
  }
  frame.data[kE2eCounterByte] = static_cast<std::uint8_t>(
      (frame.data[kE2eCounterByte] & static_cast<std::uint8_t>(~kE2eCounterMask)) | counter);
  frame.data[kE2eCrcByte] = crc_of(frame, data_id);
  return E2eStatus::ok;
}

/// The alive counter carried by a frame (low nibble of byte 1). Returns it. Cost: O(1).
constexpr std::uint8_t counter_of(const Frame& frame) noexcept {
  return static_cast<std::uint8_t>(frame.data[kE2eCounterByte] & kE2eCounterMask);
}

/// Adds one to a fault counter that saturates instead of wrapping. Cost: O(1).
constexpr void count_up(std::uint32_t& counter, std::uint32_t amount = 1) noexcept {
  counter = (counter > 0xFFFFFFFFU - amount) ? 0xFFFFFFFFU : counter + amount;
}

/// Receiver side: checks DLC, CRC and counter sequence of one received frame of a stream.
/// Frames with a bad DLC or CRC leave the sequence state alone; every other frame becomes the
/// fresh reference (so a stream resynchronises after a jump). A jump of 15 frames or more wraps
/// and cannot be told from a smaller one; detect those with a timeout.
/// Returns {ok | initial | repeated | skipped(lost 1..14) | crc_mismatch | wrong_dlc, lost}.
/// Cost: 9 table look-ups.
constexpr E2eCheck check(const Frame& frame, std::uint16_t data_id,
                         E2eReceiverState& state) noexcept {
  if (frame.dlc != kE2eDlc) {
    count_up(state.dlc_errors);
    return {E2eStatus::wrong_dlc, 0};
  }
  if (frame.data[kE2eCrcByte] != crc_of(frame, data_id)) {
    count_up(state.crc_errors);
    return {E2eStatus::crc_mismatch, 0};
  }
  count_up(state.accepted_frames);
  const std::uint8_t counter = counter_of(frame);
  if (!state.has_counter) {
    state.has_counter = true;
    state.last_counter = counter;
    return {E2eStatus::initial, 0};
  }
  const auto delta =
      static_cast<std::uint8_t>((counter + kE2eCounterModulo - state.last_counter) & kE2eCounterMask);
  state.last_counter = counter;
  if (delta == 0U) {
    count_up(state.repeated_frames);
    return {E2eStatus::repeated, 0};
  }
  if (delta == 1U) {
    return {E2eStatus::ok, 0};
  }
  const auto lost = static_cast<std::uint8_t>(delta - 1U);
  count_up(state.skip_events);
  count_up(state.lost_frames, lost);
  return {E2eStatus::skipped, lost};
}

/// Forgets the last counter (e.g. after a timeout) so the next good frame is `initial`.
/// The fault counters keep their values. Cost: O(1).
constexpr void reset(E2eReceiverState& state) noexcept {
  state.has_counter = false;
  state.last_counter = 0;
}

}  // namespace e2e
}  // namespace hhv::can
