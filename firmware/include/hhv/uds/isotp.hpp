// ISO 15765-2 (ISO-TP) on classical CAN for the UDS server: single, first, consecutive and flow
// control frames, block size and STmin, N_As/N_Bs/N_Cr timeouts on the caller's step clock.
#pragma once
#include <cstdint>

#include "hhv/can/frame.hpp"
#include "hhv/control/grow_only.hpp"

namespace hhv::uds::isotp {

inline constexpr std::uint16_t kMaxRxMessage = 64;   ///< longest request taken; longer: FC overflow
inline constexpr std::uint16_t kMaxTxMessage = 160;  ///< longest response sent
inline constexpr std::uint8_t kPadding = 0xCC;       ///< fills every sent frame to DLC 8
inline constexpr std::uint8_t kFrameBytes = 8;       ///< classical CAN

/// Protocol control information: the high nibble of byte 0.
namespace pci {
inline constexpr std::uint8_t kSingle = 0x0;
inline constexpr std::uint8_t kFirst = 0x1;
inline constexpr std::uint8_t kConsecutive = 0x2;
inline constexpr std::uint8_t kFlowControl = 0x3;
}  // namespace pci

/// Flow status of a flow control frame.
namespace flow {
inline constexpr std::uint8_t kContinueToSend = 0x0;
inline constexpr std::uint8_t kWait = 0x1;
inline constexpr std::uint8_t kOverflow = 0x2;
}  // namespace flow

/// How a frame was addressed: to this ECU alone, or to every ECU (single frames only).
enum class Addressing : std::uint8_t { physical = 0, functional = 1 };

/// Timeouts (ISO 15765-2 Table 16; 1000 ms each by default) and what this side's flow control
/// asks of a sender. Times are on the clock the caller passes (the controller's step clock).
struct Timing {
  std::uint64_t n_as_us = 1000000;  ///< a frame of ours not taken by the bus for this long: abort
  std::uint64_t n_bs_us = 1000000;  ///< no flow control this long after FF or a block: abort
  std::uint64_t n_cr_us = 1000000;  ///< no consecutive frame this long: abort the reception
  std::uint8_t block_size = 0;      ///< BS of our flow control (0: one FC per message)
  std::uint8_t st_min_ms = 10;      ///< STmin of our flow control: one CF per 10 ms control step
};

/// Grow-only counters of the link (saturating at 2^32 − 1, never reset).
struct Counters {
  std::uint32_t rx_messages = 0;        ///< messages received whole (single or multi-frame)
  std::uint32_t rx_ignored = 0;         ///< frames ignored: malformed, unexpected, wrong addressing
  std::uint32_t rx_wrong_sn = 0;        ///< receptions aborted on a wrong sequence number
  std::uint32_t rx_overflows = 0;       ///< first frames longer than kMaxRxMessage (FC overflow)
  std::uint32_t rx_timeouts = 0;        ///< receptions aborted by N_Cr
  std::uint32_t rx_interrupted = 0;     ///< receptions replaced by a later SF or FF
  std::uint32_t rx_busy_drops = 0;      ///< messages dropped: the previous one not yet taken
  std::uint32_t tx_messages = 0;        ///< messages sent whole
  std::uint32_t tx_timeouts = 0;        ///< transmissions aborted by N_Bs or N_As
  std::uint32_t tx_aborted = 0;         ///< transmissions aborted by FC overflow or a bad FC
  std::uint32_t tx_waits = 0;           ///< FC WAIT frames taken
};

/// Where a transmission is.
enum class TxPhase : std::uint8_t {
  idle = 0,     ///< nothing to send
  sending = 1,  ///< the next SF, FF or CF goes out when STmin allows
  wait_fc = 2,  ///< FF or a block sent: waiting for flow control (N_Bs)
};

/// One ISO-TP link (one tester): reception, the message received, transmission. Plain data,
/// about 300 bytes; value-initialise it (`Link l{};`).
struct Link {
  // Reception.
  bool receiving = false;            ///< a multi-frame reception is in progress
  std::uint8_t rx[kMaxRxMessage] = {};
  std::uint16_t rx_length = 0;       ///< FF_DL of the reception
  std::uint16_t rx_received = 0;     ///< bytes so far
  std::uint8_t rx_sn = 0;            ///< sequence number the next CF must carry
  std::uint8_t rx_block_left = 0;    ///< CFs left in the block (block_size ≠ 0)
  std::uint64_t rx_deadline_us = 0;  ///< N_Cr (while no FC is pending)
  bool fc_pending = false;           ///< a flow control frame is to be sent
  std::uint8_t fc_status = flow::kContinueToSend;
  std::uint64_t fc_since_us = 0;     ///< first attempt to send it (N_Ar, as N_As)
  // The message received, until the caller takes it.
  bool message_ready = false;
  Addressing message_addressing = Addressing::physical;
  std::uint8_t message[kMaxRxMessage] = {};
  std::uint16_t message_length = 0;
  // Transmission.
  TxPhase tx_phase = TxPhase::idle;
  std::uint8_t tx[kMaxTxMessage] = {};
  std::uint16_t tx_length = 0;
  std::uint16_t tx_sent = 0;         ///< bytes sent so far
  std::uint8_t tx_sn = 0;            ///< sequence number of the next CF
  std::uint8_t tx_block_size = 0;    ///< BS of the tester's latest FC (0: no further FC)
  std::uint8_t tx_block_left = 0;    ///< CFs left before the next FC
  std::uint32_t tx_st_min_us = 0;    ///< STmin of the tester's latest FC
  std::uint64_t tx_next_cf_us = 0;   ///< the next CF not before: latest CF + STmin
  std::uint64_t tx_deadline_us = 0;  ///< N_Bs while waiting for FC
  bool tx_retrying = false;          ///< the next frame was refused by the bus once
  std::uint64_t tx_since_us = 0;     ///< first attempt to send it (N_As)
  Counters counters{};
};

/// Sends one frame; returns true if the bus took it.
using TransmitFn = bool (*)(void* user, const hhv::can::Frame& frame);

/// STmin byte → microseconds (0x00..0x7F ms, 0xF1..0xF9 100..900 µs; reserved values count as
/// 127 ms, as ISO 15765-2 asks). Returns it. Cost: O(1).
constexpr std::uint32_t st_min_us(std::uint8_t st_min) noexcept {
  if (st_min <= 0x7FU) return std::uint32_t{st_min} * 1000U;
  if (st_min >= 0xF1U && st_min <= 0xF9U) return std::uint32_t{st_min - 0xF0U} * 100U;
  return 127000U;
}

namespace detail {
/// Ends the reception in progress (and any flow control it wanted). Returns nothing. Cost: O(1).
inline void end_rx(Link& l) noexcept {
  l.receiving = false;
  l.fc_pending = false;
}
/// Hands the bytes of a whole message to the caller's slot, or drops them when the previous
/// message has not been taken. Returns true if delivered. Cost: O(length).
inline bool deliver(Link& l, const std::uint8_t* data, std::uint16_t length,
                    Addressing addressing) noexcept {
  if (l.message_ready) {
    control::count_up(l.counters.rx_busy_drops);
    return false;
  }
  for (std::uint16_t i = 0; i < length && i < kMaxRxMessage; ++i) l.message[i] = data[i];
  l.message_length = length;
  l.message_addressing = addressing;
  l.message_ready = true;
  control::count_up(l.counters.rx_messages);
  return true;
}
/// A frame of `id` with the first `n` bytes of `bytes`, padded to 8. Returns it. Cost: O(8).
inline hhv::can::Frame padded(std::uint32_t id, const std::uint8_t* bytes, std::uint8_t n) noexcept {
  hhv::can::Frame f{};
  f.id = id;
  f.dlc = kFrameBytes;
  for (std::uint8_t i = 0; i < kFrameBytes; ++i) f.data[i] = i < n ? bytes[i] : kPadding;
  return f;
}
}  // namespace detail

/// Takes one received frame (`dlc` bytes of `data`) addressed `addressing`, at `now_us`:
/// SF → a message; FF → reception (flow control CTS pending, or FC overflow when FF_DL >
/// kMaxRxMessage); CF → the next bytes if its sequence number is right (else the reception is
/// aborted); FC → the transmission goes on, waits, or is aborted. Functional addressing takes
/// single frames only. A malformed or unexpected frame is ignored and counted. Returns true if
/// a message became ready. Cost: O(7) byte copies (O(kMaxRxMessage) when one completes).
inline bool rx_frame(Link& l, const Timing& timing, const std::uint8_t* data, std::uint8_t dlc,
                     Addressing addressing, std::uint64_t now_us) noexcept {
  if (dlc == 0U || dlc > kFrameBytes) {
    control::count_up(l.counters.rx_ignored);
    return false;
  }
  const std::uint8_t type = static_cast<std::uint8_t>(data[0] >> 4);
  if (addressing == Addressing::functional && type != pci::kSingle) {
    control::count_up(l.counters.rx_ignored);  // functional: single frames only
    return false;
  }
  switch (type) {
    case pci::kSingle: {
      const std::uint8_t length = static_cast<std::uint8_t>(data[0] & 0x0FU);
      if (length == 0U || length > dlc - 1U) {  // 0: the CAN FD escape, not classical CAN
        control::count_up(l.counters.rx_ignored);
        return false;
      }
      if (addressing == Addressing::physical && l.receiving) {
        control::count_up(l.counters.rx_interrupted);
        detail::end_rx(l);
      }
      return detail::deliver(l, data + 1, length, addressing);
    }
    case pci::kFirst: {
      const std::uint16_t length =
          static_cast<std::uint16_t>(((data[0] & 0x0FU) << 8) | (dlc > 1U ? data[1] : 0U));
      if (dlc != kFrameBytes || (length != 0U && length < kFrameBytes)) {
        control::count_up(l.counters.rx_ignored);  // an FF fills its frame and needs a CF
        return false;
      }
      if (l.receiving) {
        control::count_up(l.counters.rx_interrupted);
        detail::end_rx(l);
      }
      if (length == 0U || length > kMaxRxMessage) {  // 0: a 32-bit FF_DL, > 4095 bytes
        control::count_up(l.counters.rx_overflows);
        l.fc_pending = true;
        l.fc_status = flow::kOverflow;
        l.fc_since_us = now_us;
        return false;
      }
      l.receiving = true;
      l.rx_length = length;
      for (std::uint8_t i = 0; i < 6U; ++i) l.rx[i] = data[2 + i];
      l.rx_received = 6;
      l.rx_sn = 1;
      l.rx_block_left = timing.block_size;
      l.fc_pending = true;
      l.fc_status = flow::kContinueToSend;
      l.fc_since_us = now_us;
      return false;
    }
    case pci::kConsecutive: {
      if (!l.receiving || l.fc_pending) {  // none expected (before our FC none may come)
        control::count_up(l.counters.rx_ignored);
        return false;
      }
      if ((data[0] & 0x0FU) != l.rx_sn) {
        control::count_up(l.counters.rx_wrong_sn);
        detail::end_rx(l);
        return false;
      }
      const std::uint16_t left = static_cast<std::uint16_t>(l.rx_length - l.rx_received);
      const std::uint8_t n = left < 7U ? static_cast<std::uint8_t>(left) : std::uint8_t{7};
      if (dlc < 1U + n) {
        control::count_up(l.counters.rx_ignored);  // too short for the bytes it must carry
        return false;
      }
      for (std::uint8_t i = 0; i < n; ++i) l.rx[l.rx_received + i] = data[1 + i];
      l.rx_received = static_cast<std::uint16_t>(l.rx_received + n);
      l.rx_sn = static_cast<std::uint8_t>((l.rx_sn + 1U) & 0x0FU);
      l.rx_deadline_us = now_us + timing.n_cr_us;
      if (l.rx_received >= l.rx_length) {
        detail::end_rx(l);
        return detail::deliver(l, l.rx, l.rx_length, Addressing::physical);
      }
      if (timing.block_size != 0U && --l.rx_block_left == 0U) {
        l.rx_block_left = timing.block_size;
        l.fc_pending = true;
        l.fc_status = flow::kContinueToSend;
        l.fc_since_us = now_us;
      }
      return false;
    }
    case pci::kFlowControl: {
      if (l.tx_phase != TxPhase::wait_fc || dlc < 3U) {
        control::count_up(l.counters.rx_ignored);
        return false;
      }
      const std::uint8_t status = static_cast<std::uint8_t>(data[0] & 0x0FU);
      if (status == flow::kContinueToSend) {
        l.tx_block_size = data[1];
        l.tx_block_left = data[1];
        l.tx_st_min_us = st_min_us(data[2]);
        l.tx_phase = TxPhase::sending;
        l.tx_next_cf_us = now_us;  // the first CF of a block goes at once
      } else if (status == flow::kWait) {
        control::count_up(l.counters.tx_waits);
        l.tx_deadline_us = now_us + timing.n_bs_us;
      } else {  // overflow, or a reserved status: the transmission ends
        control::count_up(l.counters.tx_aborted);
        l.tx_phase = TxPhase::idle;
      }
      return false;
    }
    default:
      control::count_up(l.counters.rx_ignored);
      return false;
  }
}

/// Starts sending `length` bytes of `message` (1..kMaxTxMessage): a single frame, or a first
/// frame followed by CFs as the tester's flow control allows. Returns false (nothing starts)
/// while a transmission is in progress or for a bad length. Cost: O(length).
inline bool start_tx(Link& l, const std::uint8_t* message, std::uint16_t length) noexcept {
  if (l.tx_phase != TxPhase::idle || length == 0U || length > kMaxTxMessage) return false;
  for (std::uint16_t i = 0; i < length; ++i) l.tx[i] = message[i];
  l.tx_length = length;
  l.tx_sent = 0;
  l.tx_sn = 1;
  l.tx_retrying = false;
  l.tx_phase = TxPhase::sending;
  return true;
}

/// True when no transmission is in progress. Cost: O(1).
constexpr bool tx_idle(const Link& l) noexcept { return l.tx_phase == TxPhase::idle; }

/// Takes the message received, if any: copies it to `out` (kMaxRxMessage bytes of room),
/// returns its length (0: none) and its addressing in `addressing`. Cost: O(length).
inline std::uint16_t take_message(Link& l, std::uint8_t* out, Addressing& addressing) noexcept {
  if (!l.message_ready) return 0;
  for (std::uint16_t i = 0; i < l.message_length; ++i) out[i] = l.message[i];
  addressing = l.message_addressing;
  l.message_ready = false;
  return l.message_length;
}

/// At `now_us`: first the timeouts (N_Cr ends a stalled reception, N_Bs a transmission without
/// flow control, N_As a frame the bus keeps refusing), then sends at most one frame on
/// `response_id`: a pending flow control first, else the transmission's next SF, FF or CF
/// once STmin has passed since the previous CF. Returns true if a frame was sent.
/// Cost: one transmit call, O(8).
inline bool poll(Link& l, const Timing& timing, std::uint32_t response_id, std::uint64_t now_us,
                 TransmitFn transmit, void* user) noexcept {
  if (l.receiving && !l.fc_pending && now_us > l.rx_deadline_us) {
    control::count_up(l.counters.rx_timeouts);
    detail::end_rx(l);
  }
  if (l.fc_pending && now_us - l.fc_since_us > timing.n_as_us) {
    control::count_up(l.counters.rx_timeouts);  // our FC never got out (N_Ar)
    detail::end_rx(l);
  }
  if (l.tx_phase == TxPhase::wait_fc && now_us > l.tx_deadline_us) {
    control::count_up(l.counters.tx_timeouts);
    l.tx_phase = TxPhase::idle;
  }
  if (l.tx_phase == TxPhase::sending && l.tx_retrying && now_us - l.tx_since_us > timing.n_as_us) {
    control::count_up(l.counters.tx_timeouts);
    l.tx_phase = TxPhase::idle;
  }
  if (transmit == nullptr) return false;
  if (l.fc_pending) {
    const std::uint8_t fc[3] = {static_cast<std::uint8_t>((pci::kFlowControl << 4) | l.fc_status),
                                timing.block_size, timing.st_min_ms};
    if (!transmit(user, detail::padded(response_id, fc, 3))) return false;
    l.fc_pending = false;
    if (l.fc_status != flow::kContinueToSend) l.receiving = false;
    l.rx_deadline_us = now_us + timing.n_cr_us;
    return true;
  }
  if (l.tx_phase != TxPhase::sending) return false;
  std::uint8_t bytes[kFrameBytes] = {};
  std::uint8_t n = 0;
  std::uint16_t payload = 0;
  const bool first = l.tx_sent == 0U;
  if (first && l.tx_length <= 7U) {
    bytes[0] = static_cast<std::uint8_t>(l.tx_length);
    payload = l.tx_length;
    for (std::uint16_t i = 0; i < payload; ++i) bytes[1 + i] = l.tx[i];
    n = static_cast<std::uint8_t>(1U + payload);
  } else if (first) {
    bytes[0] = static_cast<std::uint8_t>((pci::kFirst << 4) | ((l.tx_length >> 8) & 0x0FU));
    bytes[1] = static_cast<std::uint8_t>(l.tx_length & 0xFFU);
    payload = 6;
    for (std::uint16_t i = 0; i < payload; ++i) bytes[2 + i] = l.tx[i];
    n = 8;
  } else {
    if (now_us < l.tx_next_cf_us) return false;
    const std::uint16_t left = static_cast<std::uint16_t>(l.tx_length - l.tx_sent);
    payload = left < 7U ? left : std::uint16_t{7};
    bytes[0] = static_cast<std::uint8_t>((pci::kConsecutive << 4) | l.tx_sn);
    for (std::uint16_t i = 0; i < payload; ++i) bytes[1 + i] = l.tx[l.tx_sent + i];
    n = static_cast<std::uint8_t>(1U + payload);
  }
  if (!transmit(user, detail::padded(response_id, bytes, n))) {
    if (!l.tx_retrying) {
      l.tx_retrying = true;
      l.tx_since_us = now_us;
    }
    return false;
  }
  l.tx_retrying = false;
  l.tx_sent = static_cast<std::uint16_t>(l.tx_sent + payload);
  if (l.tx_sent >= l.tx_length) {
    control::count_up(l.counters.tx_messages);
    l.tx_phase = TxPhase::idle;
  } else if (first) {
    l.tx_phase = TxPhase::wait_fc;
    l.tx_deadline_us = now_us + timing.n_bs_us;
  } else {
    l.tx_sn = static_cast<std::uint8_t>((l.tx_sn + 1U) & 0x0FU);
    l.tx_next_cf_us = now_us + l.tx_st_min_us;
    if (l.tx_block_size != 0U && --l.tx_block_left == 0U) {
      l.tx_phase = TxPhase::wait_fc;
      l.tx_deadline_us = now_us + timing.n_bs_us;
    }
  }
  return true;
}

/// Drops everything in progress, the received message included (an ECU reset). The counters
/// stay. Returns nothing. Cost: O(1).
inline void abort_all(Link& l) noexcept {
  detail::end_rx(l);
  l.message_ready = false;
  l.tx_phase = TxPhase::idle;
  l.tx_retrying = false;
}

}  // namespace hhv::uds::isotp
