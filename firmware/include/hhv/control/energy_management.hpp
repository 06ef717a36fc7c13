// Energy management of the accumulator mode (issue 9): regenerative braking, and an ECMS choice of
// the signed motor ratio α̂m ∈ [−1, 1] with an equivalence factor under state-of-charge feedback.
#pragma once
#include <cstdint>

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
  Real motor_volumetric_efficiency = Real(0.95);
  Real motor_torque_efficiency = Real(0.93);
  Real motor_max_speed_rad_s = Real(628.3185);  ///< 6000 rpm: above it the motor stays at 0
  /// ECMS: equivalent fuel = fuel + s · P_accumulator / LHV, s = s0 + k (SOC_target − SOC),
  /// clamped to [s_min, s_max]. s0 ≈ 1 / (mean engine efficiency × motor efficiency): a joule
  /// drawn now saves the fuel of a joule the engine would otherwise deliver.
  Real equivalence_factor = Real(3.0);        ///< s0
  Real soc_feedback_gain = Real(6.0);         ///< k per unit of SOC
  Real soc_target = Real(0.5);
  Real equivalence_min = Real(0.5);
  Real equivalence_max = Real(10.0);
  /// Idle fuel rate the engine burns at light load (the plant's floor, 0.255 g/s), g/s.
  Real idle_fuel_rate_g_s = Real(0.255);
  /// Largest change of the command per second (1/s); the plant's servo slews at 5/s.
  Real rate_limit_per_s = Real(20);
};

/// What the energy management saw and chose in one step.
template <typename Real>
struct EnergyDecision {
  Real alpha_m = Real(0);            ///< target α̂m ∈ [−1, 1] (before the rate limit)
  Real equivalence_factor = Real(0); ///< s of this step
  Real equivalent_fuel_g_s = Real(0);///< its cost at the chosen α̂m
  bool regenerating = false;         ///< braking into the accumulator
};

/// Number of α̂m candidates of the ECMS search: −1, −0.9, …, 1, plus the α̂m at which the motor
/// alone meets the demand.
inline constexpr int kEcmsGridPoints = 21;

/// The ECMS choice. Braking (torque demand < 0): α̂m < 0 taking the whole brake demand the
/// motor can (|α̂m| ≤ 1) while the accumulator has room; friction brakes take the rest in the
/// plant. Driving: the α̂m of least equivalent fuel among kEcmsGridPoints + 1 candidates,
/// each with the engine at the mechanical path's point (Eq. 2.40 with α̂m = 0 for the engine's
/// share) and its fuel from the BSFC map (Eqs. 2.56, 3.1) floored at idle. Infeasible
/// candidates (engine above WOT, accumulator at a limit, motor too fast) are skipped; α̂m = 0
/// is always feasible. Returns the decision; never NaN for finite inputs.
/// Cost: ≤ 22 BSFC evaluations (~25 flops each) and 22 WOT look-ups; no divide in the loop.
template <typename Real>
EnergyDecision<Real> energy_management_step(const AccumulatorCalibration<Real>& a,
                                            const hhv::model::Calibration<Real>& m,
                                            const hhv::model::BsfcPolynomial<Real>& bsfc,
                                            Real wheel_speed_rad_s, Real wheel_torque_demand_Nm,
                                            Real brake_torque_demand_Nm, std::uint8_t gear,
                                            Real pressure_Pa, Real soc) noexcept {
  EnergyDecision<Real> d;
  Real s = a.equivalence_factor + a.soc_feedback_gain * (a.soc_target - soc);
  if (!(s > a.equivalence_min)) s = a.equivalence_min;  // also NaN
  if (s > a.equivalence_max) s = a.equivalence_max;
  d.equivalence_factor = s;
  const Real motor_per_wheel = m.cvt_to_spur_ratio * m.differential_ratio;  // Eq. 2.61
  const Real motor_speed = motor_per_wheel * wheel_speed_rad_s;
  if (!(motor_speed <= a.motor_max_speed_rad_s) || !(wheel_speed_rad_s > Real(0.5))) return d;
  const Real vm = m.motor_max_displacement_m3_rad;
  const Real unit_Nm = Real(0.5) * motor_per_wheel * pressure_Pa * vm;  // per wheel, α̂m = 1
  if (!(unit_Nm > Real(0))) return d;
  const bool can_charge = pressure_Pa < a.max_pressure_Pa - a.pressure_margin_Pa;
  const bool can_draw = pressure_Pa > a.min_pressure_Pa + a.pressure_margin_Pa;
  const Real eta_t = a.motor_torque_efficiency, eta_v = a.motor_volumetric_efficiency;

  if (wheel_torque_demand_Nm < Real(0) || brake_torque_demand_Nm > Real(0)) {
    if (!can_charge) return d;
    const Real brake = brake_torque_demand_Nm > Real(0) ? brake_torque_demand_Nm
                                                        : -wheel_torque_demand_Nm;
    Real alpha = -(brake * eta_t / unit_Nm);  // the motor absorbs Tb = |α̂m| U / ηt
    if (alpha < Real(-1)) alpha = Real(-1);
    d.alpha_m = alpha;
    d.regenerating = alpha < Real(0);
    return d;
  }
  if (!(wheel_torque_demand_Nm > Real(0)) || gear < 1 || gear > 5) return d;

  const Real xi = hhv::model::gear_ratio(m, static_cast<int>(gear)) * m.differential_ratio;
  const Real engine_speed = wheel_speed_rad_s * xi < m.engine_min_speed_rad_s
                                ? m.engine_min_speed_rad_s
                                : wheel_speed_rad_s * xi;
  const Real wot_Nm = hhv::model::wot_torque_Nm(m, engine_speed);
  const Real lhv_J_per_g = m.fuel_lhv_kWh_per_g * Real(3.6e6);
  const Real two_over_xi = Real(2) / xi;
  const Real flow_per_alpha = vm * motor_speed;  // m³/s at α̂m = 1 (Eq. 2.30)

  // Cost of one candidate; a negative value means infeasible.
  auto cost = [&](Real alpha) -> Real {
    const Real hyd_Nm = alpha > Real(0) ? alpha * unit_Nm * eta_t : alpha * unit_Nm / eta_t;
    if (hyd_Nm > wheel_torque_demand_Nm) return Real(-1);  // more than asked: never
    const Real engine_torque = (wheel_torque_demand_Nm - hyd_Nm) * two_over_xi;  // Eq. 2.40
    if (engine_torque > wot_Nm) return Real(-1);
    const Real engine_power = engine_torque * engine_speed;
    Real fuel = hhv::model::bsfc_g_per_kWh(bsfc, engine_speed, engine_torque) * engine_power *
                Real(1.0 / 3.6e6);  // Eq. 2.56
    if (!(fuel > a.idle_fuel_rate_g_s)) fuel = a.idle_fuel_rate_g_s;
    const Real power_out = alpha > Real(0) ? pressure_Pa * flow_per_alpha * alpha / eta_v
                                           : pressure_Pa * flow_per_alpha * alpha * eta_v;
    const Real eq = fuel + s * power_out / lhv_J_per_g;
    return eq > Real(0) ? eq : Real(0);
  };

  Real best_alpha = Real(0);
  Real best = cost(Real(0));
  if (best < Real(0)) best = Real(1e30);  // α̂m = 0 is the plant's fallback anyway
  for (int i = 0; i <= kEcmsGridPoints; ++i) {
    Real alpha = i < kEcmsGridPoints
                     ? Real(-1) + Real(2) * static_cast<Real>(i) / Real(kEcmsGridPoints - 1)
                     : wheel_torque_demand_Nm / (unit_Nm * eta_t);  // motor alone
    if (alpha > Real(1)) continue;
    if ((alpha > Real(0) && !can_draw) || (alpha < Real(0) && !can_charge)) continue;
    // The engine charges only below the target: above it, braking alone fills the accumulator
    // (at the idle fuel floor charging looks costless, and the charge would not be used).
    if (alpha < Real(0) && !(soc < a.soc_target)) continue;
    const Real c = cost(alpha);
    if (c >= Real(0) && c < best) {
      best = c;
      best_alpha = alpha;
    }
  }
  d.alpha_m = best_alpha;
  d.equivalent_fuel_g_s = best;
  return d;
}

}  // namespace hhv::control
