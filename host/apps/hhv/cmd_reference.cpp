// `hhv reference`: the thesis' quasi-static simulations over a cycle (conventional and hybrid),
// printed as Tables 4-1/4-2 or as JSON; optionally the per-sample history as CSV.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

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
};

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
  return {sub, [opt]() {
            sim::Cycle cycle;
            try {
              cycle = sim::resolve_cycle(opt->cycle, sim::kThesisMphToMs);
            } catch (const sim::CycleError& e) {
              std::fprintf(stderr, "hhv: error: %s\n", e.what());
              return 2;
            }
            const auto algorithm = opt->algorithm == "optimal" ? sim::ReferenceAlgorithm::optimal
                                                               : sim::ReferenceAlgorithm::thesis;
            const sim::ReferenceResult r = sim::run_reference(cycle, algorithm);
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
