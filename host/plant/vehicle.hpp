// Longitudinal vehicle dynamics: the vehicle's position and speed driven by the two rear wheels'
// torque against aerodynamic drag, rolling resistance, grade and friction brakes (Eqs. 2.1–2.7).
#pragma once
#include <cmath>

#include <Eigen/Core>

#include "hhv/model/calibration.hpp"

namespace hhv::plant {

/// The vehicle constants of Eq. 2.7 (Table 3-1), derived once from the model's calibration.
struct VehicleParams {
  double wheel_radius_m = 0.305;
  double effective_mass_kg = 0.0;   ///< m + 2J/r²: Eq. 2.7 summed over the two driven wheels
  double drag_factor_kg_m = 0.0;    ///< ½ ρ Cd Ad (Eq. 2.4)
  double rolling_force_N = 0.0;     ///< Cr m g (Eq. 2.5)
  double grade_force_N = 0.0;       ///< m g sin β (Eq. 2.7)
  double inverse_effective_mass_per_kg = 0.0;  ///< 1/(m + 2J/r²)
  double inverse_wheel_radius_per_m = 0.0;     ///< 1/r

  /// Derives the constants from the model's calibration. Costs one sin().
  static VehicleParams from(const hhv::model::Calibration<double>& cal) {
    VehicleParams p;
    const double r = cal.wheel_radius_m;
    p.wheel_radius_m = r;
    p.effective_mass_kg = cal.vehicle_mass_kg + 2.0 * cal.wheel_inertia_kg_m2 / (r * r);  // Eq. 2.7
    p.drag_factor_kg_m =
        0.5 * cal.air_density_kg_m3 * cal.drag_coefficient * cal.frontal_area_m2;  // Eq. 2.4
    p.rolling_force_N =
        cal.rolling_resistance_coefficient * cal.vehicle_mass_kg * cal.gravity_m_s2;  // Eq. 2.5
    p.grade_force_N = cal.vehicle_mass_kg * cal.gravity_m_s2 * std::sin(cal.road_incline_rad);
    p.inverse_effective_mass_per_kg = 1.0 / p.effective_mass_kg;
    p.inverse_wheel_radius_per_m = 1.0 / r;
    return p;
  }
};

/// Work done on the vehicle during one step, J (every term ≥ 0 except grade, which is negative
/// downhill). drive = aero + rolling + brake + grade + Δ(kinetic energy) holds exactly, up to
/// rounding, because each force is applied over the step's mean speed.
struct VehicleStepWork {
  double drive_J = 0.0;
  double aero_J = 0.0;
  double rolling_J = 0.0;
  double brake_J = 0.0;
  double grade_J = 0.0;
};

/// Result of one step.
struct VehicleStep {
  double mean_speed_m_s = 0.0;  ///< (v0 + v1)/2, the speed the powertrain sees during the step
  double end_speed_m_s = 0.0;   ///< v1
  VehicleStepWork work;
};

/// The vehicle: state q = [position m, speed m/s] (Eigen fixed-size, no allocation).
/// Integration: forces from the state at the start of the step (explicit), speed updated with
/// them, position and every force's work with the step's mean speed (trapezoid). Rolling
/// resistance and the brakes are Coulomb forces: they stop the vehicle but never push it
/// backwards; a vehicle at rest stays at rest until the drive exceeds them (static friction).
/// The vehicle never rolls backwards (v ≥ 0).
class Vehicle {
 public:
  /// Starts at rest at position 0. Costs nothing.
  explicit Vehicle(const VehicleParams& params) : params_(params) { q_.setZero(); }

  /// Advances by `dt_s` with a drive torque (≥ 0) and a brake torque (≥ 0), both per driven wheel
  /// (Eq. 2.7 is per wheel; the axle carries two). Returns the mean speed, acceleration and work.
  /// Cost: ~25 flops; divides only when the vehicle stops within the step.
  VehicleStep step(double dt_s, double drive_torque_per_wheel_Nm, double brake_torque_per_wheel_Nm) {
    const double inv_r = params_.inverse_wheel_radius_per_m;
    const double m = params_.effective_mass_kg;
    const double inv_m = params_.inverse_effective_mass_per_kg;
    const double v0 = q_(1);
    const double f_drive = 2.0 * drive_torque_per_wheel_Nm * inv_r;
    const double f_aero = params_.drag_factor_kg_m * v0 * v0;  // Eq. 2.4 (v ≥ 0)
    const double f_grade = params_.grade_force_N;
    double f_roll = params_.rolling_force_N;
    double f_brake = 2.0 * brake_torque_per_wheel_Nm * inv_r;
    double v1 = 0.0;
    if (v0 > 0.0) {
      v1 = v0 + (f_drive - f_aero - f_grade - f_roll - f_brake) * inv_m * dt_s;  // Eq. 2.7
      if (v1 < 0.0) {
        // Stops within the step: the Coulomb forces only do the work that ends the motion.
        const double needed = f_drive - f_aero - f_grade + m * v0 / dt_s;
        const double available = f_roll + f_brake;
        // (Only an uphill grade can make `needed` negative; the vehicle then just stops.)
        double scale = available > 0.0 ? needed / available : 0.0;
        scale = scale < 0.0 ? 0.0 : (scale > 1.0 ? 1.0 : scale);
        f_roll *= scale;
        f_brake *= scale;
        v1 = 0.0;
      }
    } else {
      const double pushing = f_drive - f_grade;
      if (pushing > f_roll + f_brake) {
        v1 = (pushing - f_roll - f_brake) * inv_m * dt_s;  // breakaway
      } else {
        f_roll = f_brake = 0.0;  // static: held at rest, no work
        v1 = 0.0;
      }
    }
    VehicleStep out;
    out.mean_speed_m_s = 0.5 * (v0 + v1);
    out.end_speed_m_s = v1;
    const double ds = out.mean_speed_m_s * dt_s;
    out.work.drive_J = f_drive * ds;
    out.work.aero_J = f_aero * ds;
    out.work.rolling_J = f_roll * ds;
    out.work.brake_J = f_brake * ds;
    out.work.grade_J = f_grade * ds;
    q_ += Eigen::Vector2d(ds, v1 - v0);
    q_(1) = v1;  // exact, also when the vehicle stopped
    return out;
  }

  /// Vehicle speed, m/s. Costs O(1).
  double speed_m_s() const { return q_(1); }
  /// Rear wheel speed ωw = vx / r (Eq. 2.6), rad/s. Costs one multiply.
  double wheel_speed_rad_s() const { return q_(1) * params_.inverse_wheel_radius_per_m; }
  /// Distance travelled, m. Costs O(1).
  double position_m() const { return q_(0); }
  /// Kinetic energy of the body and the two wheels, ½ (m + 2J/r²) v², J. Costs 3 flops.
  double kinetic_energy_J() const { return 0.5 * params_.effective_mass_kg * q_(1) * q_(1); }
  /// Sets the speed (tests, warm starts). Costs O(1).
  void set_speed(double speed_m_s) { q_(1) = speed_m_s; }
  /// The constants in use. Costs O(1).
  const VehicleParams& params() const { return params_; }

 private:
  VehicleParams params_;
  Eigen::Vector2d q_;  ///< [position m, speed m/s]
};

}  // namespace hhv::plant
