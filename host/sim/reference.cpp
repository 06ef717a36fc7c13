// The thesis' quasi-static cycle simulations (Appendices B and C) and their report, built on
// the firmware model library in double precision.
#include "sim/reference.hpp"

#include <cstdio>
#include <sstream>

#include "hhv/model/model.hpp"

namespace hhv::sim {

ReferenceResult run_reference(const Cycle& cycle, ReferenceAlgorithm algorithm,
                              const hhv::model::Calibration<double>& cal) {
  using namespace hhv::model;
  const BsfcPolynomial<double> bsfc = scaled_bsfc_polynomial(cal);
  const std::vector<double> accel = backward_difference_acceleration(cycle);
  ReferenceResult r;
  r.cycle = cycle.name;
  r.algorithm = algorithm;
  const std::size_t n = cycle.time_s.size();
  r.samples.reserve(n);
  double conv_fuel_g = 0, hyb_fuel_g = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = cycle.speed_m_s[i], a = accel[i];
    const double dt = i + 1 < n ? cycle.time_s[i + 1] - cycle.time_s[i]
                                : (i > 0 ? cycle.time_s[i] - cycle.time_s[i - 1] : 1.0);
    const Choice<double> c = algorithm == ReferenceAlgorithm::thesis
                                 ? thesis_choice(cal, bsfc, v, a)
                                 : optimise(cal, bsfc, v, a);
    ReferenceSample s{};
    s.time_s = cycle.time_s[i];
    s.speed_m_s = v;
    s.accel_m_s2 = a;
    s.motor_displacement_ratio = c.motor_displacement_ratio;
    s.efficiency = c.at_choice.overall_efficiency;
    s.fuel_economy_mpg = c.at_choice.fuel_economy_mpg;
    s.conventional_efficiency = c.conventional.overall_efficiency;
    s.conventional_fuel_economy_mpg = c.conventional.fuel_economy_mpg;
    for (int k = 0; k < 5; ++k) s.g[k] = c.at_choice.constraint_g[k];
    s.h = c.at_choice.constraint_h;
    s.engine_speed_rad_s = c.at_choice.engine_speed_rad_s;
    s.engine_torque_Nm = c.at_choice.engine_torque_Nm;
    s.engine_power_W = c.at_choice.engine_power_W;
    s.fuel_rate_g_s = c.at_choice.fuel_rate_g_s;
    s.conventional_fuel_rate_g_s = c.conventional.fuel_rate_g_s;
    s.evaluations = c.evaluations;
    r.evaluations += c.evaluations;
    if (s.motor_displacement_ratio > 0) ++r.active_samples;
    r.conventional.avg_efficiency_pct += s.conventional_efficiency;
    r.conventional.avg_fuel_economy_mpg += s.conventional_fuel_economy_mpg;
    r.hybrid.avg_efficiency_pct += s.efficiency;
    r.hybrid.avg_fuel_economy_mpg += s.fuel_economy_mpg;
    conv_fuel_g += s.conventional_fuel_rate_g_s * dt;
    hyb_fuel_g += s.fuel_rate_g_s * dt;
    r.distance_m += v * dt;
    r.samples.push_back(s);
  }
  const double dn = static_cast<double>(n);
  for (ReferenceFigures* f : {&r.conventional, &r.hybrid}) {
    f->avg_efficiency_pct = 100.0 * f->avg_efficiency_pct / dn;
    f->avg_fuel_economy_mpg /= dn;
  }
  // Distance over fuel volume: metres per m³ of fuel → miles per US gallon.
  const double m3_per_gal = 0.003785411784, m_per_mile = 1609.344;
  auto mpg = [&](double fuel_g) {
    const double litres_m3 = fuel_g / 1000.0 / cal.fuel_density_kg_m3;
    return fuel_g > 0 ? (r.distance_m / m_per_mile) / (litres_m3 / m3_per_gal) : 0.0;
  };
  r.conventional.fuel_g = conv_fuel_g;
  r.hybrid.fuel_g = hyb_fuel_g;
  r.conventional.cycle_fuel_economy_mpg = mpg(conv_fuel_g);
  r.hybrid.cycle_fuel_economy_mpg = mpg(hyb_fuel_g);
  r.improvement_pct = 100.0 * (r.hybrid.avg_fuel_economy_mpg / r.conventional.avg_fuel_economy_mpg - 1.0);
  return r;
}

nlohmann::json to_json(const ReferenceResult& r) {
  auto fig = [](const ReferenceFigures& f) {
    return nlohmann::json{{"avg_efficiency_pct", f.avg_efficiency_pct},
                          {"avg_fuel_economy_mpg", f.avg_fuel_economy_mpg},
                          {"cycle_fuel_economy_mpg", f.cycle_fuel_economy_mpg},
                          {"fuel_g", f.fuel_g}};
  };
  nlohmann::json j;
  j["cycle"] = r.cycle;
  j["samples"] = r.samples.size();
  j["algorithm"] = r.algorithm == ReferenceAlgorithm::thesis ? "thesis" : "optimal";
  j["distance_m"] = r.distance_m;
  j["conventional"] = fig(r.conventional);
  j["hybrid"] = fig(r.hybrid);
  j["hybrid"]["active_samples"] = r.active_samples;
  j["hybrid"]["objective_evaluations"] = r.evaluations;
  j["improvement_pct"] = r.improvement_pct;
  return j;
}

std::string to_table(const ReferenceResult& r) {
  char buf[160];
  std::ostringstream o;
  o << "Cycle " << r.cycle << ": " << r.samples.size() << " samples, "
    << (r.algorithm == ReferenceAlgorithm::thesis ? "thesis algorithm (Appendix C)"
                                                  : "optimal algorithm (bounded search)")
    << "\n\n";
  std::snprintf(buf, sizeof buf, "%-32s %14s %14s %s\n", "Parameter", "Conventional", "Hybrid",
                "Units");
  o << buf;
  auto row = [&](const char* name, double c, double h, const char* unit) {
    std::snprintf(buf, sizeof buf, "%-32s %14.2f %14.2f %s\n", name, c, h, unit);
    o << buf;
  };
  row("Average Efficiency", r.conventional.avg_efficiency_pct, r.hybrid.avg_efficiency_pct, "%");
  row("Average Fuel Economy", r.conventional.avg_fuel_economy_mpg, r.hybrid.avg_fuel_economy_mpg,
      "miles/gallon");
  std::snprintf(buf, sizeof buf, "%-32s %14s %14.2f %s\n", "Improvement", "-", r.improvement_pct,
                "%");
  o << buf;
  o << "\nAlso (not in the thesis):\n";
  row("Cycle fuel economy (dist/fuel)", r.conventional.cycle_fuel_economy_mpg,
      r.hybrid.cycle_fuel_economy_mpg, "miles/gallon");
  row("Fuel burnt (no idle fuel)", r.conventional.fuel_g, r.hybrid.fuel_g, "g");
  std::snprintf(buf, sizeof buf, "%-32s %14s %14d of %zu\n", "Samples with the CVT active", "-",
                r.active_samples, r.samples.size());
  o << buf;
  return o.str();
}

}  // namespace hhv::sim
