// `hhv reference`: the thesis' quasi-static simulations over a cycle (conventional and hybrid),
// printed as Tables 4-1/4-2 or as JSON; optionally the per-sample history as CSV.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "hhv/model/model.hpp"

#include "apps/hhv/commands.hpp"
#include "sim/cycle.hpp"
#include "sim/reference.hpp"

namespace hhv::app {
namespace {

struct ReferenceOptions {
  std::string cycle = "ECE15";
  std::string algorithm = "thesis";
  bool json = false;
  std::string samples_csv;
  std::vector<double> profile;  // v, a
  int profile_points = 101;
  std::string psi = "appendix-a";
};

hhv::model::Calibration<double> calibration_for(const ReferenceOptions& o) {
  hhv::model::Calibration<double> cal{};
  cal.psi_from_max_wheel_torque = o.psi == "max-wheel-torque";
  return cal;
}

// Efficiency against α̂m at one (v, v̇): the data behind Figures 4-9 … 4-11.
int print_profile(const ReferenceOptions& o) {
  using namespace hhv::model;
  const Calibration<double> cal = calibration_for(o);
  const auto bsfc = scaled_bsfc_polynomial(cal);
  const double v = o.profile[0], a = o.profile[1];
  std::printf("# efficiency profile at v = %g m/s, a = %g m/s^2 (Figures 4-9 to 4-11)\n", v, a);
  std::printf("alpha_hat_m,efficiency,drivetrain_efficiency,engine_efficiency,eta_tp,eta_vp,"
              "eta_tm,eta_vm,engine_speed_rad_s,engine_torque_Nm,g1,g2,g3,h,feasible\n");
  const int n = o.profile_points < 2 ? 2 : o.profile_points;
  for (int i = 0; i < n; ++i) {
    const double alpha = double(i) / double(n - 1);
    const auto e = evaluate(cal, bsfc, v, a, alpha);
    std::printf("%.4f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%.4g,%.4g,%.4g,%.6g,%d\n", alpha,
                e.overall_efficiency, e.drivetrain_efficiency, e.engine_efficiency,
                e.pump_torque_efficiency, e.pump_volumetric_efficiency,
                e.motor_torque_efficiency, e.motor_volumetric_efficiency, e.engine_speed_rad_s,
                e.engine_torque_Nm, e.constraint_g[0], e.constraint_g[1], e.constraint_g[2],
                e.constraint_h, e.engine_feasible() ? 1 : 0);
  }
  return 0;
}

int write_samples(const sim::ReferenceResult& r, const std::string& path) {
  std::ofstream out(path);
  if (!out) {
    std::fprintf(stderr, "hhv: error: cannot write '%s' (check the folder exists and is writable)\n",
                 path.c_str());
    return 2;
  }
  out << "time_s,speed_m_s,accel_m_s2,alpha_hat_m,efficiency,fuel_economy_mpg,"
         "conventional_efficiency,conventional_fuel_economy_mpg,g1,g2,g3,g4,g5,h,"
         "engine_speed_rad_s,engine_torque_Nm,engine_power_W,fuel_rate_g_s,evaluations\n";
  out.precision(10);
  for (const auto& s : r.samples) {
    out << s.time_s << ',' << s.speed_m_s << ',' << s.accel_m_s2 << ','
        << s.motor_displacement_ratio << ',' << s.efficiency << ',' << s.fuel_economy_mpg << ','
        << s.conventional_efficiency << ',' << s.conventional_fuel_economy_mpg;
    for (double g : s.g) out << ',' << g;
    out << ',' << s.h << ',' << s.engine_speed_rad_s << ',' << s.engine_torque_Nm << ','
        << s.engine_power_W << ',' << s.fuel_rate_g_s << ',' << s.evaluations << '\n';
  }
  return 0;
}

}  // namespace

Command add_reference_command(CLI::App& app) {
  auto opt = std::make_shared<ReferenceOptions>();
  CLI::App* sub = app.add_subcommand(
      "reference", "Thesis reproduction: quasi-static conventional vs hybrid over a cycle");
  sub->add_option("--cycle", opt->cycle,
                  "Built-in cycle name (ECE15) or an EPA schedule file (seconds<TAB>mph)")
      ->capture_default_str();
  sub->add_option("--algorithm", opt->algorithm,
                  "thesis: Appendix C (fzero from 11 starts); optimal: bounded search")
      ->check(CLI::IsMember({"thesis", "optimal"}))
      ->capture_default_str();
  sub->add_flag("--json", opt->json, "Print the result as one JSON object");
  sub->add_option("--samples", opt->samples_csv, "Write the per-sample history to this CSV file");
  sub->add_option("--profile", opt->profile,
                  "Instead of a cycle: print efficiency against alpha_hat_m at V,A (m/s, m/s^2)")
      ->expected(2)
      ->delimiter(',');
  sub->add_option("--psi", opt->psi,
                  "What-if: appendix-a (default, psi from the present wheel torque) or "
                  "max-wheel-torque (Eq. 2.39 read literally: psi = psi_max = 0.5)")
      ->check(CLI::IsMember({"appendix-a", "max-wheel-torque"}))
      ->capture_default_str();
  sub->add_option("--points", opt->profile_points, "Points of --profile over [0, 1]")
      ->check(CLI::Range(2, 100001))
      ->capture_default_str();
  return {sub, [opt]() {
            if (!opt->profile.empty()) {
              // NaN, infinities and absurd points printed rows of nan with exit 0. The bounds
              // are the DBC's VehicleSpeed (forward only) and VehicleAccelDemand ranges.
              const double v = opt->profile[0], a = opt->profile[1];
              if (!(v >= 0.0 && v <= 60.0) || !(a >= -10.0 && a <= 10.0)) {
                std::fprintf(stderr,
                             "hhv: error: --profile %g,%g: need 0 <= V <= 60 m/s and "
                             "-10 <= A <= 10 m/s^2, finite\n", v, a);
                return 2;
              }
              return print_profile(*opt);
            }
            sim::Cycle cycle;
            try {
              cycle = sim::resolve_cycle(opt->cycle, sim::kThesisMphToMs);
            } catch (const sim::CycleError& e) {
              std::fprintf(stderr, "hhv: error: %s\n", e.what());
              return 2;
            }
            const auto algorithm = opt->algorithm == "optimal" ? sim::ReferenceAlgorithm::optimal
                                                               : sim::ReferenceAlgorithm::thesis;
            const sim::ReferenceResult r = sim::run_reference(cycle, algorithm, calibration_for(*opt));
            if (!opt->samples_csv.empty()) {
              if (int rc = write_samples(r, opt->samples_csv)) return rc;
            }
            if (opt->json) {
              std::cout << sim::to_json(r).dump(2) << '\n';
            } else {
              std::cout << sim::to_table(r);
            }
            return 0;
          }};
}

}  // namespace hhv::app
