// Every tunable value of the drivetrain controller, with documented defaults: the model, the step,
// input timeouts, recovery, rate limits, hysteresis, activation thresholds, algorithm selection.
#pragma once
#include <cstdint>

#include "hhv/control/energy_management.hpp"
#include "hhv/model/calibration.hpp"
#include "hhv/model/cvt_limits.hpp"
#include "hhv/model/optimiser.hpp"

namespace hhv::control {

/// Which α̂m choice runs each step.
enum class Algorithm : std::uint8_t {
  optimal = 0,  ///< hhv::model::optimise_at_wheel: bounded grid + golden search (≈ 26 evaluations)
  thesis = 1,   ///< hhv::model::thesis_choice_at_wheel: Appendix C, 11 fzero runs (for comparison)
};

/// Name of an algorithm ("optimal", "thesis"). Returns a static string. Cost: one switch.
constexpr const char* to_string(Algorithm algorithm) noexcept {
  switch (algorithm) {
    case Algorithm::optimal: return "optimal";
    case Algorithm::thesis: return "thesis";
  }
  return "?";
}

/// Timeouts of the five inputs in microseconds, indexed by index_of(InputId). Default: three DBC
/// cycle times (GenMsgCycleTime = 10 ms for every plant message), i.e. 30 ms; an input whose
/// latest valid frame is older than its timeout is lost.
struct InputTimeouts {
  std::uint64_t timeout_us[5] = {30000, 30000, 30000, 30000, 30000};
};

/// The controller's calibration. A plain aggregate; copy it at will. Costs nothing at run time.
/// controller.hpp's validate() says which field is out of its documented range.
template <typename Real>
struct ControllerCalibration {
  /// The thesis model the optimiser maximises (Ranger 1997 defaults, Appendix A).
  hhv::model::Calibration<Real> model{};
  /// Fixed control step (s); the rate limits integrate over it. Must be > 0. Default 10 ms.
  Real step_period_s = Real(0.01);
  /// Which choice of α̂m runs each step. Default: the project's optimiser.
  Algorithm algorithm = Algorithm::optimal;
  /// Settings of optimise_at_wheel (1 + 8 + 16 + 2 = 27 evaluations by default).
  hhv::model::OptimiserSettings optimiser{};
  /// The CVT's physical limits (pump and motor speed, pressure), which the thesis' model lacks:
  /// the optimum is held to the largest α̂m they allow. Values: the plant's units (6000 rpm,
  /// 350 bar); off by default, the thesis' unlimited CVT (`enabled = true` to use them).
  hhv::model::CvtLimits<Real> cvt_limits{};
  /// Per-input timeouts (default 3 × 10 ms). Each must be > 0.
  InputTimeouts timeouts{};
  /// DEGRADED → STANDBY after this many consecutive steps in which every input is valid.
  /// Default 10 (100 ms at 10 ms). Must be ≥ 1.
  std::uint32_t recovery_good_steps = 10;
  /// Largest change of the α̂m command per second in STANDBY/ACTIVE (1/s). Default 20/s: the
  /// full stroke 0 → 1 takes 50 ms (5 steps), no step command; between the ends the model's Η
  /// has a deep valley, so a slower ramp costs fuel (the plant's servo slews at 5/s anyway;
  /// docs/controller.md has the closed-loop figures). Must be > 0.
  Real rate_limit_per_s = Real(20);
  /// Rate at which the command ramps to 0 in DEGRADED (1/s). Default 10/s (0.1 s from 1 to 0,
  /// the conventional vehicle by design, Eq. 2.38). Must be > 0.
  Real degraded_ramp_per_s = Real(10);
  /// Hysteresis on the predicted gain Η(α̂m*) − Η(0): the CVT engages when the gain exceeds
  /// engage_gain and disengages when it falls below release_gain. Defaults 0.002 and 0.0005
  /// (0.2 and 0.05 efficiency points; the model's gains are mostly 0.1–3 points).
  /// Need 0 ≤ release_gain ≤ engage_gain.
  Real engage_gain = Real(0.002);
  Real release_gain = Real(0.0005);
  /// While engaged, the target α̂m follows the optimum only when it moves by more than this
  /// (against chatter from a flat objective). Default 0 (off): the optimum moves smoothly
  /// inside (0, 1) and a deadband makes the command path-dependent, so that the float ECU and
  /// the double host could differ by up to the deadband. Need 0 ≤ target_deadband < 1.
  Real target_deadband = Real(0);
  /// Activation: the CVT may engage only while the wheel speed exceeds this (rad/s). Default
  /// 0.5 rad/s (0.15 m/s at r = 0.305 m). Must be ≥ 0.
  Real min_wheel_speed_rad_s = Real(0.5);
  /// Activation: ... and the wheel torque demand per wheel exceeds this (N·m). Default 1 N·m
  /// (the thesis: α̂m = 0 when stationary or decelerating). Must be ≥ 0; keeps ψ (Eq. 2.39) finite.
  Real min_wheel_torque_Nm = Real(1);
  /// The accumulator mode (issue 9, docs/accumulator.md): PLANT_ACCUM is supervised and the
  /// energy management's signed α̂m replaces the optimiser's. Off by default.
  AccumulatorCalibration<Real> accumulator{};
};

}  // namespace hhv::control
