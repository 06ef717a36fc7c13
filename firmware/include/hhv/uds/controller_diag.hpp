// What the UDS server reads of one controller: the DTC tests' sample of a step (fault bits,
// validity, state, the freeze frame's inputs) and the live values its identifiers answer.
#pragma once
#include <cstdint>

#include "hhv/can/crc32.hpp"
#include "hhv/control/controller.hpp"
#include "hhv/uds/dtc.hpp"
#include "hhv/uds/server.hpp"
#include "hhv/xcp/ecu_objects.hpp"

namespace hhv::uds {

/// CRC-32/ISO-HDLC of `n` bytes at `p` (can/crc32.hpp, the XCP BUILD_CHECKSUM's type 0x09).
using hhv::can::crc32;

/// The calibration checksum DID 0xFD00 answers: CRC-32 of the XCP tuning page of `cal` (48
/// bytes, float and uint32 fields without padding: the same on the image and the host).
/// Returns it. Cost: 12 conversions and 96 table steps.
template <typename Real>
std::uint32_t calibration_checksum(const control::ControllerCalibration<Real>& cal) noexcept {
  const xcp::TuningPage page = xcp::page_of(cal);
  return crc32(reinterpret_cast<const std::uint8_t*>(&page), sizeof page);
}

/// The DTC tests' view of the latest step of `ctl`: its fault bits and validity per input, the
/// inputs it expects (PLANT_ACCUM in the accumulator mode only), the enable condition (a valid
/// PLANT_SYNC since reset), its state and the freeze frame's values. Returns it. Cost: O(20).
template <typename Real>
StepSample sample_of(const control::Controller<Real>& ctl) noexcept {
  StepSample s{};
  const control::Inputs<Real>& in = ctl.inputs();
  const control::Outputs<Real>& out = ctl.outputs();
  for (std::uint8_t i = 0; i < control::kInputCount; ++i) {
    s.faults[i] = in.validity[i].faults;
    s.valid[i] = in.validity[i].valid;
  }
  s.inputs_expected =
      ctl.calibration().accumulator.enabled ? control::kInputCount : control::kCoreInputCount;
  s.monitoring = in.validity[control::index_of(control::InputId::sync)].received;
  s.state = out.state;
  FreezeFrame& f = s.snapshot;
  f.sync_step = in.sync_step;
  f.state = static_cast<std::uint8_t>(out.state);
  f.gear = in.gear;
  f.wheel_speed_rad_s = static_cast<float>(in.wheel_speed_rad_s);
  f.vehicle_speed_m_s = static_cast<float>(in.vehicle_speed_m_s);
  f.wheel_torque_demand_Nm = static_cast<float>(in.wheel_torque_demand_Nm);
  f.engine_speed_rad_s = static_cast<float>(in.engine_speed_rad_s);
  f.cvt_pressure_bar = static_cast<float>(in.cvt_pressure_Pa * Real(1e-5));
  f.accum_soc = static_cast<float>(in.accum_soc);
  f.motor_displacement_command = static_cast<float>(out.motor_displacement_command);
  return s;
}

/// The live values of `ctl` for the data identifiers. Returns them. Cost: O(10) and one
/// calibration_checksum().
template <typename Real>
EcuData ecu_data_of(const control::Controller<Real>& ctl) noexcept {
  EcuData e{};
  const control::Outputs<Real>& out = ctl.outputs();
  e.command = static_cast<float>(out.motor_displacement_command);
  e.command_valid = out.command_valid;
  e.state = static_cast<std::uint8_t>(out.state);
  e.inactive_reason = static_cast<std::uint8_t>(out.inactive_reason);
  e.accum_soc = static_cast<float>(ctl.inputs().accum_soc);
  e.sync_step = ctl.last_sync_step();
  e.steps = ctl.counters().steps;
  e.calibration_checksum = calibration_checksum(ctl.calibration());
  return e;
}

}  // namespace hhv::uds
