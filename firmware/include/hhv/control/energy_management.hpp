// Energy management of the accumulator mode (issue 9): regenerative braking, engine stop/start, and
// an ECMS choice of the signed motor ratio α̂m ∈ [−1, 1] with an equivalence factor under SOC feedback.
#pragma once
#include <cstdint>

#include "hhv/model/accumulator_motor.hpp"
#include "hhv/model/calibration.hpp"
#include "hhv/model/engine.hpp"
#include "hhv/model/gear_schedule.hpp"

namespace hhv::control {

/// Calibration of the energy management. Off by default: the thesis' controller, unchanged.
/// The accumulator's and the motor's values must be those of the plant (docs/accumulator.md).
template <typename Real>
struct AccumulatorCalibration {
  bool enabled = false;                      ///< the accumulator mode
  Real min_pressure_Pa = Real(120e5);        ///< p_min: no discharge at or below (+ margin)
  Real max_pressure_Pa = Real(350e5);        ///< p_max: no charging at or above (− margin)
  Real pressure_margin_Pa = Real(2e5);       ///< keeps the command off the limits (2 bar)
  /// The motor's efficiencies (Eq. 2.60 by default), as in the plant.
  hhv::model::AccumulatorMotorParams<Real> motor{};
  Real motor_max_speed_rad_s = Real(628.3185);  ///< 6000 rpm: above it the motor stays at 0
  /// ECMS: equivalent fuel = fuel + s · P_accumulator / LHV, s = s0 + k (SOC_target − SOC),
  /// clamped to [s_min, s_max]. s0 ≈ 1 / (mean engine efficiency × motor efficiency): a joule
  /// drawn now saves the fuel of a joule the engine would otherwise deliver.
  Real equivalence_factor = Real(3.0);        ///< s0
  Real soc_feedback_gain = Real(6.0);         ///< k per unit of SOC
  Real soc_target = Real(0.5);                ///< at standstill
  /// Room for the next stop: the target falls with the vehicle's kinetic energy,
  /// SOC_target(v) = soc_target − regen_share · ½ M v² / usable_energy_J, so the accumulator
  /// is drawn down while the vehicle is fast and the braking refills it (charge sustaining).
  Real regen_share = Real(0.5);               ///< kinetic energy expected back in storage
  Real usable_energy_J = Real(149e3);         ///< the plant's E(p_max) − E(p_min)
  Real equivalence_min = Real(0.5);
  Real equivalence_max = Real(10.0);
  /// Idle fuel rate the engine burns at light load (the plant's floor, 0.255 g/s), g/s.
  Real idle_fuel_rate_g_s = Real(0.255);
  /// Engine stop/start: the engine may be stopped (CmdEngineStop) while the motor alone meets
  /// the demand, while braking and while standing, if the SOC is at least this.
  bool engine_stop_start = true;
  Real engine_stop_min_soc = Real(0.15);
  /// A restart's fuel, g (the plant's EngineParams: restart_fuel_idle_s × idle rate): a stop
  /// is chosen only when the motor alone saves more than this over engine_stop_horizon_s.
  Real restart_fuel_g = Real(0.51);
  Real engine_stop_horizon_s = Real(5.0);
  /// Once stopped or started, the engine keeps that state at least this long unless the motor
  /// can no longer meet the demand (no chatter), s.
  Real engine_min_dwell_s = Real(2.0);
  /// Largest change of the command per second (1/s); the plant's servo slews at 5/s.
  Real rate_limit_per_s = Real(20);
};

/// What the energy management does in one step (EnergyMode of ECU_ENERGY, same numbers).
enum class EnergyMode : std::uint8_t {
  none = 0,                 ///< inputs unusable, neutral, or nothing to do
  engine_only = 1,          ///< α̂m = 0, the engine drives
  assist = 2,               ///< α̂m > 0 with the engine running
  motor_only = 3,           ///< α̂m > 0, the engine stopped
  engine_charging = 4,      ///< α̂m < 0 while driving: the engine charges the accumulator
  regenerating = 5,         ///< α̂m < 0 while braking
  standing_engine_off = 6,  ///< standing still (or coasting) with the engine stopped
};

/// The DBC's name of an EnergyMode ("MOTOR_ONLY", …). Cost: O(1).
constexpr const char* to_string(EnergyMode mode) noexcept {
  switch (mode) {
    case EnergyMode::none: return "NONE";
    case EnergyMode::engine_only: return "ENGINE_ONLY";
    case EnergyMode::assist: return "ASSIST";
    case EnergyMode::motor_only: return "MOTOR_ONLY";
    case EnergyMode::engine_charging: return "ENGINE_CHARGING";
    case EnergyMode::regenerating: return "REGENERATING";
    case EnergyMode::standing_engine_off: return "STANDING_ENGINE_OFF";
  }
  return "?";
}

/// What the energy management saw and chose in one step.
template <typename Real>
struct EnergyDecision {
  Real alpha_m = Real(0);            ///< target α̂m ∈ [−1, 1] (before the rate limit)
  Real equivalence_factor = Real(0); ///< s of this step
  Real equivalent_fuel_g_s = Real(0);///< its cost at the chosen point
  bool regenerating = false;         ///< braking into the accumulator
  bool engine_stop = false;          ///< CmdEngineStop: the engine may stop
  EnergyMode mode = EnergyMode::none;
};

/// What the energy management remembers between steps (engine stop/start dwell).
struct EnergyMemory {
  bool engine_stopped = false;       ///< the last decision asked the engine to stop
  std::uint32_t steps_in_state = 0;  ///< steps since engine_stopped last changed (saturating)
  std::uint32_t idle_steps = 0;      ///< consecutive steps the running engine had nothing to do
};

/// Number of α̂m candidates of the ECMS search with the engine running: −1, −0.9, …, 1, plus
/// the α̂m at which the motor alone meets the demand (also the engine-stopped candidate).
inline constexpr int kEcmsGridPoints = 21;

/// The ECMS choice for one step of `step_period_s`.
/// - Braking (torque demand < 0): α̂m < 0 taking the whole brake demand the motor can (|α̂m| ≤ 1,
///   Eq. 2.60 efficiencies) while the accumulator has room; friction brakes take the rest in the
///   plant.
/// - Standing or coasting (no demand): α̂m = 0.
/// - With no demand (braking, coasting, standing) the engine may stop (SOC ≥
///   engine_stop_min_soc): at once when standing, after idling restart_fuel_g / idle rate
///   seconds when rolling (break-even).
/// - Driving: the least equivalent fuel among kEcmsGridPoints + 1 candidates with the engine at
///   the mechanical path's point (Eq. 2.40 with α̂m = 0 for the engine's share, fuel from the
///   BSFC map, Eqs. 2.56, 3.1, floored at idle) and, if the motor alone can meet the demand, the
///   engine stopped (fuel 0) with the motor alone, preferred by the restart's fuel spread over
///   the stop horizon. Infeasible candidates (engine above WOT, accumulator at a limit, motor
///   too fast) are skipped; α̂m = 0 with the engine running is always feasible.
/// - The engine's state changes at most once per engine_min_dwell_s, except that a stop ends at
///   once when the motor alone can no longer meet the demand.
/// Updates `memory`; returns the decision; never NaN for finite calibration.
/// Cost: ≤ 22 BSFC and 23 Eq. 2.60 evaluations, ≤ 25 more for the motor-alone stroke.
template <typename Real>
EnergyDecision<Real> energy_management_step(const AccumulatorCalibration<Real>& a,
                                            const hhv::model::Calibration<Real>& m,
                                            const hhv::model::BsfcPolynomial<Real>& bsfc,
                                            Real wheel_speed_rad_s, Real wheel_torque_demand_Nm,
                                            Real brake_torque_demand_Nm, std::uint8_t gear,
                                            Real pressure_Pa, Real soc, EnergyMemory& memory,
                                            Real step_period_s) noexcept {
  EnergyDecision<Real> d;
  const Real v_m_s = wheel_speed_rad_s * m.wheel_radius_m;  // Eq. 2.6
  const Real soc_target =
      a.soc_target - a.regen_share * Real(0.5) * m.vehicle_mass_kg * v_m_s * v_m_s /
                         a.usable_energy_J;
  Real s = a.equivalence_factor + a.soc_feedback_gain * (soc_target - soc);
  if (!(s > a.equivalence_min)) s = a.equivalence_min;  // also NaN
  if (s > a.equivalence_max) s = a.equivalence_max;
  d.equivalence_factor = s;
  const Real dwell_steps = a.engine_min_dwell_s / step_period_s;
  const bool dwell_done = static_cast<Real>(memory.steps_in_state) >= dwell_steps;
  const bool stop_allowed = a.engine_stop_start && soc >= a.engine_stop_min_soc;
  // The engine state the decision ends with; by default it stays as it is while the dwell
  // lasts and runs otherwise.
  auto finish = [&](bool stop) {
    if (!stop_allowed) stop = false;
    const bool idle = !stop && d.mode != EnergyMode::assist &&
                      d.mode != EnergyMode::engine_charging && !(wheel_torque_demand_Nm > Real(0));
    memory.idle_steps = idle ? (memory.idle_steps < 0xFFFFFFFFU ? memory.idle_steps + 1U
                                                                : memory.idle_steps)
                             : 0U;
    if (stop != memory.engine_stopped) {
      memory.engine_stopped = stop;
      memory.steps_in_state = 0;
    } else if (memory.steps_in_state < 0xFFFFFFFFU) {
      ++memory.steps_in_state;
    }
    d.engine_stop = stop;
    return d;
  };
  const bool keep_stopped = memory.engine_stopped && !dwell_done;

  const Real motor_per_wheel = m.cvt_to_spur_ratio * m.differential_ratio;  // Eq. 2.61
  const Real motor_speed = motor_per_wheel * (wheel_speed_rad_s > Real(0) ? wheel_speed_rad_s
                                                                          : Real(0));
  const bool finite = wheel_speed_rad_s == wheel_speed_rad_s &&
                      wheel_torque_demand_Nm == wheel_torque_demand_Nm &&
                      pressure_Pa == pressure_Pa && soc == soc;
  const bool motor_ok = finite && motor_speed <= a.motor_max_speed_rad_s;
  const Real unit_Nm = hhv::model::accumulator_motor_unit_torque_Nm(m, pressure_Pa);
  const bool can_charge = motor_ok && unit_Nm > Real(0) &&
                          pressure_Pa < a.max_pressure_Pa - a.pressure_margin_Pa;
  const bool can_draw = motor_ok && unit_Nm > Real(0) &&
                        pressure_Pa > a.min_pressure_Pa + a.pressure_margin_Pa;
  const bool braking = wheel_torque_demand_Nm < Real(0) || brake_torque_demand_Nm > Real(0);

  if (!finite) return finish(false);
  // With nothing to deliver the engine stops at once when the vehicle stands (city stops are
  // long), and while rolling (braking, coasting) once it has idled away a restart's fuel: the
  // break-even rule, never worse than twice the best choice in hindsight.
  const bool standing = !(wheel_speed_rad_s > Real(0.5));
  const Real break_even_steps =
      a.idle_fuel_rate_g_s > Real(0)
          ? a.restart_fuel_g / (a.idle_fuel_rate_g_s * step_period_s)
          : Real(0);
  const bool idle_stop = memory.engine_stopped ||
                         (dwell_done && (standing || static_cast<Real>(memory.idle_steps) >=
                                                         break_even_steps));
  if (braking) {
    const bool stop = idle_stop;
    if (can_charge && wheel_speed_rad_s > Real(0.5)) {
      const Real brake = brake_torque_demand_Nm > Real(0) ? brake_torque_demand_Nm
                                                          : -wheel_torque_demand_Nm;
      d.alpha_m = hhv::model::accumulator_motor_alpha_for_torque(m, a.motor, -brake, pressure_Pa,
                                                                motor_speed);
      d.regenerating = d.alpha_m < Real(0);
    }
    d.mode = d.regenerating ? EnergyMode::regenerating
                            : ((stop && stop_allowed) ? EnergyMode::standing_engine_off
                                                      : EnergyMode::engine_only);
    d.equivalent_fuel_g_s = (stop && stop_allowed) ? Real(0) : a.idle_fuel_rate_g_s;
    return finish(stop);
  }
  if (!(wheel_torque_demand_Nm > Real(0))) {  // standing or coasting: nothing to drive
    const bool stop = idle_stop;
    d.mode = (stop && stop_allowed) ? EnergyMode::standing_engine_off : EnergyMode::none;
    d.equivalent_fuel_g_s = (stop && stop_allowed) ? Real(0) : a.idle_fuel_rate_g_s;
    return finish(stop);
  }
  if (gear < 1 || gear > 5) return finish(false);

  const Real xi = hhv::model::gear_ratio(m, static_cast<int>(gear)) * m.differential_ratio;
  const Real engine_speed = wheel_speed_rad_s * xi < m.engine_min_speed_rad_s
                                ? m.engine_min_speed_rad_s
                                : wheel_speed_rad_s * xi;
  const Real wot_Nm = hhv::model::wot_torque_Nm(m, engine_speed);
  const Real lhv_J_per_g = m.fuel_lhv_kWh_per_g * Real(3.6e6);
  const Real two_over_xi = Real(2) / xi;

  // Equivalent fuel of the accumulator's power at stroke `alpha`, g/s (> 0 drawing).
  auto accumulator_cost = [&](Real alpha) -> Real {
    const Real flow =
        hhv::model::accumulator_motor_flow_out_m3_s(m, a.motor, alpha, pressure_Pa, motor_speed);
    return s * pressure_Pa * flow / lhv_J_per_g;
  };
  // Cost of one engine-running candidate; a negative value means infeasible.
  auto cost = [&](Real alpha) -> Real {
    const hhv::model::AccumulatorMotorPoint<Real> motor =
        hhv::model::accumulator_motor_point(m, a.motor, alpha, pressure_Pa, motor_speed);
    const Real hyd_Nm = motor.wheel_torque_Nm;
    if (hyd_Nm > wheel_torque_demand_Nm) return Real(-1);  // more than asked: never
    const Real engine_torque = (wheel_torque_demand_Nm - hyd_Nm) * two_over_xi;  // Eq. 2.40
    if (engine_torque > wot_Nm) return Real(-1);
    const Real engine_power = engine_torque * engine_speed;
    Real fuel = hhv::model::bsfc_g_per_kWh(bsfc, engine_speed, engine_torque) * engine_power *
                Real(1.0 / 3.6e6);  // Eq. 2.56
    if (!(fuel > a.idle_fuel_rate_g_s)) fuel = a.idle_fuel_rate_g_s;
    const Real eq = fuel + s * pressure_Pa * motor.flow_out_m3_s / lhv_J_per_g;
    return eq > Real(0) ? eq : Real(0);
  };

  // The motor alone: the stroke that meets the demand, if full stroke can.
  const Real alone = can_draw ? hhv::model::accumulator_motor_alpha_for_torque(
                                    m, a.motor, wheel_torque_demand_Nm, pressure_Pa, motor_speed)
                              : Real(0);
  // The solve returns exactly 1 when full stroke falls short: below 1 the motor can.
  const bool alone_ok = can_draw && alone > Real(0) && alone < Real(1);

  Real best_alpha = Real(0);
  Real best = cost(Real(0));
  if (best < Real(0)) best = Real(1e30);  // α̂m = 0 is the plant's fallback anyway
  for (int i = 0; i <= kEcmsGridPoints; ++i) {
    const Real alpha = i < kEcmsGridPoints
                           ? Real(-1) + Real(2) * static_cast<Real>(i) /
                                            static_cast<Real>(kEcmsGridPoints - 1)
                           : alone;
    if (alpha == Real(0)) continue;
    if ((alpha > Real(0) && !can_draw) || (alpha < Real(0) && !can_charge)) continue;
    // The engine charges only below the target: above it, braking alone fills the accumulator
    // (at the idle fuel floor charging looks costless, and the charge would not be used).
    if (alpha < Real(0) && !(soc < soc_target)) continue;
    const Real c = cost(alpha);
    if (c >= Real(0) && c < best) {
      best = c;
      best_alpha = alpha;
    }
  }

  // The engine stopped, the motor alone: fuel 0. To stop, it must beat the best running point
  // by the restart's fuel spread over the horizon; a stop in its dwell holds while it can.
  if (alone_ok && stop_allowed) {
    const Real off = accumulator_cost(alone);
    const Real restart_rate = a.restart_fuel_g / a.engine_stop_horizon_s;
    const bool stay = memory.engine_stopped && (keep_stopped || off < best + restart_rate);
    const bool start_stop = !memory.engine_stopped && dwell_done && off + restart_rate < best;
    if (stay || start_stop) {
      d.alpha_m = alone;
      d.equivalent_fuel_g_s = off;
      d.mode = EnergyMode::motor_only;
      return finish(true);
    }
  }
  d.alpha_m = best_alpha;
  // Nothing feasible (the engine over WOT at every stroke the motor may take): α̂m = 0, the
  // plant's fallback, and no cost to report (0, not the search's sentinel).
  d.equivalent_fuel_g_s = best < Real(1e29) ? best : Real(0);
  d.mode = best_alpha > Real(0)   ? EnergyMode::assist
           : best_alpha < Real(0) ? EnergyMode::engine_charging
                                  : EnergyMode::engine_only;
  // A running engine keeps running through its dwell; a stopped one restarts (the motor alone
  // cannot, or should not, carry the demand).
  return finish(false);
}

}  // namespace hhv::control
