// The plant's view of the hydraulic CVT's physical limits (pump and motor maximum speed, maximum
// pressure): the ceiling on α̂m from the model's cvt_ceiling, the pump stroke and pressure.
#pragma once
#include <cmath>

#include "hhv/model/calibration.hpp"
#include "hhv/model/cvt_limits.hpp"

namespace hhv::plant {

/// Limits of the ~20 cm³/rev axial-piston units (assumed catalogue-class values, docs/plant.md),
/// always in force in the plant. Defaults: the model's (hhv::model::CvtLimits, the one source).
struct CvtLimitParams {
  double pump_max_speed_rad_s = hhv::model::CvtLimits<double>{}.pump_max_speed_rad_s;  ///< 6000 rpm
  double motor_max_speed_rad_s = hhv::model::CvtLimits<double>{}.motor_max_speed_rad_s;  ///< 6000 rpm
  /// 350 bar peak (the working pressure is 206.8 bar)
  double max_pressure_Pa = hhv::model::CvtLimits<double>{}.max_pressure_Pa;

  /// These limits as the model's, switched on (what cvt_ceiling takes). Costs O(1).
  hhv::model::CvtLimits<double> model_limits() const {
    hhv::model::CvtLimits<double> m{};
    m.enabled = true;
    m.pump_max_speed_rad_s = pump_max_speed_rad_s;
    m.motor_max_speed_rad_s = motor_max_speed_rad_s;
    m.max_pressure_Pa = max_pressure_Pa;
    return m;
  }
};

/// Which limit set the ceiling (the model's enum).
using CvtLimit = hhv::model::CvtLimit;

/// The largest α̂m allowed, and why (the model's result type).
using CvtCeiling = hhv::model::CvtCeiling<double>;

/// The CVT's state at an operating point for a given α̂m (Eqs. 2.39, 2.61, 2.30).
struct CvtPoint {
  double motor_speed_rad_s = 0.0;   ///< ω2 = ξ2 ξd ωw (Eq. 2.61)
  double pump_speed_rad_s = 0.0;    ///< ωh = α̂m ξd ψ ωw / (ξr ξh) (Eq. 2.61)
  double pump_ratio_required = 0.0; ///< α̂p = (ψ α̂m + 1) 2|Tw| ξr ξh / (Vp P ξd) (Eq. 2.61)
  double pump_ratio = 0.0;          ///< min(α̂p, 1): the pump cannot stroke beyond full
  double pressure_Pa = 0.0;         ///< P while α̂p ≤ 1 (pressure control holds it), else P·α̂p
};

/// The CVT's kinematics with the calibration's constants folded once (a point costs at most one
/// divide), and its limits as the model computes them (hhv::model::cvt_ceiling).
class CvtLimiter {
 public:
  /// Folds the constants of Eqs. 2.39 and 2.61 and keeps a copy of `cal` for the ceiling.
  /// Costs ~15 flops and a copy of the calibration.
  CvtLimiter(const hhv::model::Calibration<double>& cal, const CvtLimitParams& limits)
      : limits_(limits),
        model_cal_(cal),
        model_limits_(limits.model_limits()),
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

  /// The ceiling on α̂m at an operating point and the limit that set it, from the model's
  /// cvt_ceiling (the computation the controller uses too): 1 (none) without drive torque — the
  /// CVT then carries no power whatever α̂m is, so the swashplate may keep its position; 0 when
  /// the motor (which turns with the wheels, Eq. 2.61) is over speed; else the largest α̂m ≤ 1
  /// that keeps the pump under its speed (ωh ∝ α̂m) and the pressure P·α̂p under max_pressure_Pa
  /// (α̂p is affine in α̂m). When even α̂m = 0 needs more than the maximum pressure the ceiling
  /// is 0 and `binding` says pressure. Cost: that of hhv::model::cvt_ceiling (~20 flops, at
  /// most 7 divides).
  CvtCeiling ceiling(double wheel_speed_rad_s, double wheel_torque_Nm) const {
    return hhv::model::cvt_ceiling(model_cal_, model_limits_, wheel_speed_rad_s, wheel_torque_Nm);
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
  hhv::model::Calibration<double> model_cal_;
  hhv::model::CvtLimits<double> model_limits_;
  double working_pressure_Pa_;
  double motor_speed_per_wheel_;
  double psi_times_torque_Nm_;
  double pump_speed_factor_;
  double pump_ratio_per_Nm_;
  double pressure_ratio_cap_;
};

}  // namespace hhv::plant
