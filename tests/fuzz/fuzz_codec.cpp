// libFuzzer target: the generated CAN codec. Decodes any 8-byte payload (any DLC) as every message
// of the DBC; where decode succeeds, encode(decode(x)) must succeed and give back x's signal bits.
// Encodes fuzzed physical values with the generated codec and with the 64-bit reference encoder
// (reference_codec.hpp): same status, same bytes.
//
// Input: 1 byte DLC, then 8 payload bytes (zeros past the end); every message ID is tried with
// them. The rest of the input (zeros past the end) sets the signals of each message for the
// encode comparison: per signal one selector byte (keep the decoded/default value, raw bits as
// a float/double, a half-LSB point k + 0.5 with k from 4 bytes, one ulp either side of it, an
// integer from 4 bytes, NaN/inf). Both Real = float (ECU) and Real = double (host) are checked.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "fuzz_input.hpp"
#include "hhv/can/e2e.hpp"
#include "hhv/can/messages.hpp"
#include "reference_codec.hpp"

namespace {

using hhv_fuzz::require;

// Bits of the payload that some signal of `Msg` (or the CRC byte) occupies.
template <typename Msg>
void used_bits(std::uint8_t (&mask)[8]) {
  std::memset(mask, 0, sizeof mask);
  mask[hhv::can::kE2eCrcByte] = 0xFF;
  Msg m{};
  hhv::can::for_each_signal(m, [&mask](const hhv::can::SignalInfo& s, const auto&) {
    for (unsigned b = s.start_bit; b < static_cast<unsigned>(s.start_bit) + s.length && b < 64U; ++b) {
      mask[b / 8U] = static_cast<std::uint8_t>(mask[b / 8U] | (1U << (b % 8U)));
    }
  });
}

// decode → encode → decode → encode for one message type.
template <typename Msg>
void round_trip(const hhv::can::Frame& x) {
  Msg m{};
  const hhv::can::Status s = hhv::can::decode(x, m);
  require(static_cast<int>(s) <= 6);
  if (x.id == Msg::kId && x.dlc != 8U) require(s == hhv::can::Status::wrong_dlc);
  if (s != hhv::can::Status::ok) {
    // A refused frame leaves the message untouched.
    Msg fresh{};
    hhv::can::Frame a{}, b{};
    fresh.alive_counter = 0;
    require(hhv::can::encode(fresh, a) == hhv::can::encode(m, b));
    require(std::memcmp(a.data, b.data, 8) == 0);
    return;
  }
  require(x.id == Msg::kId && x.dlc == 8U);
  hhv::can::Frame y{};
  require(hhv::can::encode(m, y) == hhv::can::Status::ok);
  require(y.id == x.id && y.dlc == 8U);
  std::uint8_t mask[8];
  used_bits<Msg>(mask);
  bool x_unused_zero = true;
  for (unsigned i = 1; i < 8U; ++i) {
    require((x.data[i] & mask[i]) == (y.data[i] & mask[i]));  // every signal survives
    require((y.data[i] & static_cast<std::uint8_t>(~mask[i])) == 0U);  // encode writes 0 elsewhere
    if ((x.data[i] & static_cast<std::uint8_t>(~mask[i])) != 0U) x_unused_zero = false;
  }
  if (x_unused_zero) require(std::memcmp(x.data, y.data, 8) == 0);  // the CRC too
  Msg m2{};
  require(hhv::can::decode(y, m2) == hhv::can::Status::ok);
  hhv::can::Frame z{};
  require(hhv::can::encode(m2, z) == hhv::can::Status::ok);
  require(std::memcmp(y.data, z.data, 8) == 0);  // a fixed point after one trip
}

// Sets one field from the fuzz input (see the file comment).
template <typename Field>
void fuzz_field(hhv_fuzz::FuzzInput& in, const hhv::can::SignalInfo& s, Field& field) {
  const std::uint8_t selector = in.u8();
  if (selector % 8U == 0U) {
    return;  // keep
  }
  const auto word = static_cast<std::uint32_t>(in.le(4));
  if constexpr (std::is_floating_point_v<Field>) {
    const auto k = static_cast<double>(static_cast<std::int32_t>(word));
    const Field half = static_cast<Field>((k + 0.5) * s.factor + s.offset);
    switch (selector % 8U) {
      case 1: {
        if constexpr (sizeof(Field) == 4) {
          std::memcpy(&field, &word, 4);
        } else {
          const std::uint64_t bits = word | (in.le(4) << 32U);
          std::memcpy(&field, &bits, 8);
        }
        break;
      }
      case 2: field = half; break;
      case 3: field = std::nextafter(half, std::numeric_limits<Field>::infinity()); break;
      case 4: field = std::nextafter(half, -std::numeric_limits<Field>::infinity()); break;
      case 5: field = static_cast<Field>(k * s.factor + s.offset); break;  // a raw value exactly
      case 6: field = std::numeric_limits<Field>::quiet_NaN(); break;
      default: field = (word & 1U) != 0U ? std::numeric_limits<Field>::infinity()
                                         : -std::numeric_limits<Field>::infinity(); break;
    }
  } else if constexpr (std::is_same_v<Field, bool>) {
    field = (word & 1U) != 0U;
  } else if constexpr (std::is_enum_v<Field>) {
    // Only VAL_ values (the reference does not know the tables): keep unless decode gives one.
  } else {
    field = static_cast<Field>(word);  // any value of the field's type, in range or not
  }
}

// The generated encode against the 64-bit reference for one message type.
template <typename Msg>
void encode_matches_reference(const Msg& start, hhv_fuzz::FuzzInput& in) {
  Msg m = start;
  hhv::can::for_each_signal(m, [&in](const hhv::can::SignalInfo& s, auto& field) {
    fuzz_field(in, s, field);
  });
  hhv::can::Frame generated{}, reference{};
  const hhv::can::Status a = hhv::can::encode(m, generated);
  const hhv::can::Status b = hhv_test::reference_encode(m, reference);
  require(a == b);
  if (a == hhv::can::Status::ok) {
    require(generated.id == reference.id && generated.dlc == reference.dlc);
    require(std::memcmp(generated.data, reference.data, 8) == 0);
  } else {
    require(generated.dlc == 0U);  // untouched
  }
}

template <typename Real>
void every_message(const hhv::can::Frame& payload, hhv_fuzz::FuzzInput& in) {
  for (const hhv::can::MessageInfo& info : hhv::can::kMessages) {
    hhv::can::Frame x = payload;
    x.id = info.id;
    // As every message type of the DBC (all but one refuse it as wrong_id).
    const auto as_every_type = [](const hhv::can::Frame& frame) {
      for (const hhv::can::MessageInfo& type : hhv::can::kMessages) {
        hhv::can::visit_message_type<Real>(type.id, [&frame](auto msg) {
          round_trip<decltype(msg)>(frame);
        });
      }
    };
    as_every_type(x);
    // With a good CRC the frame reaches the signal range checks.
    if (x.dlc == 8U) {
      x.data[hhv::can::kE2eCrcByte] = hhv::can::e2e::crc_of(x, info.e2e_data_id);
      as_every_type(x);
    }
    // Encode from the decoded message (or the defaults) with fuzzed signals.
    hhv::can::visit_message_type<Real>(info.id, [&x, &in](auto msg) {
      static_cast<void>(hhv::can::decode(x, msg));
      encode_matches_reference(msg, in);
    });
  }
  // Unknown identifiers are refused by the dispatch.
  hhv::can::Frame u = payload;
  u.id = 0x7FF;
  require(hhv::can::message_by_id(u.id) == nullptr);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hhv_fuzz::FuzzInput in(data, size);
  hhv::can::Frame payload{};
  const std::uint8_t dlc_byte = in.u8();
  payload.dlc = (dlc_byte & 0x80U) != 0U ? dlc_byte : 8U;  // mostly 8, sometimes anything
  for (auto& b : payload.data) b = in.u8();
  hhv_fuzz::FuzzInput values = in;  // the same signal values for float and double
  every_message<float>(payload, in);
  every_message<double>(payload, values);
  return 0;
}
