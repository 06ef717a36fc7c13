// Offline generation of the controller's calibration maps of α̂m (map mode, docs/controller.md):
// the optimum over gear × wheel speed × torque demand, adaptively refined, written as a header.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "hhv/control/map_chooser.hpp"
#include "hhv/control/map_table.hpp"
#include "hhv/model/model.hpp"

namespace hhv::sim {

/// How the maps are generated and checked.
struct AlphaMapOptions {
  /// Largest shortfall of the map's Η (Eq. 2.54) below the online search's allowed at a check
  /// point (absolute): 8e-5, a margin under the 1e-4 (0.01 efficiency points) required of
  /// every cycle sample, for the points between the check points.
  double tolerance = 8e-5;
  int check_points_per_cell = 5;  ///< check points per cell and axis (interior, evenly spread)
  int fallback_samples = 5;       ///< fallback feasibility samples per cell and axis (edges in)
  int max_refinements = 12;       ///< rounds of splitting the cells that miss
  /// Ratio of the first torque breakpoints (1, r, r², … N·m): √2 resolves ψ ∝ 1/Tw (Eq. 2.39)
  /// where it varies fastest and leaves no cell too coarse for its check points.
  double torque_ratio = 1.4142135623730951;
  std::size_t max_breakpoints = 64;  ///< per axis and gear
};

/// The map of one gear as the generator holds it (the same layout as control::GearMap).
struct GearTable {
  std::vector<float> speed_rad_s;     ///< ascending wheel speed breakpoints
  std::vector<float> torque_Nm;       ///< ascending wheel torque demand breakpoints
  std::vector<float> alpha_high;      ///< α̂m of the high branch per breakpoint pair, by speed
  std::vector<float> alpha_low;       ///< α̂m of the low branch, same layout
  std::vector<float> high_minus_low;  ///< Η(high) − Η(low), same layout
  std::vector<std::uint8_t> fallback; ///< per cell, α̂m = code / control::kFallbackSteps
  long check_points = 0;              ///< check points of the last round
  long misses = 0;                    ///< of them, shortfall above the tolerance
  double worst_shortfall = 0.0;       ///< the largest shortfall at a check point
  long cells_without_fallback = 0;    ///< cells where no grid value is feasible at every sample
};

/// The maps of gears 1..5 and how they were made.
struct AlphaMaps {
  std::array<GearTable, control::kMapGears> gears;
  AlphaMapOptions options;
  /// Bytes of const data (axes, tables, fallback codes) of all gears.
  std::size_t bytes() const;
};

/// Η shortfall of the map choice against the online search at one point.
struct MapComparison {
  double online_efficiency = 0.0;  ///< Η of optimise_at_wheel's choice (−1: nothing feasible)
  double map_efficiency = 0.0;     ///< Η of choose_from_map's choice (−1: nothing feasible)
  double online_alpha = 0.0;       ///< α̂m of the online search
  double map_alpha = 0.0;          ///< α̂m of the map
  int map_evaluations = 0;         ///< model evaluations of the map choice
  bool used_fallback = false;      ///< the map's candidate was infeasible
  /// online − map (> 0: the map is worse).
  double shortfall() const { return online_efficiency - map_efficiency; }
};

/// Generates the maps for the model calibration `cal` (the thesis' Appendix A by default).
/// Deterministic. Costs about a second of CPU.
AlphaMaps generate_alpha_maps(const model::Calibration<double>& cal = {},
                              const AlphaMapOptions& options = {});

/// A control::AlphaMap that points into `maps` (valid while `maps` lives, unchanged).
control::AlphaMap view_of(const AlphaMaps& maps);

/// The map's choice (choose_from_map, no CVT ceiling) against optimise_at_wheel (default
/// settings) at one wheel operating point of gear 1..5. Costs ≈ 30 model evaluations.
MapComparison compare_with_online(const model::Calibration<double>& cal,
                                  const model::BsfcPolynomial<double>& bsfc,
                                  const control::AlphaMap& map, int gear,
                                  double wheel_speed_rad_s, double wheel_torque_Nm);

/// The generated header (firmware/include/hhv/control/generated/alpha_map.hpp) for `maps`.
std::string alpha_map_header(const AlphaMaps& maps);

/// One line per gear: breakpoints, bytes, check points and misses, as a JSON object.
std::string alpha_map_summary_json(const AlphaMaps& maps);

}  // namespace hhv::sim
