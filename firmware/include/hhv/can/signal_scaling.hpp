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

/// The same as scale_to_raw, bit for bit, for a signal whose raw range fits 32 bits
/// (INT32_MIN <= raw_min <= raw_max <= INT32_MAX): the same status for every input and the same
/// raw value, computed without 64-bit integers. floor(scaled + 0.5) is taken as the conversion to
/// int32 (which truncates toward zero: one VCVT on a Cortex-M4F) corrected by one for negative
/// non-integers; halves still round up. A rounded value outside int32 is out_of_range (it is
/// outside [raw_min, raw_max] too). Returns not_finite for NaN/inf, out_of_range outside
/// [raw_min, raw_max] (then `raw` is untouched), else ok. Cost: one divide, four compares, one
/// float->int32 and one int32->float conversion.
template <typename Real>
inline Status scale_to_raw32(Real value, Real factor, Real offset, std::int32_t raw_min,
                             std::int32_t raw_max, std::int32_t& raw) noexcept {
  if (!std::isfinite(value)) {
    return Status::not_finite;
  }
  const Real scaled = (value - offset) / factor;
  // The same first test as scale_to_raw: a huge value never reaches the integer conversion.
  if (!(scaled >= static_cast<Real>(raw_min) - Real(0.5)) ||
      !(scaled < static_cast<Real>(raw_max) + Real(0.5))) {
    return Status::out_of_range;
  }
  const Real half_up = scaled + Real(0.5);
  // -2^31 and 2^31 are exact in float and double; inside them the conversion is defined.
  if (!(half_up >= Real(-2147483648.0)) || !(half_up < Real(2147483648.0))) {
    return Status::out_of_range;
  }
  auto rounded = static_cast<std::int32_t>(half_up);  // toward zero
  // Exact compare: |rounded| < 2^24 or half_up was already an integer (float), always (double).
  // rounded > half_up >= -2^31 means rounded >= -2^31 + 1, so the decrement cannot overflow.
  if (static_cast<Real>(rounded) > half_up) {
    --rounded;  // floor of a negative non-integer
  }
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

/// Physical value of a signed raw value of a field of up to 32 bits: raw * factor + offset, the
/// same value as the std::int64_t overload (both conversions round to nearest). Returns the
/// value. Cost: one int32->Real conversion (one VCVT on a Cortex-M4F), one multiply, one add.
template <typename Real>
constexpr Real raw_to_scaled(std::int32_t raw, Real factor, Real offset) noexcept {
  return static_cast<Real>(raw) * factor + offset;
}

/// Physical value of an unsigned raw value of a field of up to 32 bits: raw * factor + offset,
/// the same value as the std::int64_t overload. Returns the value. Cost: one uint32->Real
/// conversion, one multiply, one add.
template <typename Real>
constexpr Real raw_to_scaled(std::uint32_t raw, Real factor, Real offset) noexcept {
  return static_cast<Real>(raw) * factor + offset;
}

}  // namespace hhv::can
