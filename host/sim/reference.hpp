// The thesis' quasi-static simulations over a cycle: the conventional vehicle (Appendix B,
// α̂m = 0) and the hybrid (Appendix C, or the project's optimiser), with the thesis' metrics.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hhv/model/calibration.hpp"
#include "sim/cycle.hpp"

namespace hhv::sim {

enum class ReferenceAlgorithm { thesis, optimal };

/// One sample of the hybrid run (the history array of Appendix C, plus what it cost).
struct ReferenceSample {
  double time_s, speed_m_s, accel_m_s2;
  double motor_displacement_ratio;  ///< α̂m chosen
  double efficiency, fuel_economy_mpg;                  ///< hybrid, at α̂m
  double conventional_efficiency, conventional_fuel_economy_mpg;  ///< at α̂m = 0
  double g[5], h;
  double engine_speed_rad_s, engine_torque_Nm, engine_power_W, fuel_rate_g_s;
  double conventional_fuel_rate_g_s;
  int evaluations;
};

/// Averages of one vehicle over the cycle.
struct ReferenceFigures {
  double avg_efficiency_pct = 0;     ///< mean of Η over all samples × 100 (the thesis' metric)
  double avg_fuel_economy_mpg = 0;   ///< mean of the instantaneous mpg (the thesis' metric)
  double cycle_fuel_economy_mpg = 0; ///< distance / fuel volume (Σ v dt over Σ ṁf dt / ρf)
  double fuel_g = 0;                 ///< Σ ṁf dt (no idle fuel: the quasi-static model has none)
};

struct ReferenceResult {
  std::string cycle;
  ReferenceAlgorithm algorithm = ReferenceAlgorithm::thesis;
  std::vector<ReferenceSample> samples;
  ReferenceFigures conventional, hybrid;
  int active_samples = 0;         ///< samples with α̂m > 0
  double distance_m = 0;
  long long evaluations = 0;      ///< objective evaluations of the hybrid run
  double improvement_pct = 0;     ///< avg_fuel_economy_mpg, hybrid over conventional, as the thesis
};

/// Runs both vehicles over `cycle` (speeds in m/s as the caller converted them; the thesis'
/// preprocessing uses kThesisMphToMs and the backward-difference acceleration).
/// `cal` defaults to the thesis' Ranger 1997 (Appendix A).
ReferenceResult run_reference(const Cycle& cycle, ReferenceAlgorithm algorithm,
                              const hhv::model::Calibration<double>& cal = {});

/// The JSON object of `hhv reference --json`.
nlohmann::json to_json(const ReferenceResult& r);

/// A readable table like the thesis' Tables 4-1/4-2.
std::string to_table(const ReferenceResult& r);

}  // namespace hhv::sim
