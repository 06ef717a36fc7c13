// The driver who follows the drive cycle: feed-forward wheel torque from the cycle's speed and
// acceleration (Eq. 2.7) plus a PI on the speed error, saturated, with anti-windup; brakes below 0.
#pragma once
#include <algorithm>

#include "hhv/model/calibration.hpp"
#include "plant/cycle_reference.hpp"

namespace hhv::plant {

/// Driver parameters. Torques are per driven wheel (Eq. 2.7 is for one of the two rear wheels).
struct DriverParams {
  /// Proportional gain on the speed error, N·m per (m/s). With the Ranger's effective inertia per
  /// wheel ½mr²+J = 75.7 kg·m² it gives a 0.6 s speed-loop time constant (docs/plant.md).
  double kp_Nm_per_m_s = 400.0;
  /// Integral gain, N·m per m (of accumulated speed error).
  double ki_Nm_per_m = 200.0;
  /// The integral term never exceeds this magnitude, N·m (a second, hard anti-windup bound).
  double integral_limit_Nm = 600.0;
  /// Largest friction-brake torque per driven wheel, N·m: 2·1600/0.305 = 10.5 kN, ≈ 0.65 g on
  /// the effective mass m + 2J/r² = 1626.6 kg.
  double max_brake_torque_Nm = 1600.0;
  /// Brake torque held per wheel while the schedule stands still (keeps the vehicle at rest).
  double standstill_hold_torque_Nm = 300.0;
};

/// What the driver asks for in one internal step.
struct DriverOutput {
  double torque_request_Nm = 0.0;   ///< saturated request per wheel: > 0 drive, < 0 brake
  double unsaturated_request_Nm = 0.0;  ///< the same before the drive and brake limits
  double feedforward_Nm = 0.0;      ///< Eq. 2.7 at the reference speed and acceleration
  double speed_error_m_s = 0.0;     ///< reference minus actual speed
  bool saturated_high = false;      ///< the request was cut to the drive limit
  bool saturated_low = false;       ///< the request was cut to the brake limit
  bool holding = false;             ///< standstill hold (schedule at rest)
};

/// PI driver with feed-forward. State: the integral term (N·m). Deterministic, no allocation.
class Driver {
 public:
  /// `model` supplies Eq. 2.7's vehicle constants for the feed-forward. Costs nothing.
  Driver(const DriverParams& params, const hhv::model::Calibration<double>& model);

  /// One step of `dt_s`: reference `ref`, measured vehicle speed, and the largest drive torque
  /// per wheel the powertrain can deliver now (≥ 0). Returns the saturated request.
  /// Anti-windup: the integral only grows while the output is not saturated in the direction of
  /// the error (conditional integration), and it is bounded by integral_limit_Nm.
  /// Cost: ~20 flops (Eq. 2.7's coefficients are precomputed), no divide.
  DriverOutput step(double dt_s, const CycleSample& ref, double vehicle_speed_m_s,
                    double max_drive_torque_Nm);

  /// The integral term, N·m. Costs O(1).
  double integral_Nm() const { return integral_Nm_; }

  /// Parameters in use. Costs O(1).
  const DriverParams& params() const { return params_; }

  /// Eq. 2.7 at a speed and acceleration with the precomputed coefficients, N·m per wheel.
  /// Equals hhv::model::wheel_torque_Nm up to rounding. Costs 4 flops.
  double feedforward_Nm(double speed_m_s, double accel_m_s2) const {
    return inertia_Nm_per_m_s2_ * accel_m_s2 + drag_Nm_per_m2_s2_ * speed_m_s * speed_m_s + road_Nm_;
  }

 private:
  DriverParams params_;
  // Eq. 2.7 as Tw = inertia·a + drag·v² + road, per wheel.
  double inertia_Nm_per_m_s2_;  ///< (½ m r² + J)/r
  double drag_Nm_per_m2_s2_;    ///< ¼ ρ Cd Ad r
  double road_Nm_;              ///< ½ m g r (Cr + sin β)
  double integral_Nm_ = 0.0;
};

// Inline: it runs every internal step.
inline DriverOutput Driver::step(double dt_s, const CycleSample& ref, double vehicle_speed_m_s,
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
    out.unsaturated_request_Nm = out.torque_request_Nm;
    return out;
  }

  out.feedforward_Nm = feedforward_Nm(ref.speed_m_s, ref.accel_m_s2);  // Eq. 2.7
  const double unsaturated =
      out.feedforward_Nm + params_.kp_Nm_per_m_s * out.speed_error_m_s + integral_Nm_;
  double request = unsaturated;
  out.unsaturated_request_Nm = unsaturated;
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
