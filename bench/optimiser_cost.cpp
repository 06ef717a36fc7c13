// Deterministic cost of choosing α̂m over the samples of drive cycles: objective evaluations and
// (under callgrind, via client requests around the measured loop) instructions per sample.
#include <valgrind/callgrind.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "hhv/control/core.hpp"
#include "hhv/model/model.hpp"
#include "sim/cycle.hpp"

namespace {

namespace model = hhv::model;
namespace ctl = hhv::control;

/// One thesis sample (Appendix B): speed and backward-difference acceleration.
struct Sample {
  double v_m_s;
  double a_m_s2;
};

/// The samples of the named built-in cycles (or EPA files), in order.
std::vector<Sample> samples_of(const std::vector<std::string>& cycles) {
  std::vector<Sample> out;
  for (const std::string& name : cycles) {
    const hhv::sim::Cycle c = hhv::sim::resolve_cycle(name, hhv::sim::kThesisMphToMs);
    const std::vector<double> a = hhv::sim::backward_difference_acceleration(c);
    for (std::size_t i = 0; i < c.speed_m_s.size(); ++i) out.push_back({c.speed_m_s[i], a[i]});
  }
  return out;
}

/// Totals of one algorithm over the samples.
struct Totals {
  long evaluations = 0;   ///< objective evaluations, all samples
  long searched = 0;      ///< samples the thesis' gating lets the search run on (v > 0, v̇ ≥ 0)
  long searched_evaluations = 0;  ///< evaluations spent on those
  int max_evaluations = 0;        ///< most evaluations of one sample
  double efficiency_sum = 0;      ///< Σ Η at the choice (a checksum that keeps the work alive)
};

template <typename Choose>
Totals run(const std::vector<Sample>& samples, std::vector<double>* efficiency, Choose choose) {
  Totals t{};
  CALLGRIND_ZERO_STATS;
  CALLGRIND_TOGGLE_COLLECT;
  for (const Sample& s : samples) {
    const model::Choice<double> c = choose(s);
    t.evaluations += c.evaluations;
    if (c.evaluations > t.max_evaluations) t.max_evaluations = c.evaluations;
    if (s.v_m_s > 0 && s.a_m_s2 >= 0) {
      ++t.searched;
      t.searched_evaluations += c.evaluations;
    }
    const double eta = c.at_choice.engine_feasible() ? c.at_choice.overall_efficiency : 0.0;
    t.efficiency_sum += eta;
    if (efficiency != nullptr) efficiency->push_back(eta);
  }
  CALLGRIND_TOGGLE_COLLECT;
  return t;
}

/// The controller core over the samples: one core_step per sample, every input valid.
Totals run_controller(const std::vector<Sample>& samples,
                      ctl::Algorithm algorithm = ctl::Algorithm::optimal) {
  ctl::ControllerCalibration<double> cal{};
  cal.algorithm = algorithm;
  const model::BsfcPolynomial<double> bsfc = model::scaled_bsfc_polynomial(cal.model);
  ctl::CoreState<double> st{};
  ctl::Outputs<double> out{};
  ctl::Inputs<double> in{};
  for (ctl::InputValidity& v : in.validity) v = {true, true, 0, 0};
  in.cvt_pressure_Pa = cal.model.working_pressure_Pa;
  in.engine_speed_rad_s = 200;
  in.engine_torque_Nm = 100;
  in.fuel_rate_g_s = 1;
  // Two steps out of INIT before the measured loop.
  for (int k = 0; k < 2; ++k) ctl::core_step(cal, bsfc, in, st, out);
  Totals t{};
  CALLGRIND_ZERO_STATS;
  CALLGRIND_TOGGLE_COLLECT;
  for (const Sample& s : samples) {
    in.vehicle_speed_m_s = s.v_m_s;
    in.vehicle_accel_demand_m_s2 = s.a_m_s2;
    in.wheel_speed_rad_s = model::wheel_speed_rad_s(cal.model, s.v_m_s);
    in.wheel_torque_demand_Nm = model::wheel_torque_Nm(cal.model, s.v_m_s, s.a_m_s2);
    in.gear = static_cast<std::uint8_t>(s.v_m_s > 0 ? model::gear_for_speed(cal.model, s.v_m_s) : 0);
    ++in.sync_step;
    ctl::core_step(cal, bsfc, in, st, out);
    t.evaluations += out.model_evaluations;
    if (out.model_evaluations > t.max_evaluations) t.max_evaluations = out.model_evaluations;
    if (out.model_evaluations > 0) {
      ++t.searched;
      t.searched_evaluations += out.model_evaluations;
    }
    t.efficiency_sum += out.motor_displacement_command;
  }
  CALLGRIND_TOGGLE_COLLECT;
  return t;
}

void print(const char* mode, std::size_t samples, const Totals& t) {
  std::printf(
      "{\"mode\": \"%s\", \"samples\": %zu, \"evaluations\": %ld, \"searched\": %ld, "
      "\"searched_evaluations\": %ld, \"max_evaluations\": %d, \"checksum\": %.17g}\n",
      mode, samples, t.evaluations, t.searched, t.searched_evaluations, t.max_evaluations,
      t.efficiency_sum);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Runs one α̂m chooser over every sample of the given cycles and prints its totals as one "
      "JSON line; under `valgrind --tool=callgrind --collect-atstart=no` only that loop is "
      "counted. Mode `compare` checks that the optimiser's Η ≥ the thesis' on every sample."};
  std::string mode = "optimal";
  std::vector<std::string> cycles{"../shared/cycles/nycccol.txt", "../shared/cycles/hwycol.txt"};
  app.add_option("mode", mode, "thesis | optimal | controller | map | compare")
      ->check(CLI::IsMember({"thesis", "optimal", "controller", "map", "compare"}));
  app.add_option("--cycle", cycles, "EPA files or built-in names (default: NYCC and HWFET from ../shared/cycles)");
  CLI11_PARSE(app, argc, argv);
  std::vector<Sample> samples;
  try {
    samples = samples_of(cycles);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hhv_optimiser_cost: %s; give a built-in cycle name or an EPA file\n",
                 e.what());
    return 2;
  }
  const model::Calibration<double> cal{};
  const model::BsfcPolynomial<double> bsfc = model::scaled_bsfc_polynomial(cal);
  auto thesis = [&](const Sample& s) { return model::thesis_choice(cal, bsfc, s.v_m_s, s.a_m_s2); };
  auto optimal = [&](const Sample& s) { return model::optimise(cal, bsfc, s.v_m_s, s.a_m_s2); };
  if (mode == "thesis") {
    print("thesis", samples.size(), run(samples, nullptr, thesis));
  } else if (mode == "optimal") {
    print("optimal", samples.size(), run(samples, nullptr, optimal));
  } else if (mode == "controller") {
    print("controller", samples.size(), run_controller(samples));
  } else if (mode == "map") {
    print("map", samples.size(), run_controller(samples, ctl::Algorithm::map));
  } else {
    std::vector<double> eta_thesis, eta_optimal;
    const Totals th = run(samples, &eta_thesis, thesis);
    const Totals op = run(samples, &eta_optimal, optimal);
    long worse = 0;
    double worst = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const double d = eta_optimal[i] - eta_thesis[i];
      if (d < -1e-12) ++worse;
      if (d < worst) worst = d;
    }
    print("thesis", samples.size(), th);
    print("optimal", samples.size(), op);
    std::printf("{\"samples_below_thesis\": %ld, \"largest_shortfall\": %.3g, "
                "\"evaluation_ratio_searched\": %.2f}\n",
                worse, -worst,
                static_cast<double>(th.searched_evaluations) /
                    static_cast<double>(op.searched_evaluations));
    if (worse > 0) return 1;
  }
  return 0;
}
