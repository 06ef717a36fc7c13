// Physical value <-> raw integer of one DBC signal: phys = raw * factor + offset, with checks.
// Rounds to the nearest raw value and REJECTS (never saturates) values outside [min, max].
#pragma once
#include <cmath>
#include <cstdint>

#include "hhv/can/codec_status.hpp"

namespace hhv::can {

/// Scales a physical value to its raw integer: raw = round((value - offset) / factor), with
/// halves rounded up. `raw_min`/`raw_max` are the raw images of the DBC's [min, max].
/// Returns not_finite for NaN/inf, out_of_range when the rounded raw value leaves
/// [raw_min, raw_max] (then `raw` is untouched), else ok. Cost: one divide, one floor.
template <typename Real>
inline Status scale_to_raw(Real value, Real factor, Real offset, std::int64_t raw_min,
                           std::int64_t raw_max, std::int64_t& raw) noexcept {
  if (!std::isfinite(value)) {
    return Status::not_finite;
  }
  const Real scaled = (value - offset) / factor;
  // Compare before converting, so that a huge value never reaches the integer cast.
  if (!(scaled >= static_cast<Real>(raw_min) - Real(0.5)) ||
      !(scaled < static_cast<Real>(raw_max) + Real(0.5))) {
    return Status::out_of_range;
  }
  auto rounded = static_cast<std::int64_t>(std::floor(scaled + Real(0.5)));
  if (rounded < raw_min || rounded > raw_max) {  // guards the float edge cases of the test above
    return Status::out_of_range;
  }
  raw = rounded;
  return Status::ok;
}

/// Checks an integer-valued signal (factor 1, offset 0) against its DBC [min, max].
/// Returns out_of_range outside it (then `raw` is untouched), else ok. Cost: two compares.
inline Status integer_to_raw(std::int64_t value, std::int64_t raw_min, std::int64_t raw_max,
                             std::int64_t& raw) noexcept {
  if (value < raw_min || value > raw_max) {
    return Status::out_of_range;
  }
  raw = value;
  return Status::ok;
}

/// Physical value of a raw integer: raw * factor + offset.
/// Returns the value. Cost: one multiply, one add.
template <typename Real>
constexpr Real raw_to_scaled(std::int64_t raw, Real factor, Real offset) noexcept {
  return static_cast<Real>(raw) * factor + offset;
}

}  // namespace hhv::can
