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

/// The CVT's kinematics and limits with the calibration's constants folded once, so that an
/// evaluation costs at most one divide.
class CvtLimiter {
 public:
  /// Folds the constants of Eqs. 2.39 and 2.61. Costs ~15 flops.
  CvtLimiter(const hhv::model::Calibration<double>& cal, const CvtLimitParams& limits)
      : limits_(limits),
        working_pressure_Pa_(cal.working_pressure_Pa),
        motor_speed_per_wheel_(cal.cvt_to_spur_ratio * cal.differential_ratio),  // Eq. 2.61
        psi_times_torque_Nm_(cal.cvt_to_spur_ratio * cal.differential_ratio *
                             cal.working_pressure_Pa * cal.motor_max_displacement_m3_rad /
                             2.0),  // Eq. 2.39: ψ = this / Tw
        pump_speed_factor_(cal.differential_ratio /
                           (cal.ring_ratio * cal.hydraulic_path_ratio)),  // Eq. 2.61
        pump_ratio_per_Nm_(2.0 * cal.ring_ratio * cal.hydraulic_path_ratio /
                           (cal.pump_max_displacement_m3_rad * cal.working_pressure_Pa *
                            cal.differential_ratio)),  // Eq. 2.61
        pressure_ratio_cap_(limits.max_pressure_Pa / cal.working_pressure_Pa) {}

  /// Evaluates the CVT at wheel speed `wheel_speed_rad_s`, drive torque per wheel
  /// `wheel_torque_Nm` and motor ratio `alpha`. With no drive torque the CVT is unloaded: no pump
  /// stroke, pressure held at P. Cost: ~12 flops, one divide when alpha > 0.
  CvtPoint point(double wheel_speed_rad_s, double wheel_torque_Nm, double alpha) const {
    CvtPoint p;
    p.motor_speed_rad_s = motor_speed_per_wheel_ * wheel_speed_rad_s;  // Eq. 2.61
    p.pressure_Pa = working_pressure_Pa_;
    if (!(wheel_torque_Nm > 0.0)) return p;
    // α̂p = (ψ α̂m + 1)·2Tw ξr ξh/(Vp P ξd) = (ψ Tw α̂m + Tw)·pump_ratio_per_Nm (Eq. 2.61)
    p.pump_ratio_required = (psi_times_torque_Nm_ * alpha + wheel_torque_Nm) * pump_ratio_per_Nm_;
    if (alpha > 0.0) {
      const double psi = psi_times_torque_Nm_ / wheel_torque_Nm;                   // Eq. 2.39
      p.pump_speed_rad_s = alpha * pump_speed_factor_ * psi * wheel_speed_rad_s;  // Eq. 2.61
    }
    p.pump_ratio = p.pump_ratio_required < 1.0 ? p.pump_ratio_required : 1.0;
    if (p.pump_ratio_required > 1.0) p.pressure_Pa = working_pressure_Pa_ * p.pump_ratio_required;
    return p;
  }

  /// The ceiling on α̂m at an operating point: 1 (none) without drive torque — the CVT then
  /// carries no power whatever α̂m is, so the swashplate may keep its position; 0 when the
  /// motor (which turns with the wheels, Eq. 2.61) is over speed; else the largest α̂m ≤ 1 that keeps
  /// the pump under its speed (ωh ∝ α̂m) and the pressure P·α̂p under max_pressure_Pa (α̂p is
  /// affine in α̂m). When even α̂m = 0 needs more than the maximum pressure the ceiling is 0 and
  /// `binding` says pressure. Cost: ~15 flops, at most 3 divides.
  CvtCeiling ceiling(double wheel_speed_rad_s, double wheel_torque_Nm) const {
    CvtCeiling c;
    if (!(wheel_torque_Nm > 0.0)) return {1.0, CvtLimit::none};
    const double w = std::fabs(wheel_speed_rad_s);
    if (motor_speed_per_wheel_ * w > limits_.motor_max_speed_rad_s) {
      return {0.0, CvtLimit::motor_speed};
    }
    const double psi = psi_times_torque_Nm_ / wheel_torque_Nm;  // Eq. 2.39
    const double pump_speed_per_alpha = pump_speed_factor_ * psi * w;  // Eq. 2.61
    if (pump_speed_per_alpha > limits_.pump_max_speed_rad_s) {
      c.alpha_max = limits_.pump_max_speed_rad_s / pump_speed_per_alpha;
      c.binding = CvtLimit::pump_speed;
    }
    const double k = wheel_torque_Nm * pump_ratio_per_Nm_;  // α̂p at α̂m = 0
    if (k * (psi * c.alpha_max + 1.0) > pressure_ratio_cap_) {
      const double a = (pressure_ratio_cap_ / k - 1.0) / psi;
      c.alpha_max = a > 0.0 ? a : 0.0;
      c.binding = CvtLimit::pressure;
    }
    return c;
  }

  /// True when the pressure P·α̂p at this point exceeds max_pressure_Pa (Eq. 2.61).
  /// Cost: 3 flops.
  bool over_pressure(double wheel_torque_Nm, double alpha) const {
    return wheel_torque_Nm > 0.0 &&
           (psi_times_torque_Nm_ * alpha + wheel_torque_Nm) * pump_ratio_per_Nm_ > pressure_ratio_cap_;
  }

  /// The limits in use. Costs O(1).
  const CvtLimitParams& limits() const { return limits_; }

 private:
  CvtLimitParams limits_;
  double working_pressure_Pa_;
  double motor_speed_per_wheel_;
  double psi_times_torque_Nm_;
  double pump_speed_factor_;
  double pump_ratio_per_Nm_;
  double pressure_ratio_cap_;
};

}  // namespace hhv::plant
