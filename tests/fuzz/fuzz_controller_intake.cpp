// libFuzzer target: the controller's frame intake. Any sequence of frames (any ID, DLC, payload,
// with or without a good E2E CRC/counter) and step times must leave a finite command in [0, 1].
//
// Input script, one record after another (FuzzInput reads zeros past the end):
//   op byte: bit 0 = 1 → step(); else a frame.
//     step:  bit 1 = 1 → now_us = next 8 bytes (absolute, may go backwards);
//            else now_us += next 2 bytes × (bit 2 ? 1000 : 1) µs.
//     frame: id selector byte (0–6: the DBC's messages; 7: next 2 bytes & 0x7FF; 8: next 4 bytes,
//            any 32-bit value), DLC byte (any 0–255), 8 payload bytes;
//            bit 1 = 1 → write the next alive counter of that stream, bit 2 = 1 → write a good
//            E2E CRC (both only if DLC is 8, as a well-behaved sender would).
// Both the float (ECU) and the double (host) controllers run the same script; an odd input length
// selects Algorithm::thesis, an even one Algorithm::optimal.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_input.hpp"
#include "hhv/can/e2e.hpp"
#include "hhv/can/messages.hpp"
#include "hhv/control/controller.hpp"

namespace {

using hhv_fuzz::require;

// Counts what the controller transmits; always accepts.
struct TransmitLog {
  std::uint32_t frames = 0;
};

bool transmit(void* user, const hhv::can::Frame&) {
  ++static_cast<TransmitLog*>(user)->frames;
  return true;
}

// Every counter of `now` is ≥ the same counter of `before` (grow-only).
bool grew_only(const hhv::control::Counters& before, const hhv::control::Counters& now) {
  for (std::uint8_t i = 0; i < hhv::control::kInputCount; ++i) {
    const auto& b = before.input[i];
    const auto& n = now.input[i];
    if (n.accepted_frames < b.accepted_frames || n.timeouts < b.timeouts ||
        n.crc_errors < b.crc_errors || n.counter_errors < b.counter_errors ||
        n.dlc_errors < b.dlc_errors || n.range_errors < b.range_errors) {
      return false;
    }
  }
  return now.unknown_id_frames >= before.unknown_id_frames &&
         now.ignored_frames >= before.ignored_frames && now.steps >= before.steps &&
         now.steps_without_sync >= before.steps_without_sync &&
         now.degraded_entries >= before.degraded_entries && now.recoveries >= before.recoveries &&
         now.nonfinite_rejections >= before.nonfinite_rejections &&
         now.encode_failures >= before.encode_failures &&
         now.transmit_failures >= before.transmit_failures;
}

// The properties every step must keep.
template <typename Real>
void check_after_step(const hhv::control::Controller<Real>& c,
                      const hhv::control::Counters& before) {
  const auto& out = c.outputs();
  const Real cmd = out.motor_displacement_command;
  require(std::isfinite(cmd) && cmd >= Real(0) && cmd <= Real(1));
  require(std::isfinite(out.predicted_overall_efficiency) &&
          std::isfinite(out.predicted_conventional_efficiency));
  require(static_cast<int>(out.state) <= 3 && static_cast<int>(out.inactive_reason) <= 6);
  require(out.command_valid == (out.state != hhv::control::State::init));
  // What went on the bus decodes with the codec and says the same.
  hhv::can::EcuCommand<Real> sent{};
  require(hhv::can::decode(c.last_command_frame(), sent) == hhv::can::Status::ok);
  require(std::isfinite(sent.cmd_motor_displacement) && sent.cmd_motor_displacement >= Real(0) &&
          sent.cmd_motor_displacement <= Real(1));
  require(sent.cmd_valid == out.command_valid);
  hhv::can::EcuStatus<Real> status{};
  require(hhv::can::decode(c.last_status_frame(), status) == hhv::can::Status::ok);
  require(static_cast<int>(status.ecu_state) == static_cast<int>(out.state));
  require(c.counters().encode_failures == 0U);
  require(grew_only(before, c.counters()));
}

// One controller under test with its own copy of the script's sender state.
template <typename Real>
hhv::control::ControllerCalibration<Real> calibration(hhv::control::Algorithm algorithm) {
  hhv::control::ControllerCalibration<Real> cal{};
  cal.algorithm = algorithm;
  return cal;
}

template <typename Real>
struct Lane {
  explicit Lane(hhv::control::Algorithm algorithm)
      : controller(calibration<Real>(algorithm), hhv::control::PlatformHooks{&log, &transmit}) {}
  TransmitLog log{};
  hhv::control::Controller<Real> controller;
};

std::uint16_t data_id_of(std::uint32_t id) {
  const hhv::can::MessageInfo* m = hhv::can::message_by_id(id);
  return m != nullptr ? m->e2e_data_id : 0U;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hhv_fuzz::FuzzInput in(data, size);
  // An input of odd length runs the thesis' Appendix C choice (fzero), even length the optimiser.
  const auto algorithm =
      (size % 2U) != 0U ? hhv::control::Algorithm::thesis : hhv::control::Algorithm::optimal;
  Lane<float> f32(algorithm);
  Lane<double> f64(algorithm);
  require(f32.controller.status() == hhv::control::ControllerStatus::ok);
  require(f64.controller.status() == hhv::control::ControllerStatus::ok);
  std::uint8_t next_counter[hhv::can::kMessageCount] = {};
  std::uint64_t now_us = 0;
  // Bounded: each record consumes at least one byte, and libFuzzer bounds the input length.
  while (in.more()) {
    const std::uint8_t op = in.u8();
    if ((op & 1U) != 0U) {
      if ((op & 2U) != 0U) {
        now_us = in.le(8);
      } else {
        const std::uint64_t dt = in.le(2) * (((op & 4U) != 0U) ? 1000U : 1U);
        now_us = (now_us > UINT64_MAX - dt) ? UINT64_MAX : now_us + dt;
      }
      const hhv::control::Counters before32 = f32.controller.counters();
      const hhv::control::Counters before64 = f64.controller.counters();
      f32.controller.step(now_us);
      f64.controller.step(now_us);
      check_after_step(f32.controller, before32);
      check_after_step(f64.controller, before64);
      continue;
    }
    hhv::can::Frame frame{};
    const std::uint8_t selector = in.u8();
    std::size_t message = hhv::can::kMessageCount;
    if (selector % 9U < hhv::can::kMessageCount) {
      message = selector % 9U;
      frame.id = hhv::can::kMessages[message].id;
    } else if (selector % 9U == 7U) {
      frame.id = static_cast<std::uint32_t>(in.le(2) & 0x7FFU);
    } else {
      frame.id = static_cast<std::uint32_t>(in.le(4));
    }
    frame.dlc = in.u8();
    for (auto& b : frame.data) b = in.u8();
    if (frame.dlc == hhv::can::kE2eDlc && message < hhv::can::kMessageCount) {
      if ((op & 2U) != 0U) {
        frame.data[hhv::can::kE2eCounterByte] = static_cast<std::uint8_t>(
            (frame.data[hhv::can::kE2eCounterByte] & 0xF0U) | next_counter[message]);
        next_counter[message] = hhv::can::e2e::next_counter(next_counter[message]);
      }
      if ((op & 4U) != 0U) {
        frame.data[hhv::can::kE2eCrcByte] = hhv::can::e2e::crc_of(frame, data_id_of(frame.id));
      }
    }
    const hhv::control::Counters before32 = f32.controller.counters();
    const hhv::control::Counters before64 = f64.controller.counters();
    const auto r32 = f32.controller.on_frame(frame, now_us);
    const auto r64 = f64.controller.on_frame(frame, now_us);
    require(static_cast<int>(r32) <= 7 && static_cast<int>(r64) <= 7);
    require(grew_only(before32, f32.controller.counters()));
    require(grew_only(before64, f64.controller.counters()));
    // Intake alone never transmits; only step() does.
    require(f32.log.frames == 2U * f32.controller.counters().steps);
  }
  return 0;
}
