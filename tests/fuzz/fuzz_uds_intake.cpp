// libFuzzer target: the UDS server's intake (hhv/uds/): any frames on the request IDs (any DLC,
// any bytes, ISO-TP and UDS alike) between control steps, against a Controller<float>.
//
// Input script (FuzzInput reads zeros past the end), one record after another:
//   op byte: bit 0 = 1 → a control step (+ next byte × 1 ms), the DTC tests, the endpoint's
//            end_step (a reset when it asks); else a frame: bit 1 → functional ID (else
//            physical), bit 2 → byte 0 is a valid PCI for a served request (the next byte picks
//            SF/FF/CF/FC), bit 3 → byte 1 is a served service ID (next byte picks it);
//            then a DLC byte (0..15) and 8 data bytes.
// Properties: every frame sent is the controller's or a UDS_PHYS_RSP of DLC 8; at most one UDS
// frame per step; a single-frame response's first byte is a positive SID or 0x7F; the DTC
// memory keeps its magic words and every status within the supported bits; the controller's
// command stays finite in [0, 1]; the counters only grow.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "fuzz_input.hpp"
#include "hhv/can/messages.hpp"
#include "hhv/control/controller.hpp"
#include "hhv/uds/can_endpoint.hpp"
#include "hhv/uds/controller_diag.hpp"

using hhv_fuzz::require;

namespace {

constexpr std::uint8_t kServices[] = {0x10, 0x11, 0x14, 0x19, 0x22, 0x3E, 0x85, 0x27, 0x7F, 0x00};
constexpr std::uint8_t kPci[] = {0x00, 0x10, 0x20, 0x30};

struct Sink {
  std::uint32_t uds_frames = 0;  ///< UDS_PHYS_RSP frames since the last step
  bool bad_frame = false;
};

bool capture(void* user, const hhv::can::Frame& f) {
  auto* sink = static_cast<Sink*>(user);
  namespace ids = hhv::can::ids;
  if (f.id == hhv::can::uds_ids::kUdsPhysRsp) {
    if (f.dlc != 8U) sink->bad_frame = true;
    ++sink->uds_frames;
    if ((f.data[0] >> 4) == 0U && (f.data[0] & 0x0FU) != 0U) {
      const std::uint8_t first = f.data[1];
      if (first != 0x7FU && first < 0x40U) sink->bad_frame = true;
    }
  } else if (f.id != ids::kEcuCommand && f.id != ids::kEcuStatus && f.id != ids::kEcuEnergy) {
    sink->bad_frame = true;
  }
  return true;
}

bool grew(const hhv::uds::ServerCounters& a, const hhv::uds::ServerCounters& b) {
  return b.requests >= a.requests && b.functional_requests >= a.functional_requests &&
         b.positive_responses >= a.positive_responses &&
         b.negative_responses >= a.negative_responses && b.suppressed >= a.suppressed &&
         b.resets >= a.resets && b.session_timeouts >= a.session_timeouts;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hhv_fuzz::FuzzInput in(data, size);
  Sink sink;
  auto ctl = std::make_unique<hhv::control::Controller<float>>(
      hhv::control::ControllerCalibration<float>{}, hhv::control::PlatformHooks{&sink, &capture});
  auto endpoint = std::make_unique<hhv::uds::Endpoint>();
  auto memory = std::make_unique<hhv::uds::DtcMemory>();
  const hhv::uds::CanIds ids = hhv::uds::dbc_ids();
  std::uint64_t now_us = 0;
  hhv::uds::ServerCounters before{};
  while (in.more()) {
    const std::uint8_t op = in.u8();
    if ((op & 1U) != 0U) {
      now_us += 1000U * (1U + in.u8());
      ctl->step(now_us);
      const float c = ctl->outputs().motor_displacement_command;
      require(std::isfinite(c) && c >= 0.0F && c <= 1.0F);
      hhv::uds::record(*endpoint, *memory, hhv::uds::sample_of(*ctl));
      sink.uds_frames = 0;
      const hhv::uds::StepOutcome outcome =
          hhv::uds::end_step(*endpoint, ids, *memory, hhv::uds::ecu_data_of(*ctl), now_us,
                             &capture, &sink);
      require(sink.uds_frames <= hhv::uds::kFramesPerStep);
      if (outcome == hhv::uds::StepOutcome::reset) {
        ctl->restart();
        hhv::uds::reset_ecu(*endpoint, *memory);
      }
      require(memory->magic == hhv::uds::kMemoryMagic && memory->magic_end == ~hhv::uds::kMemoryMagic);
      for (const auto& r : memory->records) {
        require((r.status & ~hhv::uds::status::kAvailabilityMask) == 0U);
      }
      require(grew(before, endpoint->server.counters));
      before = endpoint->server.counters;
      require(!sink.bad_frame);
      continue;
    }
    hhv::can::Frame f{};
    f.id = (op & 2U) != 0U ? ids.functional : ids.physical;
    const std::uint8_t pick_pci = (op & 4U) != 0U ? in.u8() : 0U;
    const std::uint8_t pick_sid = (op & 8U) != 0U ? in.u8() : 0U;
    f.dlc = static_cast<std::uint8_t>(in.u8() & 0x0FU);
    for (std::uint8_t& b : f.data) b = in.u8();
    if ((op & 4U) != 0U) {
      f.data[0] = static_cast<std::uint8_t>(kPci[pick_pci % sizeof kPci] | (f.data[0] & 0x0FU));
    }
    if ((op & 8U) != 0U) f.data[1] = kServices[pick_sid % sizeof kServices];
    if (f.dlc > 8U) f.dlc = 8U;  // a classical frame; longer DLC codes mean 8 bytes
    hhv::uds::receive(*endpoint, ids, f);
  }
  return 0;
}
