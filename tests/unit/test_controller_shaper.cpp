// Unit tests of the command shaper: rate limit, engage/release hysteresis against chatter, the
// target deadband, the ramp to 0, and NaN/inf/huge requests never reaching the command.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "hhv/control/command_shaper.hpp"

namespace {

using hhv::control::ControllerCalibration;
using hhv::control::ShaperRequest;
using hhv::control::ShaperState;
using hhv::control::shape_command;

template <typename Real>
ShaperRequest<Real> engage(Real optimum, Real gain) {
  ShaperRequest<Real> r{};
  r.ramp_to_zero = false;
  r.allowed = true;
  r.optimum = optimum;
  r.predicted_gain = gain;
  return r;
}

template <typename Real>
class Shaper : public ::testing::Test {};
using Reals = ::testing::Types<float, double>;
TYPED_TEST_SUITE(Shaper, Reals);

TYPED_TEST(Shaper, RateLimitBoundsEveryStepUpAndDown) {
  using Real = TypeParam;
  const ControllerCalibration<Real> cal{};
  const Real per_step = cal.rate_limit_per_s * cal.step_period_s;
  ShaperState<Real> s{};
  int steps = 0;
  Real prev = 0;
  while (s.command < Real(1) && steps < 100) {
    shape_command(cal, s, engage(Real(1), Real(0.05)));
    EXPECT_LE(s.command - prev, per_step * Real(1.0001));
    EXPECT_GE(s.command, prev);
    prev = s.command;
    ++steps;
  }
  EXPECT_EQ(s.command, Real(1));
  const int full_stroke_steps = static_cast<int>(std::lround(1.0 / static_cast<double>(per_step)));
  EXPECT_GE(full_stroke_steps, 2) << "the default rate limit is a limit";
  EXPECT_EQ(steps, full_stroke_steps) << "0 → 1 at rate_limit_per_s in 10 ms steps";
  ShaperRequest<Real> off{};
  off.ramp_to_zero = false;
  off.allowed = false;
  steps = 0;
  while (s.command > Real(0) && steps < 100) {
    shape_command(cal, s, off);
    EXPECT_LE(prev - s.command, per_step * Real(1.0001));
    prev = s.command;
    ++steps;
  }
  EXPECT_EQ(s.command, Real(0));
  EXPECT_EQ(steps, full_stroke_steps);
}

TYPED_TEST(Shaper, HysteresisStopsChatterWhereAThresholdWouldToggle) {
  using Real = TypeParam;
  // A gain that wobbles across engage_gain every step: 0.0025, 0.0015, 0.0025, ...
  auto run = [](const ControllerCalibration<Real>& cal) {
    ShaperState<Real> s{};
    int toggles = 0;
    bool was = false;
    for (int k = 0; k < 200; ++k) {
      const Real gain = k % 2 == 0 ? Real(0.0025) : Real(0.0015);
      shape_command(cal, s, engage(Real(1), gain));
      toggles += (k > 0 && s.engaged != was);
      was = s.engaged;
    }
    return toggles;
  };
  ControllerCalibration<Real> with{};
  EXPECT_EQ(run(with), 0) << "engaged once, stays engaged above release_gain";
  ControllerCalibration<Real> without{};
  without.release_gain = without.engage_gain;  // a plain threshold
  EXPECT_GT(run(without), 150) << "the same input chatters without hysteresis";
}

TYPED_TEST(Shaper, EngagesAboveEngageGainReleasesBelowReleaseGain) {
  using Real = TypeParam;
  const ControllerCalibration<Real> cal{};
  ShaperState<Real> s{};
  const Real mid = (cal.engage_gain + cal.release_gain) / Real(2);
  shape_command(cal, s, engage(Real(1), mid));
  EXPECT_FALSE(s.engaged) << "between the thresholds a released CVT stays released";
  EXPECT_EQ(s.command, Real(0));
  shape_command(cal, s, engage(Real(1), cal.engage_gain * Real(1.5)));
  EXPECT_TRUE(s.engaged);
  shape_command(cal, s, engage(Real(1), mid));
  EXPECT_TRUE(s.engaged) << "between the thresholds an engaged CVT stays engaged";
  shape_command(cal, s, engage(Real(1), cal.release_gain * Real(0.5)));
  EXPECT_FALSE(s.engaged);
  EXPECT_EQ(s.target, Real(0));
  shape_command(cal, s, engage(Real(0), Real(1)));
  EXPECT_FALSE(s.engaged) << "an optimum of 0 never engages";
}

TYPED_TEST(Shaper, DeadbandHoldsTheTargetAgainstSmallMovesButNotAtTheEnds) {
  using Real = TypeParam;
  ControllerCalibration<Real> cal{};
  EXPECT_EQ(cal.target_deadband, Real(0)) << "off by default";
  cal.target_deadband = Real(0.01);
  ShaperState<Real> s{};
  shape_command(cal, s, engage(Real(0.5), Real(0.01)));
  EXPECT_EQ(s.target, Real(0.5));
  shape_command(cal, s, engage(Real(0.5) + cal.target_deadband * Real(0.5), Real(0.01)));
  EXPECT_EQ(s.target, Real(0.5)) << "inside the deadband";
  shape_command(cal, s, engage(Real(0.5) + cal.target_deadband * Real(2), Real(0.01)));
  EXPECT_EQ(s.target, Real(0.5) + cal.target_deadband * Real(2));
  s.target = Real(0.995);
  shape_command(cal, s, engage(Real(1), Real(0.01)));
  EXPECT_EQ(s.target, Real(1)) << "the end α̂m = 1 is always reached";
  cal.target_deadband = Real(0);
  shape_command(cal, s, engage(Real(0.7), Real(0.01)));
  shape_command(cal, s, engage(Real(0.7001), Real(0.01)));
  EXPECT_EQ(s.target, Real(0.7001)) << "without a deadband the target is the optimum";
}

TYPED_TEST(Shaper, RampToZeroUsesTheDegradedRateAndReleases) {
  using Real = TypeParam;
  const ControllerCalibration<Real> cal{};
  ShaperState<Real> s{};
  s.command = Real(0.73);
  s.engaged = true;
  s.target = Real(1);
  ShaperRequest<Real> r{};  // ramp_to_zero by default
  shape_command(cal, s, r);
  EXPECT_FALSE(s.engaged);
  EXPECT_NEAR(s.command, Real(0.73) - cal.degraded_ramp_per_s * cal.step_period_s, Real(1e-6));
  for (int k = 0; k < 20; ++k) shape_command(cal, s, r);
  EXPECT_EQ(s.command, Real(0));
}

TYPED_TEST(Shaper, NanInfAndHugeRequestsNeverReachTheCommand) {
  using Real = TypeParam;
  const ControllerCalibration<Real> cal{};
  const Real inf = std::numeric_limits<Real>::infinity();
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real bad[] = {nan, inf, -inf, std::numeric_limits<Real>::max(),
                      -std::numeric_limits<Real>::max(), Real(1e30), Real(-5)};
  for (Real optimum : bad) {
    for (Real gain : bad) {
      ShaperState<Real> s{};
      s.command = Real(0.4);
      s.target = Real(0.4);
      s.engaged = true;
      for (int k = 0; k < 3; ++k) {
        shape_command(cal, s, engage(optimum, gain));
        EXPECT_TRUE(std::isfinite(s.command));
        EXPECT_GE(s.command, Real(0));
        EXPECT_LE(s.command, Real(1));
        EXPECT_LE(std::fabs(s.command - Real(0.4)),
                  Real(k + 1) * cal.rate_limit_per_s * cal.step_period_s * Real(1.0001))
            << "even a huge request moves the command by one rate-limited step at most";
      }
    }
  }
  ShaperState<Real> s{};
  shape_command(cal, s, engage(nan, Real(0.01)));
  shape_command(cal, s, engage(Real(1), nan));
  EXPECT_EQ(s.nonfinite_rejections, 2U);
  EXPECT_EQ(s.command, Real(0));
  // A corrupted state is repaired too.
  s.command = nan;
  shape_command(cal, s, engage(Real(1), Real(0.01)));
  EXPECT_TRUE(std::isfinite(s.command));
}

TYPED_TEST(Shaper, RandomRequestsKeepTheCommandFiniteBoundedAndRateLimited) {
  using Real = TypeParam;
  const ControllerCalibration<Real> cal{};
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-2.0, 3.0);
  ShaperState<Real> s{};
  Real prev = 0;
  for (int k = 0; k < 20000; ++k) {
    ShaperRequest<Real> r{};
    r.ramp_to_zero = (rng() % 17U) == 0U;
    r.allowed = (rng() % 5U) != 0U;
    r.optimum = static_cast<Real>(u(rng));
    r.predicted_gain = static_cast<Real>(u(rng) * 0.01);
    shape_command(cal, s, r);
    const Real limit = (r.ramp_to_zero ? cal.degraded_ramp_per_s : cal.rate_limit_per_s) *
                       cal.step_period_s;
    ASSERT_TRUE(std::isfinite(s.command));
    ASSERT_GE(s.command, Real(0));
    ASSERT_LE(s.command, Real(1));
    ASSERT_LE(std::fabs(s.command - prev), limit * Real(1.0001) + Real(2e-6)) << "step " << k;
    prev = s.command;
  }
}

}  // namespace
