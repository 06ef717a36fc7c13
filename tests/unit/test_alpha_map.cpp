// Unit tests of map mode (Algorithm::map): the committed maps equal a fresh `hhv maps`, their
// choice is within 0.01 efficiency points of the online search, ≤ 2 evaluations, the fallback.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "hhv/control/core.hpp"
#include "hhv/control/generated/alpha_map.hpp"
#include "sim/alpha_maps.hpp"
#include "sim/cycle.hpp"

namespace {

namespace ctl = hhv::control;
namespace model = hhv::model;
namespace sim = hhv::sim;

constexpr double kRequired = 1e-4;  // 0.01 efficiency points of Η (Eq. 2.54)

/// Thesis samples (Appendix B: mph × 0.45, backward differences) of a cycle as the controller's
/// gating sees them: (gear, wheel speed, wheel torque demand) where the CVT may engage.
struct Sample {
  int gear;
  double w;
  double torque;
  double t;
};

std::vector<Sample> gated_samples(const std::vector<double>& time_s, const std::vector<double>& v) {
  const model::Calibration<double> cal{};
  const ctl::ControllerCalibration<double> ctl_cal{};
  std::vector<Sample> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double a = i == 0 ? 0.0 : (v[i] - v[i - 1]) / (time_s[i] - time_s[i - 1]);
    const double w = model::wheel_speed_rad_s(cal, v[i]);
    const double torque = model::wheel_torque_Nm(cal, v[i], a);
    if (!(w > ctl_cal.min_wheel_speed_rad_s && torque > ctl_cal.min_wheel_torque_Nm)) continue;
    out.push_back({model::gear_for_speed(cal, v[i]), w, torque, time_s[i]});
  }
  return out;
}

std::vector<Sample> cycle_samples(const std::string& name_or_path) {
  const sim::Cycle c = sim::resolve_cycle(name_or_path, sim::kThesisMphToMs);
  return gated_samples(c.time_s, c.speed_m_s);
}

/// A random speed trace: 1 Hz, steps of the speed uniform in ±`max_step` m/s, within [0, top].
std::vector<Sample> random_trace(unsigned seed, int seconds, double max_step, double top) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> step(-max_step, max_step);
  std::vector<double> t, v;
  double speed = 0.0;
  for (int k = 0; k < seconds; ++k) {
    speed = std::clamp(speed + step(rng), 0.0, top);
    t.push_back(k);
    v.push_back(speed);
  }
  return gated_samples(t, v);
}

/// Compares the committed maps with the online search on every sample; returns the number of
/// misses (shortfall above kRequired) and writes the worst shortfall and the active count.
int misses_on(const std::vector<Sample>& samples, const char* what, double& worst, int& active) {
  const model::Calibration<double> cal{};
  const model::BsfcPolynomial<double> bsfc = model::scaled_bsfc_polynomial(cal);
  int misses = 0;
  worst = 0.0;
  active = 0;
  for (const Sample& s : samples) {
    const sim::MapComparison m =
        sim::compare_with_online(cal, bsfc, ctl::generated::kAlphaMap, s.gear, s.w, s.torque);
    EXPECT_LE(m.map_evaluations, ctl::kMapModeMaxEvaluations);
    active += m.online_alpha > 0.0;
    worst = std::max(worst, m.shortfall());
    if (m.shortfall() > kRequired) {
      ++misses;
      ADD_FAILURE() << what << " t = " << s.t << " s, gear " << s.gear << ", w = " << s.w
                    << " rad/s, T = " << s.torque << " N m: online alpha " << m.online_alpha
                    << " (eta " << m.online_efficiency << "), map alpha " << m.map_alpha
                    << " (eta " << m.map_efficiency << ")";
    }
  }
  std::printf("[ map      ] %s: %zu gated samples, %d active online, worst shortfall %.3g, "
              "%d above %.0e\n",
              what, samples.size(), active, worst, misses, kRequired);
  return misses;
}

TEST(AlphaMap, CommittedHeaderEqualsAFreshGeneration) {
  const std::filesystem::path path = std::filesystem::path(HHV_SOURCE_DIR) / "firmware" /
                                     "include" / "hhv" / "control" / "generated" / "alpha_map.hpp";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path;
  std::ostringstream text;
  text << in.rdbuf();
  const sim::AlphaMaps maps = sim::generate_alpha_maps();
  EXPECT_TRUE(text.str() == sim::alpha_map_header(maps))
      << path << " is stale: regenerate it with `build/bin/hhv maps --output " << path.string()
      << "`";
  RecordProperty("map_bytes", static_cast<int>(maps.bytes()));
}

TEST(AlphaMap, WithinAHundredthOfAPointOfTheOnlineSearchOnNyccAndHwfet) {
  for (const char* name : {"nycccol.txt", "hwycol.txt"}) {
    const std::filesystem::path path = std::filesystem::path(HHV_SHARED_DIR) / "cycles" / name;
    if (!std::filesystem::exists(path)) {
      GTEST_SKIP() << path << " is absent: the NYCC/HWFET check needs ../shared/cycles "
                   << "(set HHV_SHARED_DIR at configure time)";
    }
    double worst = 0.0;
    int active = 0;
    EXPECT_EQ(misses_on(cycle_samples(path.string()), name, worst, active), 0);
    EXPECT_GT(active, 0) << name << ": the cycle should engage the CVT somewhere";
  }
}

TEST(AlphaMap, WithinAHundredthOfAPointOnEce15AndRandomTraces) {
  double worst = 0.0;
  int active = 0;
  EXPECT_EQ(misses_on(cycle_samples("ECE15"), "ECE-15", worst, active), 0);
  int total_active = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const std::string what = "random trace " + std::to_string(seed);
    // Mild (±0.8 m/s per s) and hard (±1.5) accelerations, up to 36 m/s: every gear.
    const double step = seed % 2 == 0 ? 0.8 : 1.5;
    EXPECT_EQ(misses_on(random_trace(seed, 3000, step, 36.0), what.c_str(), worst, active), 0);
    total_active += active;
  }
  EXPECT_GT(total_active, 500) << "the traces should engage the CVT often";
}

TEST(AlphaMap, WithinAHundredthOfAPointAtRandomPointsOfEveryGearsDomain) {
  // 50,000 points per gear, uniform in wheel speed and in log torque over the map's axes.
  const model::Calibration<double> cal{};
  const model::BsfcPolynomial<double> bsfc = model::scaled_bsfc_polynomial(cal);
  std::mt19937 rng(7);
  int active = 0;
  for (int g = 1; g <= ctl::kMapGears; ++g) {
    const ctl::GearMap& m = ctl::generated::kAlphaMap.gears[g - 1];
    std::uniform_real_distribution<double> w(m.speed_rad_s[0], m.speed_rad_s[m.speed_count - 1]);
    std::uniform_real_distribution<double> log_t(0.0, std::log(m.torque_Nm[m.torque_count - 1]));
    int misses = 0;
    double worst = 0.0;
    for (int k = 0; k < 50000; ++k) {
      const double speed = w(rng), torque = std::exp(log_t(rng));
      const sim::MapComparison c =
          sim::compare_with_online(cal, bsfc, ctl::generated::kAlphaMap, g, speed, torque);
      active += c.online_alpha > 0.0;
      worst = std::max(worst, c.shortfall());
      if (c.shortfall() > kRequired && ++misses <= 5) {
        ADD_FAILURE() << "gear " << g << ", w = " << speed << ", T = " << torque
                      << ": online alpha " << c.online_alpha << ", map alpha " << c.map_alpha
                      << ", shortfall " << c.shortfall();
      }
    }
    std::printf("[ map      ] gear %d: 50000 random points, worst shortfall %.3g, %d above %.0e\n",
                g, worst, misses, kRequired);
    EXPECT_EQ(misses, 0) << "gear " << g;
  }
  EXPECT_GT(active, 10000) << "the points should engage the CVT often";
}

/// Inputs at a wheel operating point, every input valid.
template <typename Real>
ctl::Inputs<Real> inputs_at(double v, double a) {
  const model::Calibration<double> cal{};
  ctl::Inputs<Real> in{};
  in.wheel_speed_rad_s = static_cast<Real>(model::wheel_speed_rad_s(cal, v));
  in.vehicle_speed_m_s = static_cast<Real>(v);
  in.wheel_torque_demand_Nm = static_cast<Real>(model::wheel_torque_Nm(cal, v, a));
  in.vehicle_accel_demand_m_s2 = static_cast<Real>(a);
  in.gear = static_cast<std::uint8_t>(model::gear_for_speed(cal, v));
  in.engine_speed_rad_s = Real(200);
  in.engine_torque_Nm = Real(100);
  in.fuel_rate_g_s = Real(2);
  in.cvt_pressure_Pa = Real(2e7);
  for (auto& x : in.validity) x = {true, true, 0, 0};
  return in;
}

template <typename Real>
struct MapCore {
  ctl::ControllerCalibration<Real> cal = [] {
    ctl::ControllerCalibration<Real> c{};
    c.algorithm = ctl::Algorithm::map;
    return c;
  }();
  model::BsfcPolynomial<Real> bsfc = model::scaled_bsfc_polynomial(cal.model);
  ctl::CoreState<Real> st{};
  ctl::Outputs<Real> out{};
  const ctl::Outputs<Real>& step(const ctl::Inputs<Real>& in) {
    ctl::core_step(cal, bsfc, in, st, out);
    return out;
  }
};

TEST(AlphaMap, MapModeSpendsAtMostTwoModelEvaluationsAStep) {
  // A sweep of speeds and accelerations (scheduled gear), each held for 8 steps so that the
  // rate limit ramps the command (the prediction's evaluation is counted too).
  MapCore<double> d;
  MapCore<float> f;
  ASSERT_EQ(ctl::invalid_calibration_field(d.cal), nullptr);
  int engaged = 0, ran = 0, steps = 0, histogram[3] = {0, 0, 0};
  double worst = 0.0;
  for (double v = 0.5; v <= 36.0; v += 0.5) {
    for (double a = -0.5; a <= 2.5; a += 0.1) {
      const ctl::Inputs<double> in = inputs_at<double>(v, a);
      const ctl::Inputs<float> in_f = inputs_at<float>(v, a);
      for (int k = 0; k < 8; ++k) {
        d.step(in);
        f.step(in_f);
        ++steps;
        ASSERT_GE(d.out.model_evaluations, 0);
        ASSERT_LE(d.out.model_evaluations, ctl::kMapModeMaxEvaluations) << v << " " << a;
        ASSERT_LE(f.out.model_evaluations, ctl::kMapModeMaxEvaluations) << v << " " << a;
        ++histogram[d.out.model_evaluations];
        const bool gated_in = d.out.inactive_reason == ctl::InactiveReason::none ||
                              d.out.inactive_reason == ctl::InactiveReason::no_gain ||
                              d.out.inactive_reason == ctl::InactiveReason::constraint;
        if (gated_in && d.out.state != ctl::State::init) {
          ++ran;
          EXPECT_GE(d.out.model_evaluations, 1) << "the map's candidate is checked";
        }
        engaged += d.out.state == ctl::State::active;
        ASSERT_EQ(f.out.state, d.out.state) << v << " " << a;
        const double diff = std::fabs(static_cast<double>(f.out.motor_displacement_command) -
                                      d.out.motor_displacement_command);
        worst = std::max(worst, diff);
        ASSERT_LE(diff, 1e-3) << v << " " << a;
      }
    }
  }
  EXPECT_GT(engaged, steps / 50) << "the sweep exercises the engaged CVT";
  EXPECT_GT(ran, steps / 2);
  EXPECT_GT(histogram[2], 0);
  RecordProperty("steps_with_0_1_2_evaluations", std::to_string(histogram[0]) + "/" +
                                                     std::to_string(histogram[1]) + "/" +
                                                     std::to_string(histogram[2]));
  RecordProperty("worst_float_double_command_difference", std::to_string(worst));
}

TEST(AlphaMap, MapModeFollowsTheOnlineOptimumWhereItEngages) {
  // At 11.5 m/s and 1 m/s² in third gear the online optimum is 1 (a gain of about 0.2 points).
  MapCore<double> m;
  const ctl::Inputs<double> in = inputs_at<double>(12.0, 1.2);
  const model::Calibration<double> cal{};
  const model::Choice<double> online = model::optimise_at_wheel(
      cal, m.bsfc, in.wheel_speed_rad_s, in.wheel_torque_demand_Nm, model::gear_ratio(cal, in.gear));
  ASSERT_GT(online.motor_displacement_ratio, 0.0);
  for (int k = 0; k < 20; ++k) m.step(in);
  EXPECT_EQ(m.out.state, ctl::State::active);
  EXPECT_NEAR(m.out.motor_displacement_command, online.motor_displacement_ratio, 0.02);
  EXPECT_TRUE(m.out.prediction_valid);
  EXPECT_GE(m.out.predicted_overall_efficiency + kRequired, online.at_choice.overall_efficiency);
}

/// A one-gear map (gear `gear`) with the same candidate and fallback code everywhere.
struct ConstantMap {
  float speed[2] = {0.0f, 200.0f};
  float torque[2] = {0.0f, 4000.0f};
  float alpha[4];
  float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  std::uint8_t fallback[1];
  ctl::AlphaMap map{};
  ConstantMap(int gear, float candidate, std::uint8_t code) {
    std::fill(alpha, alpha + 4, candidate);
    fallback[0] = code;
    for (ctl::GearMap& g : map.gears) g = {speed, 2, torque, 2, zero, zero, zero, fallback};
    map.gears[gear - 1] = {speed, 2, torque, 2, alpha, alpha, zero, fallback};
  }
};

TEST(AlphaMap, AnInfeasibleCandidateFallsBackToAFeasiblePointWithinTwoEvaluations) {
  const model::Calibration<double> cal{};
  const model::BsfcPolynomial<double> bsfc = model::scaled_bsfc_polynomial(cal);
  // Find operating points where some α̂m is infeasible (g1–g3) and another feasible, with
  // α̂m = 0 feasible (fallback 0) and infeasible (fallback > 0).
  bool tested_zero = false, tested_positive = false;
  for (int gear = 1; gear <= 5 && !(tested_zero && tested_positive); ++gear) {
    const double xi = model::gear_ratio(cal, gear);
    for (double w = 5.0; w <= 130.0 && !(tested_zero && tested_positive); w += 5.0) {
      for (double t = 50.0; t <= 1500.0; t += 25.0) {
        int bad = -1, good = -1;
        for (int code = 1; code <= ctl::kFallbackSteps; ++code) {
          const bool ok = model::evaluate_at_wheel(cal, bsfc, w, t, xi,
                                                   double(code) / ctl::kFallbackSteps)
                              .engine_feasible();
          if (!ok && bad < 0) bad = code;
          if (ok && good < 0) good = code;
        }
        if (bad < 0 || good < 0) continue;
        const bool zero_ok = model::evaluate_at_wheel(cal, bsfc, w, t, xi, 0.0).engine_feasible();
        const float candidate = static_cast<float>(bad) / ctl::kFallbackSteps;
        if (zero_ok && !tested_zero) {
          const ConstantMap m(gear, candidate, 0);
          const ctl::MapChoice<double> c = ctl::choose_from_map(cal, bsfc, m.map, gear, w, t, 1.0);
          EXPECT_TRUE(c.used_fallback);
          EXPECT_EQ(c.motor_displacement_ratio, 0.0);
          EXPECT_TRUE(c.chosen_known && c.chosen_feasible);
          EXPECT_EQ(c.evaluations, 2);
          tested_zero = true;
        } else if (!zero_ok && !tested_positive) {
          const ConstantMap m(gear, candidate, static_cast<std::uint8_t>(good));
          const ctl::MapChoice<double> c = ctl::choose_from_map(cal, bsfc, m.map, gear, w, t, 1.0);
          EXPECT_TRUE(c.used_fallback);
          EXPECT_EQ(c.motor_displacement_ratio, double(good) / ctl::kFallbackSteps);
          EXPECT_TRUE(c.chosen_known && c.chosen_feasible);
          EXPECT_LE(c.evaluations, 2);
          tested_positive = true;
        }
      }
    }
  }
  EXPECT_TRUE(tested_zero) << "no operating point with an infeasible alpha_m and feasible 0";
  if (!tested_positive) std::printf("[ map      ] no point with alpha_m = 0 infeasible and a feasible alpha_m > 0\n");
}

TEST(AlphaMap, CommittedFallbacksAreFeasibleOnEveryCycleSample) {
  // Wherever the committed map had to fall back on the cycles, what it chose is feasible.
  const model::Calibration<double> cal{};
  const model::BsfcPolynomial<double> bsfc = model::scaled_bsfc_polynomial(cal);
  std::vector<Sample> samples = cycle_samples("ECE15");
  for (unsigned seed = 11; seed <= 14; ++seed) {
    const std::vector<Sample> r = random_trace(seed, 3000, 2.5, 40.0);
    samples.insert(samples.end(), r.begin(), r.end());
  }
  int fallbacks = 0;
  for (const Sample& s : samples) {
    const sim::MapComparison m =
        sim::compare_with_online(cal, bsfc, ctl::generated::kAlphaMap, s.gear, s.w, s.torque);
    if (m.used_fallback) {
      ++fallbacks;
      if (m.online_efficiency > 0.0) EXPECT_GT(m.map_efficiency, 0.0) << s.w << " " << s.torque;
    }
  }
  RecordProperty("fallbacks", fallbacks);
}

TEST(AlphaMap, MapModeIsAValidCalibrationAndNamed) {
  ctl::ControllerCalibration<float> cal{};
  cal.algorithm = ctl::Algorithm::map;
  EXPECT_EQ(ctl::invalid_calibration_field(cal), nullptr);
  EXPECT_STREQ(ctl::to_string(ctl::Algorithm::map), "map");
  cal.algorithm = static_cast<ctl::Algorithm>(3);
  EXPECT_STREQ(ctl::invalid_calibration_field(cal), "algorithm");
}

}  // namespace
