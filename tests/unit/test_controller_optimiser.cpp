// Unit tests of the controller's α̂m choice against a dense grid over many operating points: never
// worse, the same α̂m where the optimum is unique; the thesis algorithm; float agrees with double.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hhv/control/core.hpp"
#include "hhv/model/model.hpp"

namespace {

namespace model = hhv::model;

struct OperatingPoint {
  double wheel_speed_rad_s, wheel_torque_Nm, gearbox_ratio;
  int gear;
};

/// Wheel operating points over the ECE-15 / highway range: 0.5–35 m/s, 0–3 m/s², every gear
/// (not only the scheduled one), plus torques up to the WOT region.
std::vector<OperatingPoint> operating_points() {
  const model::Calibration<double> cal{};
  std::vector<OperatingPoint> pts;
  for (double v = 0.5; v <= 35.0; v += 1.0) {
    for (double a = 0.0; a <= 3.0; a += 0.2) {
      for (int gear = 1; gear <= 5; ++gear) {
        const double t = model::wheel_torque_Nm(cal, v, a);
        if (t > 1.0) {
          pts.push_back({model::wheel_speed_rad_s(cal, v), t, model::gear_ratio(cal, gear), gear});
        }
      }
    }
  }
  return pts;
}

struct GridOptimum {
  bool feasible = false;
  double alpha = 0, eta = -1;
  bool unique = false;  ///< every α̂m 0.01 or more away is worse by > 1e-5
};

GridOptimum dense_grid(const model::Calibration<double>& cal, const model::BsfcPolynomial<double>& b,
                       const OperatingPoint& p, int n) {
  GridOptimum g{};
  std::vector<double> eta(static_cast<std::size_t>(n) + 1U, -1.0);
  for (int i = 0; i <= n; ++i) {
    const double alpha = double(i) / n;
    const auto e = model::evaluate_at_wheel(cal, b, p.wheel_speed_rad_s, p.wheel_torque_Nm,
                                            p.gearbox_ratio, alpha);
    if (e.engine_feasible() && std::isfinite(e.overall_efficiency)) {
      eta[static_cast<std::size_t>(i)] = e.overall_efficiency;
      if (e.overall_efficiency > g.eta) {
        g.eta = e.overall_efficiency;
        g.alpha = alpha;
        g.feasible = true;
      }
    }
  }
  g.unique = g.feasible;
  for (int i = 0; i <= n && g.unique; ++i) {
    if (std::fabs(double(i) / n - g.alpha) >= 0.01 && eta[static_cast<std::size_t>(i)] > g.eta - 1e-5) {
      g.unique = false;
    }
  }
  return g;
}

TEST(ControllerOptimiser, NeverWorseThanADenseGridAndSameAlphaWhereTheOptimumIsUnique) {
  const model::Calibration<double> cal{};
  const auto bsfc = model::scaled_bsfc_polynomial(cal);
  int feasible = 0, unique = 0, interior = 0, ends = 0;
  for (const auto& p : operating_points()) {
    const auto c = model::optimise_at_wheel(cal, bsfc, p.wheel_speed_rad_s, p.wheel_torque_Nm,
                                            p.gearbox_ratio);
    const GridOptimum g = dense_grid(cal, bsfc, p, 2000);
    EXPECT_GE(c.motor_displacement_ratio, 0.0);
    EXPECT_LE(c.motor_displacement_ratio, 1.0);
    EXPECT_LE(c.evaluations, 27);
    if (!g.feasible) {
      EXPECT_EQ(c.motor_displacement_ratio, 0.0) << "no feasible α̂m: the conventional vehicle";
      continue;
    }
    ++feasible;
    ASSERT_TRUE(c.at_choice.engine_feasible()) << "w=" << p.wheel_speed_rad_s << " T=" << p.wheel_torque_Nm;
    EXPECT_GE(c.at_choice.overall_efficiency, g.eta - 1e-7)
        << "w=" << p.wheel_speed_rad_s << " T=" << p.wheel_torque_Nm << " gear " << p.gear
        << ": optimiser α̂m=" << c.motor_displacement_ratio << ", grid α̂m=" << g.alpha;
    if (g.unique) {
      ++unique;
      EXPECT_NEAR(c.motor_displacement_ratio, g.alpha, 1e-3 + 1.0 / 2000)
          << "w=" << p.wheel_speed_rad_s << " T=" << p.wheel_torque_Nm << " gear " << p.gear;
      (g.alpha > 0.0 && g.alpha < 1.0 ? interior : ends) += 1;
    }
  }
  RecordProperty("feasible", feasible);
  RecordProperty("unique", unique);
  RecordProperty("interior", interior);
  RecordProperty("ends", ends);
  // The sweep must exercise what it claims to: many feasible points, both kinds of optimum.
  EXPECT_GT(feasible, 1000);
  EXPECT_GT(unique, 500);
  EXPECT_GT(interior, 20) << "interior optima (g1 active) are covered";
  EXPECT_GT(ends, 200) << "optima at the ends (0 or 1) are covered";
}

TEST(ControllerOptimiser, FloatAgreesWithDoubleWithin1e3WhereTheChoiceIsNotATie) {
  const model::Calibration<double> cal_d{};
  const model::Calibration<float> cal_f{};
  const auto bsfc_d = model::scaled_bsfc_polynomial(cal_d);
  const auto bsfc_f = model::scaled_bsfc_polynomial(cal_f);
  int compared = 0, ties = 0;
  for (const auto& p : operating_points()) {
    const auto d = model::optimise_at_wheel(cal_d, bsfc_d, p.wheel_speed_rad_s, p.wheel_torque_Nm,
                                            p.gearbox_ratio);
    const auto f = model::optimise_at_wheel(cal_f, bsfc_f, static_cast<float>(p.wheel_speed_rad_s),
                                            static_cast<float>(p.wheel_torque_Nm),
                                            static_cast<float>(p.gearbox_ratio));
    const double af = static_cast<double>(f.motor_displacement_ratio);
    if (std::fabs(af - d.motor_displacement_ratio) <= 1e-3) {
      ++compared;
      continue;
    }
    // A different α̂m is acceptable only where both are (in double) equally good: a tie that
    // float rounding decides differently.
    const auto e = model::evaluate_at_wheel(cal_d, bsfc_d, p.wheel_speed_rad_s, p.wheel_torque_Nm,
                                            p.gearbox_ratio, af);
    ASSERT_TRUE(e.engine_feasible() || !d.at_choice.engine_feasible())
        << "float chose an infeasible α̂m=" << af << " at w=" << p.wheel_speed_rad_s;
    EXPECT_NEAR(e.overall_efficiency, d.at_choice.overall_efficiency, 2e-5)
        << "w=" << p.wheel_speed_rad_s << " T=" << p.wheel_torque_Nm << " gear " << p.gear
        << ": float α̂m=" << af << ", double α̂m=" << d.motor_displacement_ratio;
    ++ties;
  }
  RecordProperty("agree", compared);
  RecordProperty("ties", ties);
  EXPECT_GT(compared, 1500);
  EXPECT_LT(ties, compared / 50) << "ties are rare";
}

TEST(ControllerOptimiser, ThesisAlgorithmIsSelectableAndNeverBeatsTheOptimiser) {
  const model::Calibration<double> cal{};
  const auto bsfc = model::scaled_bsfc_polynomial(cal);
  int differ = 0, n = 0;
  for (const auto& p : operating_points()) {
    if (p.gear != 3) continue;  // a subset: the thesis algorithm costs ~ 11 fzero runs
    const auto opt = model::optimise_at_wheel(cal, bsfc, p.wheel_speed_rad_s, p.wheel_torque_Nm,
                                              p.gearbox_ratio);
    const auto th = model::thesis_choice_at_wheel(cal, bsfc, p.wheel_speed_rad_s,
                                                  p.wheel_torque_Nm, p.gearbox_ratio);
    ++n;
    if (!th.at_choice.engine_feasible() || !opt.at_choice.engine_feasible()) continue;
    EXPECT_LE(th.at_choice.overall_efficiency, opt.at_choice.overall_efficiency + 1e-7);
    differ += std::fabs(th.motor_displacement_ratio - opt.motor_displacement_ratio) > 1e-3;
  }
  EXPECT_GT(n, 100);
  // Through the core: the selected algorithm's α̂m is what the core reports as its optimum.
  hhv::control::ControllerCalibration<double> cc{};
  cc.algorithm = hhv::control::Algorithm::thesis;
  hhv::control::Inputs<double> in{};
  in.wheel_speed_rad_s = 10.0 / 0.305;
  in.vehicle_speed_m_s = 10.0;
  in.wheel_torque_demand_Nm = model::wheel_torque_Nm(cal, 10.0, 1.0);
  in.gear = 3;
  for (auto& v : in.validity) v = {true, true, 0, 0};
  hhv::control::CoreState<double> st{};
  hhv::control::Outputs<double> out{};
  hhv::control::core_step(cc, bsfc, in, st, out);  // INIT → STANDBY
  hhv::control::core_step(cc, bsfc, in, st, out);
  const auto th = model::thesis_choice_at_wheel(cal, bsfc, in.wheel_speed_rad_s,
                                                in.wheel_torque_demand_Nm, model::gear_ratio(cal, 3));
  EXPECT_EQ(out.optimum_motor_displacement, th.motor_displacement_ratio);
  EXPECT_GT(out.model_evaluations, 27) << "the thesis algorithm is the expensive one";
  RecordProperty("thesis_vs_optimiser_alpha_differences", differ);
}

}  // namespace
