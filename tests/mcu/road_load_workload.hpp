// Stand-in workload for `eval` records while hhv/model/model.hpp is not there yet: the wheel
// torque and speed of the thesis' vehicle dynamics (Eqs. 2.6-2.7) for the Ranger of Table 3-1.
#pragma once
#include <cmath>

#include "line_writer.hpp"
#include "vector_record.hpp"

namespace hhv::mcu {

/// Per-tire road load of one eval record. The motor displacement ratio is not used.
template <typename Real>
struct RoadLoad {
  Real wheel_speed_rad_s;
  Real wheel_accel_rad_s2;
  Real wheel_torque_Nm;
  Real wheel_power_W;
};

/// Evaluates the per-tire road load for each `eval` record and prints
/// `t_us eval wheel_speed_rad_s=… wheel_accel_rad_s2=… wheel_torque_Nm=… wheel_power_W=…`.
/// No state.
template <typename Real>
class RoadLoadWorkload {
 public:
  /// Name printed in the output header.
  static constexpr const char* kName = "road-load";

  /// Computes the road load of one record. Costs O(1): a sine and a dozen flops.
  RoadLoad<Real> evaluate(const Record<Real>& record) const noexcept {
    const Real m = Real(1347.1), r = Real(0.305), j = Real(13);     // Table 3-1
    const Real cd = Real(0.4), area = Real(2), cr = Real(0.01);     // Table 3-1
    const Real rho = Real(1.2041), g = Real(9.81), beta = Real(0);  // Section 3.2
    RoadLoad<Real> out{};
    out.wheel_speed_rad_s = record.vehicle_speed_m_s / r;   // Eq. 2.6
    out.wheel_accel_rad_s2 = record.vehicle_accel_m_s2 / r; // Eq. 2.6
    const Real omega = out.wheel_speed_rad_s;
    out.wheel_torque_Nm = (Real(0.5) * m * r * r + j) * out.wheel_accel_rad_s2 +  // Eq. 2.7
                          Real(0.25) * rho * cd * area * r * r * r * omega * omega +
                          Real(0.5) * m * g * r * (cr + std::sin(beta));
    out.wheel_power_W = out.wheel_torque_Nm * omega;
    return out;
  }

  /// Appends the record's output line (without its end) to `out`. Costs O(1).
  void print(const Record<Real>& record, const RoadLoad<Real>& result,
             LineWriter& out) const noexcept {
    out.integer(record.t_us)
        .text(" eval wheel_speed_rad_s=").real(result.wheel_speed_rad_s)
        .text(" wheel_accel_rad_s2=").real(result.wheel_accel_rad_s2)
        .text(" wheel_torque_Nm=").real(result.wheel_torque_Nm)
        .text(" wheel_power_W=").real(result.wheel_power_W);
  }
};

}  // namespace hhv::mcu
