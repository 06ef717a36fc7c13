// The driver's view of the drive cycle: linear interpolation of the schedule with a cursor,
// the segment slope as reference acceleration.
#include "plant/cycle_reference.hpp"

namespace hhv::plant {

CycleSample CycleReference::sample_slow(double abs_t) {
  const auto& t = cycle_.time_s;
  const auto& v = cycle_.speed_m_s;
  const std::size_t n = t.size();
  if (n == 0) return {};
  if (n == 1) return {v[0], 0.0};
  if (abs_t <= t.front()) {
    segment_ = 0;
    // Before the start the schedule's first speed holds; the first segment's slope applies
    // only once time has started.
    if (abs_t < t.front()) return {v[0], 0.0};
  }
  if (abs_t >= t.back()) {
    segment_ = n - 2;
    return {v.back(), 0.0};
  }
  if (abs_t < t[segment_]) segment_ = 0;  // rewind (not used by the plant)
  while (segment_ + 2 < n && abs_t >= t[segment_ + 1]) ++segment_;
  if (slope_segment_ != segment_) {  // one divide per segment, not per sample
    slope_segment_ = segment_;
    slope_ = (v[segment_ + 1] - v[segment_]) / (t[segment_ + 1] - t[segment_]);
    segment_start_s_ = t[segment_];
    segment_end_s_ = t[segment_ + 1];
    segment_speed_m_s_ = v[segment_];
  }
  return {v[segment_] + slope_ * (abs_t - t[segment_]), slope_};
}

}  // namespace hhv::plant
