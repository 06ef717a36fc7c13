// The CVT's motor working from or into the accumulator (accumulator mode, issue 9): its wheel
// torque and oil flow at a signed stroke α̂m ∈ [−1, 1] with Eq. 2.60's efficiencies at the
// accumulator's pressure. Shared by the plant and the controller so both use one motor.
#pragma once
#include <cmath>

#include "calibration.hpp"
#include "hydraulic_units.hpp"

namespace hhv::model {

/// How the motor's efficiencies are computed in the accumulator mode.
template <typename Real>
struct AccumulatorMotorParams {
  /// true (default): Eq. 2.60 with the thesis' motor coefficients at the accumulator's pressure;
  /// false: the two constants below (a what-if: a unit better than the thesis' at low speed).
  bool use_eq_2_60 = true;
  Real constant_torque_efficiency = Real(0.93);      ///< ηt when !use_eq_2_60
  Real constant_volumetric_efficiency = Real(0.95);  ///< ηv when !use_eq_2_60
};

/// The motor's efficiencies at one point.
template <typename Real>
struct MotorEfficiencies {
  Real torque;      ///< ηt, Eq. 2.60, floored at unit_efficiency_floor
  Real volumetric;  ///< ηv, Eq. 2.60, floored at unit_efficiency_floor
};

/// Eq. 2.60 for the motor (Table 2-1's motor coefficients) at stroke |α̂m| = `stroke`, the
/// accumulator's pressure and the motor's shaft speed, each floored at 65 % (Section 2.5).
/// The same coefficients serve both directions: pumping (α̂m < 0) is assumed to lose as much
/// as motoring at the same stroke, pressure and speed (the thesis fits the motor motoring only).
/// A stroke below 1e-6 or a non-finite value gives the floor (no NaN out of 0/0). With
/// `mp.use_eq_2_60` false, the constants of `mp`.
/// Cost: one exp, two sqrt, ~12 flops.
template <typename Real>
MotorEfficiencies<Real> accumulator_motor_efficiencies(const Calibration<Real>& cal,
                                                       const AccumulatorMotorParams<Real>& mp,
                                                       Real stroke, Real pressure_Pa,
                                                       Real motor_speed_rad_s) noexcept {
  if (!mp.use_eq_2_60) return {mp.constant_torque_efficiency, mp.constant_volumetric_efficiency};
  const Real floor = cal.unit_efficiency_floor;
  const Real a = stroke < Real(0) ? -stroke : stroke;
  const Real w = motor_speed_rad_s < Real(0) ? -motor_speed_rad_s : motor_speed_rad_s;
  if (!(a > Real(1e-6)) || !(pressure_Pa > Real(0)) || !(w < Real(1e9))) return {floor, floor};
  Real eta_t = torque_efficiency(cal.motor_torque, cal.fluid_viscosity_Pa_s, w, pressure_Pa,
                                 cal.motor_max_swashplate_deg, a, floor)
                   .value;  // Eq. 2.60
  Real eta_v = w > Real(1e-9) ? volumetric_efficiency(cal.motor_volumetric,
                                                      cal.fluid_viscosity_Pa_s, w, pressure_Pa,
                                                      cal.motor_max_swashplate_deg, a, floor)
                              : floor;  // Eq. 2.60 (no sweep: leakage dominates)
  if (!(eta_t >= floor)) eta_t = floor;  // NaN-proof
  if (!(eta_v >= floor)) eta_v = floor;
  if (eta_t > Real(1)) eta_t = Real(1);
  if (eta_v > Real(1)) eta_v = Real(1);
  return {eta_t, eta_v};
}

/// Per-wheel torque of the motor at full stroke, ideal: ½ ξ2 ξd P Vm (Eq. 2.39's ψ Tw at the
/// accumulator's pressure), N·m. Costs 3 flops.
template <typename Real>
Real accumulator_motor_unit_torque_Nm(const Calibration<Real>& cal, Real pressure_Pa) noexcept {
  return Real(0.5) * cal.cvt_to_spur_ratio * cal.differential_ratio * pressure_Pa *
         cal.motor_max_displacement_m3_rad;
}

/// The motor's wheel torque and flow at one stroke (one efficiency evaluation for both): torque
/// α̂m U ηt motoring, α̂m U / ηt pumping; flow Vm α̂m ω / ηv motoring, × ηv pumping (Eq. 2.30).
template <typename Real>
struct AccumulatorMotorPoint {
  Real wheel_torque_Nm;  ///< as accumulator_motor_wheel_torque_Nm
  Real flow_out_m3_s;    ///< as accumulator_motor_flow_out_m3_s
};

/// Cost: one efficiency evaluation.
template <typename Real>
AccumulatorMotorPoint<Real> accumulator_motor_point(const Calibration<Real>& cal,
                                                    const AccumulatorMotorParams<Real>& mp,
                                                    Real alpha, Real pressure_Pa,
                                                    Real motor_speed_rad_s) noexcept {
  const MotorEfficiencies<Real> e =
      accumulator_motor_efficiencies(cal, mp, alpha, pressure_Pa, motor_speed_rad_s);
  const Real torque = alpha * accumulator_motor_unit_torque_Nm(cal, pressure_Pa);
  const Real flow = cal.motor_max_displacement_m3_rad * alpha * motor_speed_rad_s;
  return alpha > Real(0) ? AccumulatorMotorPoint<Real>{torque * e.torque, flow / e.volumetric}
                         : AccumulatorMotorPoint<Real>{torque / e.torque, flow * e.volumetric};
}

/// Signed per-wheel torque the motor gives at stroke `alpha`: α̂m U ηt motoring (> 0, drives the
/// wheels), α̂m U / ηt pumping (< 0, brakes them), N·m. Cost: one efficiency evaluation.
template <typename Real>
Real accumulator_motor_wheel_torque_Nm(const Calibration<Real>& cal,
                                       const AccumulatorMotorParams<Real>& mp, Real alpha,
                                       Real pressure_Pa, Real motor_speed_rad_s) noexcept {
  return accumulator_motor_point(cal, mp, alpha, pressure_Pa, motor_speed_rad_s).wheel_torque_Nm;
}

/// Oil flow out of the accumulator at stroke `alpha` (Eq. 2.30 with the motor's speed): Vm α̂m ω /
/// ηv motoring (> 0), Vm α̂m ω ηv pumping (< 0, into the accumulator), m³/s. Cost: one efficiency
/// evaluation.
template <typename Real>
Real accumulator_motor_flow_out_m3_s(const Calibration<Real>& cal,
                                     const AccumulatorMotorParams<Real>& mp, Real alpha,
                                     Real pressure_Pa, Real motor_speed_rad_s) noexcept {
  return accumulator_motor_point(cal, mp, alpha, pressure_Pa, motor_speed_rad_s).flow_out_m3_s;
}

/// Default number of halvings of accumulator_motor_alpha_for_torque: the stroke to 2^-14 =
/// 6.1e-5, finer than CmdMotorDisplacement's 1e-4 on the bus (the controller's use). The plant
/// asks for more (its torque balance wants the stroke to round-off).
inline constexpr int kAccumulatorMotorBisections = 14;

/// The stroke at which the motor gives the signed per-wheel torque `torque_Nm`, by bisection on
/// [0, ±1] (the torque grows with the stroke at fixed pressure and speed). Returns the bracket's
/// inner end, so |torque(result)| ≤ |torque_Nm|; ±1 when even full stroke gives less; 0 for 0 or
/// a non-finite request. `halvings` is clamped to [1, 60]. Cost: halvings + 1 torque
/// evaluations.
template <typename Real>
Real accumulator_motor_alpha_for_torque(const Calibration<Real>& cal,
                                        const AccumulatorMotorParams<Real>& mp, Real torque_Nm,
                                        Real pressure_Pa, Real motor_speed_rad_s,
                                        int halvings = kAccumulatorMotorBisections) noexcept {
  if (halvings < 1) halvings = 1;
  if (halvings > 60) halvings = 60;
  if (!(torque_Nm == torque_Nm) || torque_Nm == Real(0)) return Real(0);
  const Real sign = torque_Nm > Real(0) ? Real(1) : Real(-1);
  const Real want = torque_Nm * sign;
  if (!(want < Real(1e30))) return Real(0);
  if (accumulator_motor_wheel_torque_Nm(cal, mp, sign, pressure_Pa, motor_speed_rad_s) * sign <=
      want)
    return sign;
  Real lo = Real(0), hi = Real(1);
  for (int i = 0; i < halvings; ++i) {
    const Real mid = Real(0.5) * (lo + hi);
    if (accumulator_motor_wheel_torque_Nm(cal, mp, mid * sign, pressure_Pa, motor_speed_rad_s) *
            sign >
        want) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  return lo * sign;
}

}  // namespace hhv::model
