// The controller's outputs as the DBC's messages: pure functions from the core's Outputs to
// ECU_COMMAND, ECU_ENERGY and ECU_STATUS (alive counter and E2E are the encoder's business).
#pragma once
#include <cstdint>

#include "hhv/can/messages.hpp"
#include "hhv/control/command_shaper.hpp"
#include "hhv/control/signals.hpp"

namespace hhv::control {

/// The five fault flags of input `id` in `faults`, in the references. Returns nothing.
/// Cost: five bit tests.
inline void fault_flags(const InputFaults& faults, InputId id, bool& timeout, bool& crc,
                        bool& counter, bool& dlc, bool& range) noexcept {
  timeout = faults.has(id, fault::kTimeout);
  crc = faults.has(id, fault::kCrc);
  counter = faults.has(id, fault::kCounter);
  dlc = faults.has(id, fault::kDlc);
  range = faults.has(id, fault::kRange);
}

/// ECU_COMMAND for `out`, echoing the low 16 bits of `sync_step`. Returns the message (alive
/// counter 0). Cost: four copies.
template <typename Real>
hhv::can::EcuCommand<Real> command_message(const Outputs<Real>& out,
                                           std::uint32_t sync_step) noexcept {
  hhv::can::EcuCommand<Real> m{};
  m.cmd_valid = out.command_valid;
  m.cmd_motor_displacement = out.motor_displacement_command;
  m.cmd_step_echo = static_cast<std::uint16_t>(sync_step & 0xFFFFU);
  m.cmd_engine_stop = out.energy.engine_stop;
  return m;
}

/// ECU_ENERGY for `out`: the energy decision and PLANT_ACCUM's fault flags, the factor and
/// the equivalent fuel rate clamped to the signals' [0, 60]. Returns the message (alive counter
/// 0). Cost: five bit tests and two clamps.
template <typename Real>
hhv::can::EcuEnergy<Real> energy_message(const Outputs<Real>& out) noexcept {
  hhv::can::EcuEnergy<Real> m{};
  const EnergyDecision<Real>& e = out.energy;
  m.energy_mode = e.mode;
  fault_flags(out.faults, InputId::accum, m.flt_accum_timeout, m.flt_accum_crc,
              m.flt_accum_counter, m.flt_accum_dlc, m.flt_accum_range);
  m.equivalence_factor = clamp_finite(e.equivalence_factor, Real(0), Real(60));
  m.equivalent_fuel_rate_g_s = clamp_finite(e.equivalent_fuel_g_s, Real(0), Real(60));
  return m;
}

/// ECU_STATUS for `out` (1:1): state, the fault flags of the five core inputs, the inactive
/// reason and the predicted efficiencies in percent clamped to [0, 100]. Returns the message
/// (alive counter 0). Cost: 25 bit tests and two clamps.
template <typename Real>
hhv::can::EcuStatus<Real> status_message(const Outputs<Real>& out) noexcept {
  hhv::can::EcuStatus<Real> m{};
  const InputFaults& f = out.faults;
  m.ecu_state = out.state;
  fault_flags(f, InputId::sync, m.flt_sync_timeout, m.flt_sync_crc, m.flt_sync_counter,
              m.flt_sync_dlc, m.flt_sync_range);
  fault_flags(f, InputId::wheel, m.flt_wheel_timeout, m.flt_wheel_crc, m.flt_wheel_counter,
              m.flt_wheel_dlc, m.flt_wheel_range);
  fault_flags(f, InputId::demand, m.flt_demand_timeout, m.flt_demand_crc, m.flt_demand_counter,
              m.flt_demand_dlc, m.flt_demand_range);
  fault_flags(f, InputId::engine, m.flt_engine_timeout, m.flt_engine_crc, m.flt_engine_counter,
              m.flt_engine_dlc, m.flt_engine_range);
  fault_flags(f, InputId::cvt, m.flt_cvt_timeout, m.flt_cvt_crc, m.flt_cvt_counter,
              m.flt_cvt_dlc, m.flt_cvt_range);
  m.inactive_reason = out.inactive_reason;
  m.pred_eff_overall_pct =
      clamp_finite(out.predicted_overall_efficiency * Real(100), Real(0), Real(100));
  m.pred_eff_conventional_pct =
      clamp_finite(out.predicted_conventional_efficiency * Real(100), Real(0), Real(100));
  return m;
}

}  // namespace hhv::control
