// The controller's pure core, without CAN types: one fixed step from Inputs to Outputs in stages —
// plausibility, supervisor → energy management → optimiser → shaper, each a function of its own.
#pragma once
#include <cstdint>

#include "hhv/control/calibration.hpp"
#include "hhv/control/command_shaper.hpp"
#include "hhv/control/energy_management.hpp"
#include "hhv/control/generated/alpha_map.hpp"
#include "hhv/control/grow_only.hpp"
#include "hhv/control/map_chooser.hpp"
#include "hhv/control/signals.hpp"
#include "hhv/control/supervisor.hpp"
#include "hhv/model/model.hpp"

namespace hhv::control {

/// Physical ranges the core accepts for each input value (the DBC's [min, max], in SI units);
/// a value outside, NaN or infinite is a range fault of its input.
template <typename Real>
struct PlausibleRanges {
  Real wheel_speed_rad_s[2] = {Real(-20), Real(200)};           ///< RearWheelSpeed
  Real vehicle_speed_m_s[2] = {Real(-5), Real(60)};             ///< VehicleSpeed
  Real wheel_torque_demand_Nm[2] = {Real(-4000), Real(4000)};   ///< WheelTorqueDemand
  Real vehicle_accel_demand_m_s2[2] = {Real(-10), Real(10)};    ///< VehicleAccelDemand
  Real engine_speed_rad_s[2] = {Real(0), Real(8000.0 * 3.14159265358979323846 / 30.0)};  ///< 8000 rpm
  Real engine_torque_Nm[2] = {Real(-200), Real(600)};           ///< EngineTorque
  Real fuel_rate_g_s[2] = {Real(0), Real(20)};                  ///< FuelRate
  Real displacement[2] = {Real(-1), Real(1)};                   ///< MotorSwashRatio, PumpSwashRatio
  Real cvt_pressure_Pa[2] = {Real(0), Real(500e5)};             ///< CvtPressure (500 bar)
  std::uint8_t max_gear = 5;                                    ///< EngineGear
};

/// The core's memory between steps. Zero-initialise one per controller; no heap.
template <typename Real>
struct CoreState {
  SupervisorState supervisor{};  ///< stage 1: state machine, recovery runs
  EnergyMemory energy{};         ///< stage 2 (accumulator mode): engine stop/start dwell
  ShaperState<Real> shaper{};    ///< stage 4: hysteresis latch and rate-limited command
  std::uint32_t steps = 0;       ///< grow-only: steps run
  std::uint32_t implausible_values[kInputCount] = {};  ///< grow-only: steps with a range fault
                                                        ///< the core found (NaN, inf, out of range)
};

namespace detail {

/// True if lo ≤ x ≤ hi (false for NaN). Cost: O(1).
template <typename Real>
constexpr bool within(Real x, const Real (&range)[2]) noexcept {
  return x >= range[0] && x <= range[1];
}

}  // namespace detail

/// Range-checks the values of every received input; returns the fault::kRange bits to add, per
/// input. Cost: 11 range checks (two comparisons each).
template <typename Real>
InputFaults implausible_inputs(const Inputs<Real>& in) noexcept {
  const PlausibleRanges<Real> r{};
  InputFaults f{};
  auto mark = [&f](InputId id, bool ok) {
    if (!ok) f.mask[index_of(id)] = static_cast<std::uint8_t>(f.mask[index_of(id)] | fault::kRange);
  };
  mark(InputId::wheel, detail::within(in.wheel_speed_rad_s, r.wheel_speed_rad_s) &&
                           detail::within(in.vehicle_speed_m_s, r.vehicle_speed_m_s));
  mark(InputId::demand, detail::within(in.wheel_torque_demand_Nm, r.wheel_torque_demand_Nm) &&
                            detail::within(in.vehicle_accel_demand_m_s2, r.vehicle_accel_demand_m_s2));
  mark(InputId::engine, in.gear <= r.max_gear &&
                            detail::within(in.engine_speed_rad_s, r.engine_speed_rad_s) &&
                            detail::within(in.engine_torque_Nm, r.engine_torque_Nm) &&
                            detail::within(in.fuel_rate_g_s, r.fuel_rate_g_s));
  mark(InputId::cvt, detail::within(in.motor_displacement_measured, r.displacement) &&
                         detail::within(in.pump_displacement_measured, r.displacement) &&
                         detail::within(in.cvt_pressure_Pa, r.cvt_pressure_Pa));
  return f;
}

/// Gating (the thesis: α̂m = 0 when stationary or decelerating, Section 3.3.2): the reason the
/// CVT may not engage this step, or InactiveReason::none when it may (moving above
/// min_wheel_speed_rad_s, torque demand above min_wheel_torque_Nm, a gear 1..5 in).
/// Cost: three comparisons.
template <typename Real>
constexpr InactiveReason gating_reason(const ControllerCalibration<Real>& cal,
                                       const Inputs<Real>& in) noexcept {
  if (!(in.wheel_speed_rad_s > cal.min_wheel_speed_rad_s)) return InactiveReason::not_moving;
  if (!(in.wheel_torque_demand_Nm > cal.min_wheel_torque_Nm)) return InactiveReason::decelerating;
  if (in.gear < 1U || in.gear > 5U) return InactiveReason::constraint;  // neutral: no split
  return InactiveReason::none;
}

/// Stage 3 of the power-split mode, the optimiser, and its prediction: α̂m* maximising the
/// overall efficiency Η (Eq. 2.54) subject to g1–g3 and 0 ≤ α̂m ≤ 1 (Eqs. 3.7–3.9) with the
/// calibrated algorithm, held under the CVT's physical limits. Writes the optimum, the gain and
/// the reason into `out`; returns the choice and the shaper's request in `request`.
/// Cost: one optimise_at_wheel (1 + coarse_points + golden_iterations + 2 evaluations, 27 by
/// default; ≈ 340 with Algorithm::thesis) plus at most one at the CVT ceiling.
template <typename Real>
hhv::model::Choice<Real> optimiser_stage(const ControllerCalibration<Real>& cal,
                                         const hhv::model::BsfcPolynomial<Real>& bsfc,
                                         const Inputs<Real>& in, ShaperRequest<Real>& request,
                                         Outputs<Real>& out) noexcept {
  const Real w = in.wheel_speed_rad_s;
  const Real torque = in.wheel_torque_demand_Nm;
  const Real xi = hhv::model::gear_ratio(cal.model, static_cast<int>(in.gear));
  hhv::model::Choice<Real> choice =
      cal.algorithm == Algorithm::thesis
          ? hhv::model::thesis_choice_at_wheel(cal.model, bsfc, w, torque, xi)
          : hhv::model::optimise_at_wheel(cal.model, bsfc, w, torque, xi, cal.optimiser);
  // The CVT's physical limits: an optimum above the ceiling is replaced by the ceiling itself
  // (the efficiency rises towards the optimum, Section 4.3) when that is feasible and better
  // than α̂m = 0, else by α̂m = 0. Costs at most one evaluation more.
  const Real ceiling = hhv::model::cvt_alpha_ceiling(cal.model, cal.cvt_limits, w, torque);
  if (choice.motor_displacement_ratio > ceiling) {
    choice.motor_displacement_ratio = Real(0);
    choice.at_choice = choice.conventional;
    if (ceiling > Real(0)) {
      const hhv::model::Evaluation<Real> at_ceiling =
          hhv::model::evaluate_at_wheel(cal.model, bsfc, w, torque, xi, ceiling);
      ++choice.evaluations;
      const bool beats_conventional =
          !choice.conventional.engine_feasible() ||
          at_ceiling.overall_efficiency > choice.conventional.overall_efficiency;
      if (at_ceiling.engine_feasible() && beats_conventional) {
        choice.motor_displacement_ratio = ceiling;
        choice.at_choice = at_ceiling;
      }
    }
  }
  out.model_evaluations = choice.evaluations;
  const bool conventional_feasible = choice.conventional.engine_feasible();
  const Real eta_star = choice.at_choice.overall_efficiency;
  const Real eta_0 = conventional_feasible ? choice.conventional.overall_efficiency : Real(0);
  const bool chosen_feasible = choice.at_choice.engine_feasible();
  out.optimum_motor_displacement = choice.motor_displacement_ratio;
  out.predicted_gain = eta_star - eta_0;
  request.allowed = chosen_feasible;
  request.optimum = choice.motor_displacement_ratio;
  request.predicted_gain = out.predicted_gain;
  if (!chosen_feasible || !is_finite(choice.motor_displacement_ratio) || !is_finite(eta_star)) {
    out.inactive_reason = InactiveReason::constraint;
  } else if (!(choice.motor_displacement_ratio > Real(0))) {
    out.inactive_reason = InactiveReason::no_gain;
  } else {
    out.inactive_reason = InactiveReason::none;  // refined after the hysteresis
  }
  return choice;
}

/// After the shaper in the power-split mode: Η at the commanded α̂m and at α̂m = 0 into `out`.
/// Cost: one model evaluation while the command is strictly between 0 and the optimum, else 0.
template <typename Real>
void predict(const ControllerCalibration<Real>& cal, const hhv::model::BsfcPolynomial<Real>& bsfc,
             const Inputs<Real>& in, const hhv::model::Choice<Real>& choice,
             Outputs<Real>& out) noexcept {
  const Real cmd = out.motor_displacement_command;
  Real eta_cmd = choice.conventional.overall_efficiency;
  if (cmd == choice.motor_displacement_ratio) {
    eta_cmd = choice.at_choice.overall_efficiency;
  } else if (cmd > Real(0)) {
    const Real xi = hhv::model::gear_ratio(cal.model, static_cast<int>(in.gear));
    eta_cmd = hhv::model::evaluate_at_wheel(cal.model, bsfc, in.wheel_speed_rad_s,
                                            in.wheel_torque_demand_Nm, xi, cmd)
                  .overall_efficiency;
    ++out.model_evaluations;
  }
  const Real eta_conv = choice.conventional.overall_efficiency;
  if (is_finite(eta_cmd) && is_finite(eta_conv)) {
    out.prediction_valid = true;
    out.predicted_overall_efficiency = clamp_finite(eta_cmd, Real(0), Real(1));
    out.predicted_conventional_efficiency = clamp_finite(eta_conv, Real(0), Real(1));
  }
}

/// One fixed control step of the pure core, in stages:
///  0. Plausibility: range-checks the values of received inputs (NaN/inf/out of range → range
///     fault of their input).
///  1. Supervisor (supervisor.hpp): INIT, STANDBY/ACTIVE, DEGRADED from the inputs every mode
///     needs; in the accumulator mode also PLANT_ACCUM's recovery run. In INIT and DEGRADED,
///     and in the step that enters STANDBY from them, the command ramps to 0 and the reason is
///     INIT or DEGRADED. Otherwise gating_reason() says whether the CVT may engage.
///  2. Energy management (energy_management.hpp, accumulator mode): in STANDBY/ACTIVE with
///     PLANT_ACCUM recovered, the ECMS decision, whose signed α̂m is the shaper's target;
///     ACTIVE while it drives, regenerates or stops the engine. The power split's optimiser
///     does not run in this mode.
///  3. Optimiser (power-split mode): optimiser_stage() when gating passes; with Algorithm::map
///     map_stage() (map_chooser.hpp) on the generated maps instead, and map_predict().
///  4. Shaper (command_shaper.hpp): hysteresis, deadband, rate limit (shape_command), or the
///     signed rate limit of the accumulator mode (shape_signed_command); then the predictions
///     at the commanded α̂m and at α̂m = 0, and ACTIVE/STANDBY from the command.
/// Writes every field of `out`. Cost: in the power-split mode one optimiser_stage() plus at
/// most one evaluation for the prediction when gating passes (27 + 1 by default), none in
/// INIT, DEGRADED or when gated off (with Algorithm::map at most 2 in all, the prediction
/// included); in the accumulator mode one energy_management_step()
/// when it may act (≤ 22 BSFC evaluations) and no model evaluation of the power split.
template <typename Real>
void core_step(const ControllerCalibration<Real>& cal, const hhv::model::BsfcPolynomial<Real>& bsfc,
               const Inputs<Real>& in, CoreState<Real>& st, Outputs<Real>& out) noexcept {
  count_up(st.steps);
  // 0. Plausibility of the values of the inputs that have delivered one.
  InputValidity validity[kInputCount];
  const InputFaults implausible = implausible_inputs(in);
  for (std::uint8_t i = 0; i < kInputCount; ++i) {
    validity[i] = in.validity[i];
    if (validity[i].received && implausible.mask[i] != 0U) {
      validity[i].faults = static_cast<std::uint8_t>(validity[i].faults | implausible.mask[i]);
      validity[i].valid = false;
      count_up(st.implausible_values[i]);
    }
    out.faults.mask[i] = validity[i].faults;
  }
  // 1. Supervisor: fault and recovery transitions.
  const State before = st.supervisor.state;
  const State state = supervise(st.supervisor, health_of(validity), cal.recovery_good_steps);
  const bool accum_recovered =
      cal.accumulator.enabled &&
      accumulator_recovered(st.supervisor, validity[index_of(InputId::accum)],
                            cal.recovery_good_steps);
  // The step that enters STANDBY from INIT or DEGRADED still commands like the state it left
  // (one transition per step): the CVT may engage from the next step on.
  const bool entering_standby =
      state == State::standby && (before == State::init || before == State::degraded);
  const bool ramping = state == State::init || state == State::degraded || entering_standby;
  out.good_step_run = st.supervisor.good_step_run;
  out.sync_step_echo = in.sync_step;
  out.command_valid = state != State::init;
  out.optimum_motor_displacement = Real(0);
  out.prediction_valid = false;
  out.predicted_overall_efficiency = Real(0);
  out.predicted_conventional_efficiency = Real(0);
  out.predicted_gain = Real(0);
  out.model_evaluations = 0;
  out.state = state;
  if (ramping) {
    const State reason_state = entering_standby ? before : state;
    out.inactive_reason =
        reason_state == State::init ? InactiveReason::init : InactiveReason::degraded;
  } else {
    out.inactive_reason = gating_reason(cal, in);
  }

  if (cal.accumulator.enabled) {
    // 2. Energy management; the power split's optimiser does not run in this mode.
    const bool may_act = state != State::init && state != State::degraded && accum_recovered;
    out.energy = energy_stage(cal, bsfc, in, may_act, st.energy);
    const bool acting = out.energy.mode != EnergyMode::none &&
                        out.energy.mode != EnergyMode::engine_only;
    if (acting) {
      out.inactive_reason = InactiveReason::none;
    } else if (out.inactive_reason == InactiveReason::none) {
      out.inactive_reason = InactiveReason::no_gain;  // gating passed; the split is not used
    }
    // 4. Shaper: the signed target at the accumulator rate limit, or back to 0.
    out.motor_displacement_command =
        may_act ? shape_signed_command(cal, st.shaper, out.energy.alpha_m,
                                       cal.accumulator.rate_limit_per_s)
                : shape_signed_command(cal, st.shaper, Real(0), cal.degraded_ramp_per_s);
    out.target_motor_displacement = st.shaper.target;
    if (state != State::init && state != State::degraded) {
      out.state = state_after_engagement(st.supervisor, acting);
    }
    return;
  }

  out.energy = EnergyDecision<Real>{};
  ShaperRequest<Real> request{};
  request.ramp_to_zero = ramping;
  if (cal.algorithm == Algorithm::map) {
    // 3. The maps (map_chooser.hpp), when gating passes; ≤ 2 evaluations with the prediction.
    const bool ran_map = !ramping && out.inactive_reason == InactiveReason::none;
    const MapChoice<Real> map_choice =
        ran_map ? map_stage(cal, bsfc, generated::kAlphaMap, in, request, out) : MapChoice<Real>{};
    // 4. Shaper, as below.
    out.motor_displacement_command = shape_command(cal, st.shaper, request);
    out.target_motor_displacement = st.shaper.target;
    if (ramping) return;
    if (ran_map && out.inactive_reason == InactiveReason::none && !st.shaper.engaged) {
      out.inactive_reason = InactiveReason::no_gain;
    }
    if (ran_map) map_predict(cal, bsfc, in, map_choice, out);
    out.state = state_after_command(st.supervisor, out.motor_displacement_command);
    return;
  }
  // 3. Optimiser, when gating passes (the choice built in place: no copy of it).
  const bool ran = !ramping && out.inactive_reason == InactiveReason::none;
  const hhv::model::Choice<Real> choice =
      ran ? optimiser_stage(cal, bsfc, in, request, out) : hhv::model::Choice<Real>{};
  // 4. Shaper: hysteresis, deadband, rate limit (or the ramp to 0).
  out.motor_displacement_command = shape_command(cal, st.shaper, request);
  out.target_motor_displacement = st.shaper.target;
  if (ramping) return;
  if (ran && out.inactive_reason == InactiveReason::none && !st.shaper.engaged) {
    out.inactive_reason = InactiveReason::no_gain;  // the gain does not beat the hysteresis
  }
  if (ran) predict(cal, bsfc, in, choice, out);
  out.state = state_after_command(st.supervisor, out.motor_displacement_command);
}

/// The step of a controller whose calibration is unusable: no stage runs; INIT, command 0 and
/// invalid, the inputs' faults as the monitor saw them. Writes every field of `out`. Cost: O(1).
template <typename Real>
void core_inert_step(const Inputs<Real>& in, Outputs<Real>& out) noexcept {
  out = Outputs<Real>{};
  for (std::uint8_t i = 0; i < kInputCount; ++i) {
    out.faults.mask[i] = in.validity[i].faults;
  }
  out.sync_step_echo = in.sync_step;
}

}  // namespace hhv::control
