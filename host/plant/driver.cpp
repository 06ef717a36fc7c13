// The cycle-following driver: feed-forward from Eq. 2.7 at the reference, PI on the speed error,
// saturation at the drive and brake limits with conditional-integration anti-windup.
#include "plant/driver.hpp"

#include <algorithm>
#include <cmath>

namespace hhv::plant {

Driver::Driver(const DriverParams& params, const hhv::model::Calibration<double>& model)
    : params_(params),
      inertia_Nm_per_m_s2_((0.5 * model.vehicle_mass_kg * model.wheel_radius_m * model.wheel_radius_m +
                            model.wheel_inertia_kg_m2) /
                           model.wheel_radius_m),  // Eq. 2.7 with ω̇w = a/r (Eq. 2.6)
      drag_Nm_per_m2_s2_(0.25 * model.air_density_kg_m3 * model.drag_coefficient *
                         model.frontal_area_m2 * model.wheel_radius_m),  // Eq. 2.7, ωw = v/r
      road_Nm_(0.5 * model.vehicle_mass_kg * model.gravity_m_s2 * model.wheel_radius_m *
               (model.rolling_resistance_coefficient + std::sin(model.road_incline_rad))) {}

DriverOutput Driver::step(double dt_s, const CycleSample& ref, double vehicle_speed_m_s,
                          double max_drive_torque_Nm) {
  DriverOutput out;
  out.speed_error_m_s = ref.speed_m_s - vehicle_speed_m_s;
  const double upper = std::max(0.0, max_drive_torque_Nm);
  const double lower = -params_.max_brake_torque_Nm;

  if (ref.speed_m_s <= 0.0 && ref.accel_m_s2 <= 0.0) {
    // The schedule stands still: hold the vehicle on the brakes and forget the integral, so a
    // stop never carries windup into the next launch.
    integral_Nm_ = 0.0;
    out.holding = true;
    out.torque_request_Nm = std::max(lower, -params_.standstill_hold_torque_Nm);
    return out;
  }

  out.feedforward_Nm = feedforward_Nm(ref.speed_m_s, ref.accel_m_s2);  // Eq. 2.7
  const double unsaturated =
      out.feedforward_Nm + params_.kp_Nm_per_m_s * out.speed_error_m_s + integral_Nm_;
  double request = unsaturated;
  if (request > upper) {
    request = upper;
    out.saturated_high = true;
  } else if (request < lower) {
    request = lower;
    out.saturated_low = true;
  }
  // Conditional integration: no integration that would push further into saturation.
  const bool winding_up = (out.saturated_high && out.speed_error_m_s > 0.0) ||
                          (out.saturated_low && out.speed_error_m_s < 0.0);
  if (!winding_up) {
    integral_Nm_ += params_.ki_Nm_per_m * out.speed_error_m_s * dt_s;
    integral_Nm_ = std::clamp(integral_Nm_, -params_.integral_limit_Nm, params_.integral_limit_Nm);
  }
  out.torque_request_Nm = request;
  return out;
}

}  // namespace hhv::plant
