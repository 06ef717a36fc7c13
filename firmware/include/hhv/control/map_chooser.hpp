// Stage 3 of the core in map mode (Algorithm::map): α̂m from the offline calibration maps,
// checked by one model evaluation, a known-feasible fallback, and its prediction; ≤ 2 evaluations.
#pragma once

#include "hhv/control/calibration.hpp"
#include "hhv/control/command_shaper.hpp"
#include "hhv/control/map_table.hpp"
#include "hhv/control/signals.hpp"
#include "hhv/model/cvt_limits.hpp"
#include "hhv/model/gear_schedule.hpp"
#include "hhv/model/objective.hpp"

namespace hhv::control {

/// Most model evaluations map mode spends in one step, the prediction included.
inline constexpr int kMapModeMaxEvaluations = 2;

/// What the map mode chose at one operating point, with the evaluations it made.
template <typename Real>
struct MapChoice {
  Real motor_displacement_ratio = Real(0);  ///< α̂m chosen (0 = conventional vehicle)
  bool chosen_known = false;     ///< the chosen α̂m was evaluated this step
  bool chosen_feasible = false;  ///< … and satisfies g1–g3 (Eqs. 3.7, 3.8)
  Real chosen_efficiency = Real(0);  ///< Η at the chosen α̂m (Eq. 2.54), when known
  bool conventional_known = false;     ///< α̂m = 0 was evaluated this step
  bool conventional_feasible = false;  ///< … and satisfies g1–g3
  Real conventional_efficiency = Real(0);  ///< Η at α̂m = 0 (Eq. 2.54), when known
  bool used_fallback = false;    ///< the candidate was infeasible: the cell's fallback was taken
  int evaluations = 0;           ///< model evaluations spent (≤ kMapModeMaxEvaluations)
};

/// The map-mode choice at a wheel operating point (gear 1..5): the map's candidate α̂c (held
/// under the CVT ceiling `ceiling`) is evaluated once; if it satisfies g1–g3 (Eqs. 3.7–3.8), α̂m
/// = 0 is evaluated too and the better of the two in Η (Eq. 2.54) is chosen, α̂c only when
/// strictly better or when α̂m = 0 is infeasible. If α̂c is infeasible the cell's fallback α̂f
/// is evaluated instead (α̂f = 0: the conventional vehicle; α̂f > 0 only in cells where the
/// generator found α̂m = 0 infeasible, so that α̂m = 0 is then not evaluated); an infeasible
/// fallback leaves α̂m = 0. With α̂c = 0, α̂m = 0 is evaluated, and if it is infeasible the
/// fallback. Returns the choice. Cost: one map_lookup and at most 2 evaluate_at_wheel
/// (≈ 2 × (4 exp/sqrt pairs + 80 flops)).
template <typename Real>
MapChoice<Real> choose_from_map(const hhv::model::Calibration<Real>& cal,
                                const hhv::model::BsfcPolynomial<Real>& bsfc,
                                const AlphaMap& map, int gear, Real wheel_speed_rad_s,
                                Real wheel_torque_Nm, Real ceiling) noexcept {
  MapChoice<Real> ch{};
  const MapPoint<Real> p = map_lookup(map, gear, wheel_speed_rad_s, wheel_torque_Nm);
  const Real xi = hhv::model::gear_ratio(cal, gear);
  Real candidate = p.candidate < ceiling ? p.candidate : ceiling;
  Real fallback = p.fallback < ceiling ? p.fallback : ceiling;
  if (!(candidate > Real(0))) candidate = Real(0);
  if (!(fallback > Real(0))) fallback = Real(0);
  auto evaluate = [&](Real alpha) {
    ++ch.evaluations;
    return hhv::model::evaluate_at_wheel(cal, bsfc, wheel_speed_rad_s, wheel_torque_Nm, xi,
                                         alpha);
  };
  auto take_conventional = [&](const hhv::model::Evaluation<Real>& e) {
    ch.conventional_known = true;
    ch.conventional_feasible = e.engine_feasible();
    ch.conventional_efficiency = e.overall_efficiency;
  };
  auto choose = [&](Real alpha, const hhv::model::Evaluation<Real>& e) {
    ch.motor_displacement_ratio = alpha;
    ch.chosen_known = true;
    ch.chosen_feasible = e.engine_feasible();
    ch.chosen_efficiency = e.overall_efficiency;
  };
  // The fallback when α̂m = 0 has not been evaluated (α̂f > 0) or has been and is infeasible.
  auto try_fallback = [&]() {
    ch.used_fallback = true;
    const hhv::model::Evaluation<Real> e = evaluate(fallback);
    if (fallback > Real(0)) {
      if (e.engine_feasible()) {
        choose(fallback, e);
      }  // else: α̂m = 0, not evaluated (chosen_known stays false: CONSTRAINT)
    } else {
      take_conventional(e);
      choose(Real(0), e);
    }
  };
  if (candidate > Real(0)) {
    const hhv::model::Evaluation<Real> at_candidate = evaluate(candidate);
    if (at_candidate.engine_feasible()) {
      const hhv::model::Evaluation<Real> at_zero = evaluate(Real(0));
      take_conventional(at_zero);
      const bool better = !at_zero.engine_feasible() ||
                          at_candidate.overall_efficiency > at_zero.overall_efficiency;
      if (better) {
        choose(candidate, at_candidate);
      } else {
        choose(Real(0), at_zero);
      }
    } else {
      try_fallback();
    }
    return ch;
  }
  const hhv::model::Evaluation<Real> at_zero = evaluate(Real(0));
  take_conventional(at_zero);
  choose(Real(0), at_zero);
  if (!at_zero.engine_feasible() && fallback > Real(0)) try_fallback();
  return ch;
}

/// Stage 3 of the power-split mode with Algorithm::map: choose_from_map() on this step's inputs
/// (the CVT ceiling of cvt_limits applied to the candidate and the fallback, no evaluation for
/// it). Writes the optimum, the gain (Η(α̂m) − Η(0), Η(0) taken as 0 when it is infeasible or
/// was not evaluated) and the reason into `out`, the shaper's request into `request`; returns
/// the choice. Cost: one choose_from_map (≤ 2 model evaluations) and one cvt_alpha_ceiling.
template <typename Real>
MapChoice<Real> map_stage(const ControllerCalibration<Real>& cal,
                          const hhv::model::BsfcPolynomial<Real>& bsfc, const AlphaMap& map,
                          const Inputs<Real>& in, ShaperRequest<Real>& request,
                          Outputs<Real>& out) noexcept {
  const Real w = in.wheel_speed_rad_s;
  const Real torque = in.wheel_torque_demand_Nm;
  const Real ceiling = hhv::model::cvt_alpha_ceiling(cal.model, cal.cvt_limits, w, torque);
  const MapChoice<Real> ch =
      choose_from_map(cal.model, bsfc, map, static_cast<int>(in.gear), w, torque, ceiling);
  out.model_evaluations = ch.evaluations;
  const bool chosen_feasible = ch.chosen_known && ch.chosen_feasible;
  const Real eta_star = ch.chosen_known ? ch.chosen_efficiency : Real(0);
  const Real eta_0 = ch.conventional_known && ch.conventional_feasible
                         ? ch.conventional_efficiency
                         : Real(0);
  out.optimum_motor_displacement = ch.motor_displacement_ratio;
  out.predicted_gain = ch.motor_displacement_ratio > Real(0) ? eta_star - eta_0 : Real(0);
  request.allowed = chosen_feasible;
  request.optimum = ch.motor_displacement_ratio;
  request.predicted_gain = out.predicted_gain;
  if (!chosen_feasible || !is_finite(ch.motor_displacement_ratio) || !is_finite(eta_star)) {
    out.inactive_reason = InactiveReason::constraint;
  } else if (!(ch.motor_displacement_ratio > Real(0))) {
    out.inactive_reason = InactiveReason::no_gain;
  } else {
    out.inactive_reason = InactiveReason::none;  // refined after the hysteresis
  }
  return ch;
}

/// After the shaper in map mode: Η at the commanded α̂m and at α̂m = 0 into `out`, from the
/// evaluations the choice made; the commanded α̂m is evaluated only while the step has spent
/// fewer than kMapModeMaxEvaluations. The predictions stay invalid (0) when either is unknown:
/// while the rate limit moves the command between 0 and an evaluated α̂m > 0, and when α̂m = 0
/// was not evaluated. Cost: at most one model evaluation, within the step's budget of 2.
template <typename Real>
void map_predict(const ControllerCalibration<Real>& cal,
                 const hhv::model::BsfcPolynomial<Real>& bsfc, const Inputs<Real>& in,
                 const MapChoice<Real>& ch, Outputs<Real>& out) noexcept {
  const Real cmd = out.motor_displacement_command;
  bool cmd_known = false;
  Real eta_cmd = Real(0);
  if (ch.chosen_known && cmd == ch.motor_displacement_ratio) {
    cmd_known = true;
    eta_cmd = ch.chosen_efficiency;
  } else if (ch.conventional_known && !(cmd > Real(0))) {
    cmd_known = true;
    eta_cmd = ch.conventional_efficiency;
  } else if (out.model_evaluations < kMapModeMaxEvaluations) {
    const Real xi = hhv::model::gear_ratio(cal.model, static_cast<int>(in.gear));
    eta_cmd = hhv::model::evaluate_at_wheel(cal.model, bsfc, in.wheel_speed_rad_s,
                                            in.wheel_torque_demand_Nm, xi, cmd)
                  .overall_efficiency;
    ++out.model_evaluations;
    cmd_known = true;
  }
  if (cmd_known && ch.conventional_known && is_finite(eta_cmd) &&
      is_finite(ch.conventional_efficiency)) {
    out.prediction_valid = true;
    out.predicted_overall_efficiency = clamp_finite(eta_cmd, Real(0), Real(1));
    out.predicted_conventional_efficiency =
        clamp_finite(ch.conventional_efficiency, Real(0), Real(1));
  }
}

}  // namespace hhv::control
