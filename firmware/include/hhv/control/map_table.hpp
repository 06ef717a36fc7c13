// The layout of the calibration maps of α̂m (per gear over wheel speed × wheel torque demand: two
// branches of Η's maxima, their Η difference, a feasible fallback per cell) and their lookup.
#pragma once
#include <cstdint>

namespace hhv::control {

/// Fallback codes are grid values α̂m = code / kFallbackSteps (0 … kFallbackSteps).
inline constexpr int kFallbackSteps = 64;

/// Number of gears with a table (1..5, Table 3-7).
inline constexpr int kMapGears = 5;

/// The map of one gear: breakpoints (strictly ascending) of wheel speed and wheel torque demand;
/// at every breakpoint pair the α̂m of the two best local maxima of Η(α̂m) (Eq. 2.54) on (0, 1],
/// `high` the larger α̂m, `low` the smaller (equal where Η has one), and Η(high) − Η(low); one
/// fallback code per cell. Each branch moves smoothly with the operating point, the optimum
/// jumps between them where the difference changes sign: interpolating the branches apart and
/// the difference for the switch keeps the candidate off the valley between them. The tables
/// are float on every build: the float ECU and the double host read the same numbers. Plain
/// data pointing at const tables in flash (the generated header holds them); no ownership.
struct GearMap {
  const float* speed_rad_s;      ///< wheel speed ωw breakpoints, `speed_count` of them
  std::uint16_t speed_count;     ///< ≥ 2
  const float* torque_Nm;        ///< wheel torque demand Tw breakpoints, `torque_count` of them
  std::uint16_t torque_count;    ///< ≥ 2
  const float* alpha_high;       ///< α̂m of the high branch at (i, j): [i × torque_count + j]
  const float* alpha_low;        ///< α̂m of the low branch, same layout
  const float* high_minus_low;   ///< Η(high) − Η(low), same layout
  const std::uint8_t* fallback;  ///< per cell (i, j): fallback[i × (torque_count − 1) + j]
};

/// The maps of every gear; gear g is gears[g − 1].
struct AlphaMap {
  GearMap gears[kMapGears];
};

/// What the map says at one operating point.
template <typename Real>
struct MapPoint {
  Real candidate = Real(0);  ///< bilinear α̂m of the better branch, in [0, 1]
  Real fallback = Real(0);   ///< the cell's fallback α̂m (known feasible over the cell)
  bool valid = false;        ///< false for a gear outside 1..5 (both then 0)
};

namespace detail {

/// Index i of the interval [axis[i], axis[i + 1]] holding x (x clamped into the axis' range),
/// for an ascending axis of `count` ≥ 2 breakpoints. Returns i in [0, count − 2]. Cost: a
/// binary search, at most 16 halvings (count ≤ 65535); a NaN x gives 0.
template <typename Real>
std::uint16_t map_interval(const float* axis, std::uint16_t count, Real x) noexcept {
  std::uint16_t lo = 0;
  std::uint16_t hi = static_cast<std::uint16_t>(count - 1U);
  for (int k = 0; k < 16 && hi - lo > 1; ++k) {  // bounded: 16 halvings cover 65535 points
    const std::uint16_t mid = static_cast<std::uint16_t>((lo + hi) / 2U);
    if (x >= static_cast<Real>(axis[mid])) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

/// The weight of the upper breakpoint for x in [a, b], clamped to [0, 1] (x outside the axis
/// is held at its end). Returns the weight; NaN gives 0. Cost: one division.
template <typename Real>
Real map_weight(Real a, Real b, Real x) noexcept {
  const Real t = (x - a) / (b - a);
  if (!(t > Real(0))) return Real(0);
  if (t > Real(1)) return Real(1);
  return t;
}

}  // namespace detail

/// The map of gear `gear` at wheel speed `wheel_speed_rad_s` and torque demand `wheel_torque_Nm`,
/// from the four corners of the cell holding the point (a point outside the axes is held at the
/// nearest edge): the bilinear Η(high) − Η(low) picks the branch, whose bilinear α̂m is the
/// candidate; and that cell's fallback. Returns MapPoint::valid = false for a gear outside 1..5.
/// Cost: two binary searches (≤ 16 steps each), two divisions, 12 multiply-adds; no model
/// evaluation.
template <typename Real>
MapPoint<Real> map_lookup(const AlphaMap& map, int gear, Real wheel_speed_rad_s,
                          Real wheel_torque_Nm) noexcept {
  MapPoint<Real> p{};
  if (gear < 1 || gear > kMapGears) return p;
  const GearMap& m = map.gears[gear - 1];
  const std::uint16_t i = detail::map_interval(m.speed_rad_s, m.speed_count, wheel_speed_rad_s);
  const std::uint16_t j = detail::map_interval(m.torque_Nm, m.torque_count, wheel_torque_Nm);
  const Real u = detail::map_weight(static_cast<Real>(m.speed_rad_s[i]),
                                    static_cast<Real>(m.speed_rad_s[i + 1]), wheel_speed_rad_s);
  const Real v = detail::map_weight(static_cast<Real>(m.torque_Nm[j]),
                                    static_cast<Real>(m.torque_Nm[j + 1]), wheel_torque_Nm);
  const std::uint32_t n = m.torque_count;
  const std::uint32_t k00 = static_cast<std::uint32_t>(i) * n + j;
  const std::uint32_t k10 = k00 + n;
  // Bilinear in the cell: along torque at both speeds, then along speed.
  auto bilinear = [&](const float* t) {
    const Real a00 = static_cast<Real>(t[k00]), a01 = static_cast<Real>(t[k00 + 1]);
    const Real a10 = static_cast<Real>(t[k10]), a11 = static_cast<Real>(t[k10 + 1]);
    const Real low = a00 + (a01 - a00) * v;
    const Real high = a10 + (a11 - a10) * v;
    return low + (high - low) * u;
  };
  const bool high_branch = !(bilinear(m.high_minus_low) < Real(0));
  Real c = bilinear(high_branch ? m.alpha_high : m.alpha_low);
  if (!(c > Real(0))) c = Real(0);
  if (c > Real(1)) c = Real(1);
  p.candidate = c;
  const std::uint32_t cell = static_cast<std::uint32_t>(i) * (n - 1U) + j;
  p.fallback = static_cast<Real>(m.fallback[cell]) / static_cast<Real>(kFallbackSteps);
  if (p.fallback > Real(1)) p.fallback = Real(1);
  p.valid = true;
  return p;
}

}  // namespace hhv::control
