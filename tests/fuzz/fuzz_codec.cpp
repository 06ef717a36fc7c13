// libFuzzer target: the generated CAN codec. Decodes any 8-byte payload (any DLC) as every message
// of the DBC; where decode succeeds, encode(decode(x)) must succeed and give back x's signal bits.
//
// Input: 1 byte DLC, then 8 payload bytes (zeros past the end); every message ID is tried with
// them. Both Real = float (ECU) and Real = double (host) are checked.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_input.hpp"
#include "hhv/can/e2e.hpp"
#include "hhv/can/messages.hpp"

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

template <typename Real>
void every_message(const hhv::can::Frame& payload) {
  for (const hhv::can::MessageInfo& info : hhv::can::kMessages) {
    hhv::can::Frame x = payload;
    x.id = info.id;
    round_trip<hhv::can::PlantSync<Real>>(x);
    round_trip<hhv::can::EcuCommand<Real>>(x);
    round_trip<hhv::can::PlantWheel<Real>>(x);
    round_trip<hhv::can::PlantDemand<Real>>(x);
    round_trip<hhv::can::PlantEngine<Real>>(x);
    round_trip<hhv::can::PlantCvt<Real>>(x);
    round_trip<hhv::can::EcuStatus<Real>>(x);
    // With a good CRC the frame reaches the signal range checks.
    if (x.dlc == 8U) {
      x.data[hhv::can::kE2eCrcByte] = hhv::can::e2e::crc_of(x, info.e2e_data_id);
      round_trip<hhv::can::PlantSync<Real>>(x);
      round_trip<hhv::can::EcuCommand<Real>>(x);
      round_trip<hhv::can::PlantWheel<Real>>(x);
      round_trip<hhv::can::PlantDemand<Real>>(x);
      round_trip<hhv::can::PlantEngine<Real>>(x);
      round_trip<hhv::can::PlantCvt<Real>>(x);
      round_trip<hhv::can::EcuStatus<Real>>(x);
    }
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
  every_message<float>(payload);
  every_message<double>(payload);
  return 0;
}
