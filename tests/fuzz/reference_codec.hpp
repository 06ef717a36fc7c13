// A reference encoder of every DBC message built only from the codec's 64-bit helpers (scale_to_raw,
// integer_to_raw, put_bits_le) and SignalInfo, for tests that the generated 32-bit codec gives the same bits.
#pragma once
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "hhv/can/bit_field.hpp"
#include "hhv/can/e2e.hpp"
#include "hhv/can/messages.hpp"
#include "hhv/can/signal_scaling.hpp"

namespace hhv_test {

/// Raw limits of a signal from its DBC description: ceil((min − offset)/factor) and
/// floor((max − offset)/factor), with a 1e-9 tolerance for the decimal factors' binary error.
/// Returns them. Cost: two divides.
inline void raw_limits(const hhv::can::SignalInfo& s, std::int64_t& raw_min,
                       std::int64_t& raw_max) noexcept {
  raw_min = static_cast<std::int64_t>(std::ceil((s.minimum - s.offset) / s.factor - 1e-9));
  raw_max = static_cast<std::int64_t>(std::floor((s.maximum - s.offset) / s.factor + 1e-9));
}

/// Encodes `msg` the way the codec did before its 32-bit path: each signal (DBC order, alive
/// counter last, the order the generated encode() checks them) through scale_to_raw or
/// integer_to_raw in std::int64_t, the first failing status returned; then every field packed
/// bit by bit with put_bits_le into a zero payload and e2e::protect. Enumerations must hold a
/// VAL_ value (the reference does not know the tables). Returns the status; `frame` is written
/// only when ok. Cost: one scaling or check and one bit-by-bit write per signal.
template <typename Msg>
hhv::can::Status reference_encode(const Msg& msg, hhv::can::Frame& frame) noexcept {
  using hhv::can::Status;
  hhv::can::Frame out{};
  out.id = Msg::kId;
  out.dlc = Msg::kDlc;
  Status status = Status::ok;
  std::uint8_t counter = 0;
  hhv::can::for_each_signal(msg, [&](const hhv::can::SignalInfo& s, const auto& field) {
    if (status != Status::ok) {
      return;
    }
    using Field = std::decay_t<decltype(field)>;
    std::int64_t raw_min = 0;
    std::int64_t raw_max = 0;
    raw_limits(s, raw_min, raw_max);
    std::int64_t raw = 0;
    if constexpr (std::is_floating_point_v<Field>) {
      status = hhv::can::scale_to_raw<Field>(field, static_cast<Field>(s.factor),
                                             static_cast<Field>(s.offset), raw_min, raw_max, raw);
    } else if constexpr (std::is_same_v<Field, bool>) {
      status = hhv::can::integer_to_raw(field ? 1 : 0, raw_min, raw_max, raw);
    } else if constexpr (std::is_enum_v<Field>) {
      status = hhv::can::integer_to_raw(
          static_cast<std::int64_t>(static_cast<std::underlying_type_t<Field>>(field)), raw_min,
          raw_max, raw);
    } else {
      status = hhv::can::integer_to_raw(static_cast<std::int64_t>(field), raw_min, raw_max, raw);
    }
    if (status != Status::ok) {
      return;
    }
    hhv::can::put_bits_le(out.data, s.start_bit, s.length, static_cast<std::uint64_t>(raw));
    if (s.start_bit == 8U && s.length == 4U) {
      counter = static_cast<std::uint8_t>(raw);  // the contract's alive counter position
    }
  });
  if (status != Status::ok) {
    return status;
  }
  static_cast<void>(hhv::can::e2e::protect(out, Msg::kDataId, counter));
  frame = out;
  return Status::ok;
}

}  // namespace hhv_test
