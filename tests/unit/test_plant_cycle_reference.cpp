// The driver's reference from a drive cycle: linear interpolation, segment slope, cycles that do
// not start at 0 s, holding the last speed after the end, and rewinding.
#include <gtest/gtest.h>

#include "plant/cycle_reference.hpp"
#include "test_plant_support.hpp"

namespace {

using hhv::plant::CycleReference;
using hhv::plant::testing::make_cycle;

TEST(PlantCycleReference, InterpolatesAndGivesTheSegmentSlope) {
  const auto c = make_cycle("c", {0.0, 1.0, 3.0, 4.0}, {0.0, 2.0, 2.0, 0.0});
  CycleReference ref(c);
  for (int i = 0; i <= 4000; ++i) {
    const double t = i * 0.001;
    const auto s = ref.sample(t);
    double v = 0.0, a = 0.0;
    if (t < 1.0) {
      v = 2.0 * t;
      a = 2.0;
    } else if (t < 3.0) {
      v = 2.0;
      a = 0.0;
    } else if (t < 4.0) {
      v = 2.0 - 2.0 * (t - 3.0);
      a = -2.0;
    }
    ASSERT_NEAR(s.speed_m_s, v, 1e-12) << t;
    ASSERT_DOUBLE_EQ(s.accel_m_s2, a) << t;
  }
  const auto after = ref.sample(10.0);  // after the end: last speed, no acceleration
  EXPECT_DOUBLE_EQ(after.speed_m_s, 0.0);
  EXPECT_DOUBLE_EQ(after.accel_m_s2, 0.0);
  const auto back = ref.sample(0.5);  // an earlier time rewinds
  EXPECT_NEAR(back.speed_m_s, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(back.accel_m_s2, 2.0);
}

TEST(PlantCycleReference, TimeCountsFromTheCyclesFirstSample) {
  const auto c = make_cycle("late", {100.0, 110.0}, {5.0, 15.0});
  CycleReference ref(c);
  EXPECT_DOUBLE_EQ(ref.duration_s(), 10.0);
  EXPECT_NEAR(ref.sample(0.0).speed_m_s, 5.0, 1e-12);
  EXPECT_NEAR(ref.sample(5.0).speed_m_s, 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(ref.sample(5.0).accel_m_s2, 1.0);
}

}  // namespace
