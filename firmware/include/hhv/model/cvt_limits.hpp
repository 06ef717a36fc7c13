// Physical limits of the hydraulic CVT that the thesis leaves out — pump and motor maximum speed
// and maximum pressure — as the largest motor control input α̂m allowed at a wheel operating point.
#pragma once
#include <cmath>

#include "calibration.hpp"

namespace hhv::model {

/// Limits of the ~20 cm³/rev axial-piston units: catalogue-class values for units of that size
/// (6000 rpm, 350 bar peak; docs/plant.md), the same the plant simulates. Off by default, as in
/// the thesis (whose tables have no such limits); the host ECU paired with the project's plant
/// switches them on (host/sim/ecu_node.cpp).
template <typename Real>
struct CvtLimits {
  bool enabled = false;  ///< false: the thesis' unlimited CVT (ceiling always 1)
  Real pump_max_speed_rad_s = Real(6000.0 * 3.14159265358979323846 / 30.0);
  Real motor_max_speed_rad_s = Real(6000.0 * 3.14159265358979323846 / 30.0);
  Real max_pressure_Pa = Real(350e5);
};

/// The largest α̂m ∈ [0, 1] that keeps the motor speed ω2 = ξ2 ξd ωw, the pump speed
/// ωh = α̂m ξd ψ ωw / (ξr ξh) and the pressure P·α̂p, α̂p = (ψ α̂m + 1) 2Tw ξr ξh / (Vp P ξd)
/// (Eqs. 2.39, 2.61), within `limits`. Returns 1 without drive torque (the CVT carries no power)
/// or with the limits disabled; 0 when the motor, which turns with the wheels, is over speed or
/// even α̂m = 0 needs more than the maximum pressure. Cost: ~15 flops, at most 3 divides.
template <typename Real>
Real cvt_alpha_ceiling(const Calibration<Real>& cal, const CvtLimits<Real>& limits,
                       Real wheel_speed_rad_s, Real wheel_torque_Nm) {
  if (!limits.enabled || !(wheel_torque_Nm > Real(0))) return Real(1);
  const Real w = std::fabs(wheel_speed_rad_s);
  const Real xi_d = cal.differential_ratio;
  const Real xi_rh = cal.ring_ratio * cal.hydraulic_path_ratio;
  if (cal.cvt_to_spur_ratio * xi_d * w > limits.motor_max_speed_rad_s) return Real(0);  // Eq. 2.61
  const Real psi = cal.cvt_to_spur_ratio * xi_d * cal.working_pressure_Pa *
                   cal.motor_max_displacement_m3_rad / (Real(2) * wheel_torque_Nm);  // Eq. 2.39
  Real ceiling = Real(1);
  const Real pump_speed_per_alpha = xi_d * psi * w / xi_rh;  // Eq. 2.61
  if (pump_speed_per_alpha > limits.pump_max_speed_rad_s) {
    ceiling = limits.pump_max_speed_rad_s / pump_speed_per_alpha;
  }
  // α̂p at α̂m = 0 (Eq. 2.61); above 1 the pump is at full stroke and the pressure rises as α̂p.
  const Real k = Real(2) * wheel_torque_Nm * xi_rh /
                 (cal.pump_max_displacement_m3_rad * cal.working_pressure_Pa * xi_d);
  const Real cap = limits.max_pressure_Pa / cal.working_pressure_Pa;
  if (k * (psi * ceiling + Real(1)) > cap) {
    const Real a = (cap / k - Real(1)) / psi;
    ceiling = a > Real(0) ? a : Real(0);
  }
  return ceiling;
}

}  // namespace hhv::model
