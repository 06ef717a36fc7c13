// Physical limits of the hydraulic CVT that the thesis leaves out — pump and motor maximum speed
// and maximum pressure — as the largest motor control input α̂m allowed at a wheel operating point.
#pragma once
#include <cmath>

#include "calibration.hpp"

namespace hhv::model {

/// Limits of the ~20 cm³/rev axial-piston units: catalogue-class values for units of that size
/// (6000 rpm, 350 bar peak; docs/plant.md), the source of the plant's CvtLimitParams
/// (host/plant/cvt_limits.hpp), which are always in force there. Off by default here, as in the
/// thesis (whose tables have no such limits); the host ECU paired with the project's plant
/// switches them on (host/sim/ecu_node.cpp).
template <typename Real>
struct CvtLimits {
  bool enabled = false;  ///< false: the thesis' unlimited CVT (ceiling always 1)
  Real pump_max_speed_rad_s = Real(6000.0 * 3.14159265358979323846 / 30.0);
  Real motor_max_speed_rad_s = Real(6000.0 * 3.14159265358979323846 / 30.0);
  Real max_pressure_Pa = Real(350e5);
};

/// Which physical limit sets the ceiling on α̂m (none: the ceiling is 1).
enum class CvtLimit : unsigned char { none = 0, motor_speed, pump_speed, pressure };

/// The largest α̂m allowed at an operating point, and which limit set it.
template <typename Real>
struct CvtCeiling {
  Real alpha_max = Real(1);          ///< ∈ [0, 1]
  CvtLimit binding = CvtLimit::none;  ///< the limit that set alpha_max (none when it is 1)
};

/// The largest α̂m ∈ [0, 1] that keeps the motor speed ω2 = ξ2 ξd ωw, the pump speed
/// ωh = α̂m ξd ψ ωw / (ξr ξh) and the pressure P·α̂p, α̂p = (ψ α̂m + 1) 2Tw ξr ξh / (Vp P ξd)
/// (Eqs. 2.39, 2.61), within `limits`, and which of them set it. Returns {1, none} without
/// drive torque (the CVT carries no power) or with the limits disabled; {0, motor_speed} when
/// the motor, which turns with the wheels, is over speed; {0, pressure} when even α̂m = 0 needs
/// more than the maximum pressure. The one computation of the ceiling: the controller
/// (cvt_alpha_ceiling) and the plant (host/plant/cvt_limits.hpp) both call it.
/// Cost: ~20 flops, at most 7 divides.
template <typename Real>
CvtCeiling<Real> cvt_ceiling(const Calibration<Real>& cal, const CvtLimits<Real>& limits,
                             Real wheel_speed_rad_s, Real wheel_torque_Nm) {
  CvtCeiling<Real> c;
  if (!limits.enabled || !(wheel_torque_Nm > Real(0))) return c;
  const Real w = std::fabs(wheel_speed_rad_s);
  const Real xi_d = cal.differential_ratio;
  const Real xi_rh = cal.ring_ratio * cal.hydraulic_path_ratio;
  if (cal.cvt_to_spur_ratio * xi_d * w > limits.motor_max_speed_rad_s) {  // Eq. 2.61
    c.alpha_max = Real(0);
    c.binding = CvtLimit::motor_speed;
    return c;
  }
  const Real psi = cal.cvt_to_spur_ratio * xi_d * cal.working_pressure_Pa *
                   cal.motor_max_displacement_m3_rad / (Real(2) * wheel_torque_Nm);  // Eq. 2.39
  const Real pump_speed_per_alpha = xi_d * psi * w / xi_rh;  // Eq. 2.61
  if (pump_speed_per_alpha > limits.pump_max_speed_rad_s) {
    c.alpha_max = limits.pump_max_speed_rad_s / pump_speed_per_alpha;
    c.binding = CvtLimit::pump_speed;
  }
  // α̂p at α̂m = 0 (Eq. 2.61); above 1 the pump is at full stroke and the pressure rises as α̂p.
  const Real k = Real(2) * wheel_torque_Nm * xi_rh /
                 (cal.pump_max_displacement_m3_rad * cal.working_pressure_Pa * xi_d);
  const Real cap = limits.max_pressure_Pa / cal.working_pressure_Pa;
  if (k * (psi * c.alpha_max + Real(1)) > cap) {
    const Real a = (cap / k - Real(1)) / psi;
    c.alpha_max = a > Real(0) ? a : Real(0);
    c.binding = CvtLimit::pressure;
  }
  return c;
}

/// The largest α̂m ∈ [0, 1] allowed at an operating point: cvt_ceiling's alpha_max (the same
/// computation, the same result). Returns 1 without drive torque or with the limits disabled.
/// Cost: that of cvt_ceiling.
template <typename Real>
Real cvt_alpha_ceiling(const Calibration<Real>& cal, const CvtLimits<Real>& limits,
                       Real wheel_speed_rad_s, Real wheel_torque_Nm) {
  return cvt_ceiling(cal, limits, wheel_speed_rad_s, wheel_torque_Nm).alpha_max;
}

}  // namespace hhv::model
