// Offline generation of the α̂m calibration maps: node values from a dense search of Η over α̂m,
// fallbacks verified per cell, cells that miss the online search split until they do not.
#include "sim/alpha_maps.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

namespace hhv::sim {
namespace {

using model::BsfcPolynomial;
using model::Calibration;

constexpr double kMinusInf = -std::numeric_limits<double>::infinity();
constexpr int kScanPoints = 128;      // α̂m = i / 128 scanned for the branches of Η(α̂m)
constexpr int kGoldenSteps = 40;      // refinement of the best branch
constexpr double kInvPhi = 0.6180339887498949;

/// Η at α̂m from a prepared point, −∞ when g1–g3 fail or Η is NaN.
double score(const Calibration<double>& cal, const BsfcPolynomial<double>& bsfc,
             const model::WheelPoint<double>& p, double alpha) {
  const model::Score<double> s = model::score_at_wheel(cal, bsfc, p, alpha);
  if (!s.engine_feasible || !(s.overall_efficiency == s.overall_efficiency)) return kMinusInf;
  return s.overall_efficiency;
}

/// The branches of Η(α̂m) at one node.
struct Branches {
  double high = -1.0;  ///< α̂m of the branch with the larger α̂m (−1: none)
  double low = -1.0;   ///< α̂m of the other (equal to high with one branch)
  double high_minus_low = 0.0;  ///< Η(high) − Η(low)
};

/// Golden-section refinement of a scanned local maximum at i / kScanPoints; returns α̂m and Η.
std::pair<double, double> refine(const Calibration<double>& cal, const BsfcPolynomial<double>& bsfc,
                                 const model::WheelPoint<double>& p, int i, double eta_i) {
  double lo = double(i - 1) / kScanPoints;
  double hi = i == kScanPoints ? 1.0 : double(i + 1) / kScanPoints;
  double alpha = double(i) / kScanPoints, eta = eta_i;
  double x1 = hi - kInvPhi * (hi - lo), x2 = lo + kInvPhi * (hi - lo);
  double s1 = score(cal, bsfc, p, x1), s2 = score(cal, bsfc, p, x2);
  for (int k = 0; k < kGoldenSteps; ++k) {
    if (s1 >= s2) {
      hi = x2; x2 = x1; s2 = s1;
      x1 = hi - kInvPhi * (hi - lo);
      s1 = score(cal, bsfc, p, x1);
    } else {
      lo = x1; x1 = x2; s1 = s2;
      x2 = lo + kInvPhi * (hi - lo);
      s2 = score(cal, bsfc, p, x2);
    }
    if (s1 > eta) { eta = s1; alpha = x1; }
    if (s2 > eta) { eta = s2; alpha = x2; }
  }
  return {alpha, eta};
}

/// The node's branches: the two best local maxima of Η over (0, 1] that are not the descent
/// from α̂m = 0 (what a switch from the conventional vehicle goes to), from a scan of
/// kScanPoints + 1 points refined by golden section; the online search's choice replaces the
/// best when it is better. No branch (Η only falls from α̂m = 0, or nothing is feasible): −1.
Branches node_branches(const Calibration<double>& cal, const BsfcPolynomial<double>& bsfc,
                       double w, double torque, double xi) {
  const model::WheelPoint<double> p = model::prepare_wheel_point(cal, w, torque, xi);
  std::array<double, kScanPoints + 1> s{};
  for (int i = 0; i <= kScanPoints; ++i) s[i] = score(cal, bsfc, p, double(i) / kScanPoints);
  std::vector<std::pair<double, double>> maxima;  // (Η, α̂m)
  for (int i = 1; i <= kScanPoints; ++i) {
    if (s[i] == kMinusInf) continue;
    const bool left = s[i] >= s[i - 1];
    const bool right = i == kScanPoints || s[i] >= s[i + 1];
    if (left && right) {
      const auto [alpha, eta] = refine(cal, bsfc, p, i, s[i]);
      maxima.push_back({eta, alpha});
    }
  }
  std::sort(maxima.begin(), maxima.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  const model::Choice<double> online = model::optimise_at_wheel(cal, bsfc, w, torque, xi);
  if (online.motor_displacement_ratio > 0.0 &&
      (maxima.empty() || online.at_choice.overall_efficiency > maxima[0].first)) {
    if (maxima.empty()) maxima.push_back({0.0, 0.0});
    maxima[0] = {online.at_choice.overall_efficiency, online.motor_displacement_ratio};
  }
  Branches b;
  if (maxima.empty()) return b;
  if (maxima.size() == 1) {
    b.high = b.low = maxima[0].second;
    return b;
  }
  const auto& first = maxima[0];
  const auto& second = maxima[1];
  const bool first_high = first.second >= second.second;
  b.high = first_high ? first.second : second.second;
  b.low = first_high ? second.second : first.second;
  b.high_minus_low = first_high ? first.first - second.first : second.first - first.first;
  return b;
}

/// The wheel speed band of gear g (1..5) with a margin, rad/s: Table 3-7's shift speeds ± 1 m/s,
/// from the activation speed in gear 1 to 40 m/s in gear 5.
std::pair<double, double> speed_band(const Calibration<double>& cal, int g) {
  const double r = cal.wheel_radius_m;
  const double lo = g == 1 ? 0.5 * r : cal.gear_upshift_speed_m_s[g - 2] - 1.0;
  const double hi = g == 5 ? 40.0 : cal.gear_upshift_speed_m_s[g - 1] + 1.0;
  return {std::max(lo, 0.5 * r) / r, hi / r};
}

/// The largest wheel torque demand of gear g worth a table: 1.2 × the wheel torque of the
/// engine's WOT maximum (Eq. 2.49) through gearbox and differential (Eq. 2.40 at α̂m = 0).
double torque_top(const Calibration<double>& cal, int g) {
  double wot = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    const double we = cal.engine_min_speed_rad_s +
                      (cal.engine_max_speed_rad_s - cal.engine_min_speed_rad_s) * k / 1000.0;
    wot = std::max(wot, model::wot_torque_Nm(cal, we));
  }
  return 1.2 * wot * model::gear_ratio(cal, g) * cal.differential_ratio / 2.0;
}

/// Fills the nodes without a branch (value < 0) with the mean of their filled 4-neighbours,
/// sweep after sweep; a gear with no branch anywhere is all 0.
void fill_empty(std::vector<double>& a, std::size_t ns, std::size_t nt) {
  for (std::size_t sweep = 0; sweep < ns + nt; ++sweep) {
    bool empty_left = false;
    std::vector<double> next = a;
    for (std::size_t i = 0; i < ns; ++i) {
      for (std::size_t j = 0; j < nt; ++j) {
        if (a[i * nt + j] >= 0.0) continue;
        double sum = 0.0;
        int n = 0;
        auto take = [&](std::size_t ii, std::size_t jj) {
          if (a[ii * nt + jj] >= 0.0) { sum += a[ii * nt + jj]; ++n; }
        };
        if (i > 0) take(i - 1, j);
        if (i + 1 < ns) take(i + 1, j);
        if (j > 0) take(i, j - 1);
        if (j + 1 < nt) take(i, j + 1);
        if (n > 0) next[i * nt + j] = sum / n; else empty_left = true;
      }
    }
    a = next;
    if (!empty_left) return;
  }
  for (double& x : a) if (x < 0.0) x = 0.0;
}

/// The cell's fallback code: 0 when α̂m = 0 is feasible at every sample of the cell where the
/// online search finds anything feasible; else the grid value code / kFallbackSteps feasible at
/// the most samples, then with the best worst Η. Sets `complete` when the code is feasible at
/// every sample where something is.
std::uint8_t fallback_code(const Calibration<double>& cal, const BsfcPolynomial<double>& bsfc,
                           double xi, double w0, double w1, double t0, double t1, int n,
                           bool& complete) {
  std::vector<model::WheelPoint<double>> points;
  std::vector<bool> needed;
  bool zero_ok = true;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      const double w = w0 + (w1 - w0) * a / (n - 1);
      const double t = t0 + (t1 - t0) * b / (n - 1);
      points.push_back(model::prepare_wheel_point(cal, w, t, xi));
      const model::Choice<double> online = model::optimise_at_wheel(cal, bsfc, w, t, xi);
      const bool need = online.at_choice.engine_feasible();
      needed.push_back(need);
      if (need && score(cal, bsfc, points.back(), 0.0) == kMinusInf) zero_ok = false;
    }
  }
  complete = true;
  if (zero_ok) return 0;
  int best_code = 0, best_count = -1;
  double best_worst = kMinusInf;
  for (int code = 0; code <= control::kFallbackSteps; ++code) {
    const double alpha = double(code) / control::kFallbackSteps;
    int count = 0, wanted = 0;
    double worst = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < points.size(); ++k) {
      if (!needed[k]) continue;
      ++wanted;
      const double s = score(cal, bsfc, points[k], alpha);
      if (s != kMinusInf) { ++count; worst = std::min(worst, s); }
    }
    if (count > best_count || (count == best_count && worst > best_worst)) {
      best_code = code; best_count = count; best_worst = worst;
    }
    if (code == control::kFallbackSteps) complete = best_count == wanted;
  }
  return static_cast<std::uint8_t>(best_code);
}

/// Fills `table`'s α̂m and fallbacks for its axes.
void fill_table(const Calibration<double>& cal, const BsfcPolynomial<double>& bsfc, int g,
                const AlphaMapOptions& options, GearTable& table) {
  const double xi = model::gear_ratio(cal, g);
  const std::size_t ns = table.speed_rad_s.size(), nt = table.torque_Nm.size();
  std::vector<double> high(ns * nt), low(ns * nt), diff(ns * nt);
  for (std::size_t i = 0; i < ns; ++i) {
    for (std::size_t j = 0; j < nt; ++j) {
      const Branches b = node_branches(cal, bsfc, table.speed_rad_s[i], table.torque_Nm[j], xi);
      high[i * nt + j] = b.high;
      low[i * nt + j] = b.low;
      diff[i * nt + j] = b.high < 0.0 ? -1.0 : 0.0;  // the empty nodes of high, for fill_empty
      if (b.high >= 0.0) diff[i * nt + j] = b.high_minus_low + 1.0;  // shifted: ≥ 0 when known
    }
  }
  fill_empty(high, ns, nt);
  fill_empty(low, ns, nt);
  fill_empty(diff, ns, nt);
  auto to_float = [](const std::vector<double>& v, double shift, std::vector<float>& out) {
    out.resize(v.size());
    for (std::size_t k = 0; k < v.size(); ++k) out[k] = static_cast<float>(v[k] - shift);
  };
  to_float(high, 0.0, table.alpha_high);
  to_float(low, 0.0, table.alpha_low);
  to_float(diff, 1.0, table.high_minus_low);
  for (float& x : table.alpha_high) x = std::clamp(x, 0.0f, 1.0f);
  for (float& x : table.alpha_low) x = std::clamp(x, 0.0f, 1.0f);
  table.fallback.assign((ns - 1) * (nt - 1), 0);
  table.cells_without_fallback = 0;
  for (std::size_t i = 0; i + 1 < ns; ++i) {
    for (std::size_t j = 0; j + 1 < nt; ++j) {
      bool complete = true;
      table.fallback[i * (nt - 1) + j] = fallback_code(
          cal, bsfc, xi, table.speed_rad_s[i], table.speed_rad_s[i + 1], table.torque_Nm[j],
          table.torque_Nm[j + 1], options.fallback_samples, complete);
      if (!complete) ++table.cells_without_fallback;
    }
  }
}

/// A GearMap view of one table.
control::GearMap gear_view(const GearTable& t) {
  return control::GearMap{t.speed_rad_s.data(), static_cast<std::uint16_t>(t.speed_rad_s.size()),
                          t.torque_Nm.data(), static_cast<std::uint16_t>(t.torque_Nm.size()),
                          t.alpha_high.data(), t.alpha_low.data(), t.high_minus_low.data(),
                          t.fallback.data()};
}

/// Checks gear g's table at its check points; returns, per speed and torque interval, whether
/// a cell in it missed, and writes the statistics into `table`.
void check_table(const Calibration<double>& cal, const BsfcPolynomial<double>& bsfc, int g,
                 const AlphaMapOptions& options, GearTable& table,
                 std::vector<bool>& split_speed, std::vector<bool>& split_torque) {
  control::AlphaMap map{};
  map.gears[g - 1] = gear_view(table);
  const std::size_t ns = table.speed_rad_s.size(), nt = table.torque_Nm.size();
  split_speed.assign(ns - 1, false);
  split_torque.assign(nt - 1, false);
  table.check_points = 0;
  table.misses = 0;
  table.worst_shortfall = 0.0;
  const int c = options.check_points_per_cell;
  for (std::size_t i = 0; i + 1 < ns; ++i) {
    for (std::size_t j = 0; j + 1 < nt; ++j) {
      for (int a = 0; a < c; ++a) {
        for (int b = 0; b < c; ++b) {
          const double fw = (a + 0.5) / c, ft = (b + 0.5) / c;
          const double w = table.speed_rad_s[i] + (table.speed_rad_s[i + 1] - table.speed_rad_s[i]) * fw;
          const double t = table.torque_Nm[j] + (table.torque_Nm[j + 1] - table.torque_Nm[j]) * ft;
          const MapComparison m = compare_with_online(cal, bsfc, map, g, w, t);
          ++table.check_points;
          table.worst_shortfall = std::max(table.worst_shortfall, m.shortfall());
          if (m.shortfall() > options.tolerance) {
            ++table.misses;
            split_speed[i] = true;
            split_torque[j] = true;
          }
        }
      }
    }
  }
}

/// The axis with each flagged interval split at its midpoint (geometric for torque).
std::vector<float> split_axis(const std::vector<float>& axis, const std::vector<bool>& split,
                              bool geometric, std::size_t limit) {
  std::vector<float> out;
  for (std::size_t k = 0; k + 1 < axis.size(); ++k) {
    out.push_back(axis[k]);
    if (split[k] && axis.size() + (out.size() - k) < limit + 1) {
      const double a = axis[k], b = axis[k + 1];
      const float mid = static_cast<float>(geometric && a > 0.0 ? std::sqrt(a * b) : 0.5 * (a + b));
      if (mid > axis[k] && mid < axis[k + 1]) out.push_back(mid);
    }
  }
  out.push_back(axis.back());
  return out;
}

std::string float_text(float x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", static_cast<double>(x));
  std::string s = text;
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s + "f";
}

}  // namespace

std::size_t AlphaMaps::bytes() const {
  std::size_t n = 0;
  for (const GearTable& t : gears) {
    n += sizeof(float) * (t.speed_rad_s.size() + t.torque_Nm.size() + t.alpha_high.size() +
                          t.alpha_low.size() + t.high_minus_low.size());
    n += t.fallback.size();
  }
  return n;
}

MapComparison compare_with_online(const Calibration<double>& cal,
                                  const BsfcPolynomial<double>& bsfc, const control::AlphaMap& map,
                                  int gear, double wheel_speed_rad_s, double wheel_torque_Nm) {
  MapComparison m;
  const double xi = model::gear_ratio(cal, gear);
  const model::Choice<double> online =
      model::optimise_at_wheel(cal, bsfc, wheel_speed_rad_s, wheel_torque_Nm, xi);
  m.online_alpha = online.motor_displacement_ratio;
  m.online_efficiency =
      online.at_choice.engine_feasible() ? online.at_choice.overall_efficiency : -1.0;
  const control::MapChoice<double> c = control::choose_from_map(
      cal, bsfc, map, gear, wheel_speed_rad_s, wheel_torque_Nm, 1.0);
  m.map_alpha = c.motor_displacement_ratio;
  m.map_efficiency = c.chosen_known && c.chosen_feasible ? c.chosen_efficiency : -1.0;
  m.map_evaluations = c.evaluations;
  m.used_fallback = c.used_fallback;
  return m;
}

AlphaMaps generate_alpha_maps(const Calibration<double>& cal, const AlphaMapOptions& options) {
  AlphaMaps maps;
  maps.options = options;
  const BsfcPolynomial<double> bsfc = model::scaled_bsfc_polynomial(cal);
  for (int g = 1; g <= control::kMapGears; ++g) {
    GearTable& t = maps.gears[g - 1];
    const auto [w_lo, w_hi] = speed_band(cal, g);
    for (int k = 0; k <= 6; ++k) t.speed_rad_s.push_back(static_cast<float>(w_lo + (w_hi - w_lo) * k / 6));
    const double t_top = torque_top(cal, g);
    for (double x = 1.0; x < t_top; x *= options.torque_ratio) {
      t.torque_Nm.push_back(static_cast<float>(x));
    }
    t.torque_Nm.push_back(static_cast<float>(t_top));
    for (int round = 0;; ++round) {
      fill_table(cal, bsfc, g, options, t);
      std::vector<bool> split_speed, split_torque;
      check_table(cal, bsfc, g, options, t, split_speed, split_torque);
      if (t.misses == 0 || round >= options.max_refinements) break;
      std::vector<float> speed = split_axis(t.speed_rad_s, split_speed, false, options.max_breakpoints);
      std::vector<float> torque = split_axis(t.torque_Nm, split_torque, true, options.max_breakpoints);
      if (speed.size() == t.speed_rad_s.size() && torque.size() == t.torque_Nm.size()) break;
      t.speed_rad_s = speed;
      t.torque_Nm = torque;
    }
  }
  return maps;
}

control::AlphaMap view_of(const AlphaMaps& maps) {
  control::AlphaMap map{};
  for (int g = 0; g < control::kMapGears; ++g) map.gears[g] = gear_view(maps.gears[g]);
  return map;
}

std::string alpha_map_header(const AlphaMaps& maps) {
  std::ostringstream o;
  o << "// GENERATED by `hhv maps` (host/sim/alpha_maps.cpp) from the default model calibration;\n"
       "// do not edit. Regenerate: build/bin/hhv maps --output\n"
       "//   firmware/include/hhv/control/generated/alpha_map.hpp (docs/controller.md, Map mode)\n"
       "#pragma once\n#include <cstdint>\n\n#include \"hhv/control/map_table.hpp\"\n\n"
       "namespace hhv::control::generated {\n\n";
  o << "// " << maps.bytes() << " bytes of tables in all; per gear: breakpoints (speed x torque),"
       " check points, misses.\n";
  for (int g = 1; g <= control::kMapGears; ++g) {
    const GearTable& t = maps.gears[g - 1];
    o << "// gear " << g << ": " << t.speed_rad_s.size() << " x " << t.torque_Nm.size() << ", "
      << t.check_points << " check points, " << t.misses << " above "
      << maps.options.tolerance << "\n";
  }
  o << "\n";
  auto floats = [&](const char* name, const char* what, int g, const std::vector<float>& v,
                    std::size_t per_line) {
    o << "/// Gear " << g << ": " << what << "\n";
    o << "inline constexpr float kGear" << g << name << "[" << v.size() << "] = {";
    for (std::size_t k = 0; k < v.size(); ++k) {
      o << (k % per_line == 0 ? "\n    " : " ") << float_text(v[k]) << (k + 1 < v.size() ? "," : "");
    }
    o << "};\n";
  };
  for (int g = 1; g <= control::kMapGears; ++g) {
    const GearTable& t = maps.gears[g - 1];
    floats("Speed", "wheel speed breakpoints, rad/s.", g, t.speed_rad_s, 6);
    floats("Torque", "wheel torque demand breakpoints, N m per wheel.", g, t.torque_Nm, 6);
    floats("High", "alpha_m of the high branch per (speed, torque), row-major by speed.", g,
           t.alpha_high, 6);
    floats("Low", "alpha_m of the low branch, same layout.", g, t.alpha_low, 6);
    floats("HighMinusLow", "efficiency of the high branch minus the low one, same layout.", g,
           t.high_minus_low, 6);
    o << "/// Gear " << g << ": fallback codes per cell (alpha_m = code / kFallbackSteps).\n";
    o << "inline constexpr std::uint8_t kGear" << g << "Fallback[" << t.fallback.size() << "] = {";
    for (std::size_t k = 0; k < t.fallback.size(); ++k) {
      o << (k % 16 == 0 ? "\n    " : " ") << static_cast<int>(t.fallback[k])
        << (k + 1 < t.fallback.size() ? "," : "");
    }
    o << "};\n\n";
  }
  o << "/// The maps of gears 1..5 (map_table.hpp). Cost: none at run time (const data).\n";
  o << "inline constexpr AlphaMap kAlphaMap = {{\n";
  for (int g = 1; g <= control::kMapGears; ++g) {
    const GearTable& t = maps.gears[g - 1];
    o << "    {kGear" << g << "Speed, " << t.speed_rad_s.size() << ", kGear" << g << "Torque, "
      << t.torque_Nm.size() << ", kGear" << g << "High, kGear" << g << "Low, kGear" << g
      << "HighMinusLow, kGear" << g << "Fallback},\n";
  }
  o << "}};\n\n}  // namespace hhv::control::generated\n";
  return o.str();
}

std::string alpha_map_summary_json(const AlphaMaps& maps) {
  nlohmann::json j;
  j["bytes"] = maps.bytes();
  j["tolerance"] = maps.options.tolerance;
  for (int g = 1; g <= control::kMapGears; ++g) {
    const GearTable& t = maps.gears[g - 1];
    j["gears"].push_back({{"gear", g},
                          {"speed_breakpoints", t.speed_rad_s.size()},
                          {"torque_breakpoints", t.torque_Nm.size()},
                          {"check_points", t.check_points},
                          {"misses", t.misses},
                          {"worst_shortfall", t.worst_shortfall},
                          {"cells_without_fallback", t.cells_without_fallback}});
  }
  return j.dump();
}

}  // namespace hhv::sim
