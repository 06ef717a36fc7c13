// Longitudinal vehicle dynamics: wheel speed and the torque one driven rear wheel must deliver
// to follow a speed and acceleration (Eqs. 2.1–2.7, Table 3-1). Pure functions, O(1).
#pragma once
#include <cmath>

#include "calibration.hpp"

namespace hhv::model {

/// Wheel angular speed from vehicle speed, ωw = vx / r (Eq. 2.6). Returns rad/s.
template <typename Real>
Real wheel_speed_rad_s(const Calibration<Real>& cal, Real vehicle_speed_m_s) {
  return vehicle_speed_m_s / cal.wheel_radius_m;  // Eq. 2.6
}

/// Aerodynamic drag Fd = ½ ρ Cd Ad vx² (Eq. 2.4). Returns N (always ≥ 0, opposes motion).
template <typename Real>
Real aerodynamic_drag_N(const Calibration<Real>& cal, Real vehicle_speed_m_s) {
  return Real(0.5) * cal.air_density_kg_m3 * cal.drag_coefficient * cal.frontal_area_m2 *
         vehicle_speed_m_s * vehicle_speed_m_s;  // Eq. 2.4
}

/// Rolling resistance Fr = Cr m g (Eq. 2.5). Returns N.
template <typename Real>
Real rolling_resistance_N(const Calibration<Real>& cal) {
  return cal.rolling_resistance_coefficient * cal.vehicle_mass_kg * cal.gravity_m_s2;  // Eq. 2.5
}

/// Torque on one of the two driven rear wheels (l = 1 axle, n = 2 wheels):
/// Tw = (½ m r² + J) ω̇w + ¼ ρ Cd Ad r³ ωw² + ½ m g r (Cr + sin β)   (Eq. 2.7).
/// Returns N·m; negative when the vehicle decelerates faster than the road load.
template <typename Real>
Real wheel_torque_Nm(const Calibration<Real>& cal, Real vehicle_speed_m_s,
                     Real vehicle_accel_m_s2) {
  const Real r = cal.wheel_radius_m;
  const Real omega_w = vehicle_speed_m_s / r;       // Eq. 2.6
  const Real omega_dot_w = vehicle_accel_m_s2 / r;  // Eq. 2.6
  return (Real(0.5) * cal.vehicle_mass_kg * r * r + cal.wheel_inertia_kg_m2) * omega_dot_w +
         Real(0.25) * cal.air_density_kg_m3 * cal.drag_coefficient * cal.frontal_area_m2 * r * r *
             r * omega_w * omega_w +
         Real(0.5) * cal.vehicle_mass_kg * cal.gravity_m_s2 * r *
             (cal.rolling_resistance_coefficient + std::sin(cal.road_incline_rad));  // Eq. 2.7
}

}  // namespace hhv::model
