// The 5-speed manual gearbox and its speed-based shift schedule (Table 3-7), as Appendix A
// codes it: gear g is used while vx ≤ the upper speed of gear g (first gear also at vx ≤ 0).
#pragma once

#include "calibration.hpp"

namespace hhv::model {

/// Selected gear (1..5) for a vehicle speed (Table 3-7). Costs at most four comparisons.
/// A NaN speed selects 5th gear (all comparisons fail), as MATLAB's if/elseif chain would.
template <typename Real>
int gear_for_speed(const Calibration<Real>& cal, Real vehicle_speed_m_s) {
  for (int g = 0; g < 4; ++g) {
    if (vehicle_speed_m_s <= cal.gear_upshift_speed_m_s[g]) return g + 1;
  }
  return 5;
}

/// Mechanical transmission ratio Ξt of a gear 1..5 (Table 3-7); out-of-range gears clamp.
template <typename Real>
Real gear_ratio(const Calibration<Real>& cal, int gear) {
  if (gear < 1) gear = 1;
  if (gear > 5) gear = 5;
  return cal.gear_ratios[gear - 1];
}

}  // namespace hhv::model
