// The physical limits of the hydraulic CVT that the thesis leaves out: pump and motor maximum
// speed and maximum pressure, turned into the largest motor ratio α̂m allowed at an operating point.
#pragma once
#include <cmath>

#include "hhv/model/calibration.hpp"

namespace hhv::plant {

/// Limits of the ~20 cm³/rev axial-piston units (assumed catalogue-class values, docs/plant.md).
struct CvtLimitParams {
  double pump_max_speed_rad_s = 6000.0 * 3.14159265358979323846 / 30.0;   ///< 6000 rpm
  double motor_max_speed_rad_s = 6000.0 * 3.14159265358979323846 / 30.0;  ///< 6000 rpm
  double max_pressure_Pa = 350e5;  ///< 350 bar peak (the working pressure is 206.8 bar)
};

/// Which limit set the ceiling.
enum class CvtLimit : unsigned char { none = 0, motor_speed, pump_speed, pressure };

/// The largest α̂m allowed, and why.
struct CvtCeiling {
  double alpha_max = 1.0;
  CvtLimit binding = CvtLimit::none;
};

/// The CVT's state at an operating point for a given α̂m (Eqs. 2.39, 2.61, 2.30).
struct CvtPoint {
  double motor_speed_rad_s = 0.0;   ///< ω2 = ξ2 ξd ωw (Eq. 2.61)
  double pump_speed_rad_s = 0.0;    ///< ωh = α̂m ξd ψ ωw / (ξr ξh) (Eq. 2.61)
  double pump_ratio_required = 0.0; ///< α̂p = (ψ α̂m + 1) 2|Tw| ξr ξh / (Vp P ξd) (Eq. 2.61)
  double pump_ratio = 0.0;          ///< min(α̂p, 1): the pump cannot stroke beyond full
  double pressure_Pa = 0.0;         ///< P while α̂p ≤ 1 (pressure control holds it), else P·α̂p
};

/// Evaluates the CVT at wheel speed `wheel_speed_rad_s`, drive torque per wheel `wheel_torque_Nm`
/// and motor ratio `alpha`. With no drive torque the CVT is unloaded: no pump flow, pressure held
/// at P. Cost: ~15 flops, 2 divides.
inline CvtPoint cvt_point(const hhv::model::Calibration<double>& cal, double wheel_speed_rad_s,
                          double wheel_torque_Nm, double alpha) {
  CvtPoint p;
  const double xi_d = cal.differential_ratio;
  const double xi_rh = cal.ring_ratio * cal.hydraulic_path_ratio;
  const double P = cal.working_pressure_Pa;
  p.motor_speed_rad_s = cal.cvt_to_spur_ratio * xi_d * wheel_speed_rad_s;  // Eq. 2.61
  p.pressure_Pa = P;
  if (wheel_torque_Nm <= 0.0) return p;
  const double psi = cal.cvt_to_spur_ratio * xi_d * P * cal.motor_max_displacement_m3_rad /
                     (2.0 * wheel_torque_Nm);                            // Eq. 2.39
  p.pump_speed_rad_s = alpha * (xi_d * psi * wheel_speed_rad_s) / xi_rh;  // Eq. 2.61
  p.pump_ratio_required = (psi * alpha + 1.0) * (2.0 * wheel_torque_Nm * xi_rh) /
                          (cal.pump_max_displacement_m3_rad * P * xi_d);  // Eq. 2.61
  p.pump_ratio = std::fmin(p.pump_ratio_required, 1.0);
  if (p.pump_ratio_required > 1.0) p.pressure_Pa = P * p.pump_ratio_required;
  return p;
}

/// The ceiling on α̂m at an operating point: 0 when the motor (which turns with the wheels,
/// Eq. 2.61) is over speed or there is no drive torque; else the largest α̂m ≤ 1 that keeps the
/// pump under its speed (ωh ∝ α̂m) and the pressure P·α̂p under max_pressure_Pa (α̂p is affine
/// in α̂m). At α̂m = 0 a pressure above the maximum cannot be relieved by the motor; the
/// ceiling is then 0 and `binding` says pressure. Cost: ~25 flops, 4 divides.
inline CvtCeiling cvt_ceiling(const hhv::model::Calibration<double>& cal,
                              const CvtLimitParams& limits, double wheel_speed_rad_s,
                              double wheel_torque_Nm) {
  CvtCeiling c;
  if (wheel_torque_Nm <= 0.0) return {0.0, CvtLimit::none};
  const double xi_d = cal.differential_ratio;
  const double xi_rh = cal.ring_ratio * cal.hydraulic_path_ratio;
  const double P = cal.working_pressure_Pa;
  const double motor_speed = cal.cvt_to_spur_ratio * xi_d * std::fabs(wheel_speed_rad_s);
  if (motor_speed > limits.motor_max_speed_rad_s) return {0.0, CvtLimit::motor_speed};
  const double psi = cal.cvt_to_spur_ratio * xi_d * P * cal.motor_max_displacement_m3_rad /
                     (2.0 * wheel_torque_Nm);  // Eq. 2.39
  const double pump_speed_per_alpha = xi_d * psi * std::fabs(wheel_speed_rad_s) / xi_rh;
  if (pump_speed_per_alpha * c.alpha_max > limits.pump_max_speed_rad_s) {
    c.alpha_max = limits.pump_max_speed_rad_s / pump_speed_per_alpha;
    c.binding = CvtLimit::pump_speed;
  }
  const double k = 2.0 * wheel_torque_Nm * xi_rh / (cal.pump_max_displacement_m3_rad * P * xi_d);
  const double ratio_cap = limits.max_pressure_Pa / P;  // α̂p may reach this before P_max
  if (k * (psi * c.alpha_max + 1.0) > ratio_cap) {
    const double a = (ratio_cap / k - 1.0) / psi;
    c.alpha_max = a > 0.0 ? a : 0.0;
    c.binding = CvtLimit::pressure;
  }
  return c;
}

}  // namespace hhv::plant
