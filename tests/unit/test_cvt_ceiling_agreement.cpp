// Unit tests that the plant and the controller use one CVT ceiling: the plant's CvtLimiter gives
// the model's cvt_ceiling (value and binding limit) and the host ECU's limits are the plant's.
#include <gtest/gtest.h>

#include <array>
#include <cstring>

#include "hhv/model/model.hpp"
#include "plant/cvt_limits.hpp"
#include "plant/plant_calibration.hpp"
#include "sim/ecu_node.hpp"

namespace {

using hhv::model::CvtLimit;

const hhv::model::Calibration<double> kCal{};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Limit sets: the defaults, a low pressure cap (the pressure branch binds often) and slow units
// (the speed branches bind often).
std::array<hhv::plant::CvtLimitParams, 3> limit_sets() {
  hhv::plant::CvtLimitParams low_pressure{};
  low_pressure.max_pressure_Pa = 240e5;
  hhv::plant::CvtLimitParams slow{};
  slow.pump_max_speed_rad_s = 150.0;
  slow.motor_max_speed_rad_s = 300.0;
  return {hhv::plant::CvtLimitParams{}, low_pressure, slow};
}

TEST(CvtCeilingAgreement, PlantCeilingIsTheModelsOverAGridOfSpeedsAndTorques) {
  int bound[4] = {0, 0, 0, 0};  // points per binding limit, to show the grid reaches each one
  for (const auto& lim : limit_sets()) {
    const hhv::plant::CvtLimiter plant(kCal, lim);
    const hhv::model::CvtLimits<double> model = lim.model_limits();
    for (int i = -20; i <= 400; ++i) {
      const double w = 0.25 * i;  // wheel speed, rad/s (negative: reversing)
      for (int j = -10; j <= 600; ++j) {
        const double tw = 2.5 * j;  // drive torque per wheel, N·m (≤ 0: no drive)
        const auto p = plant.ceiling(w, tw);
        const auto m = hhv::model::cvt_ceiling(kCal, model, w, tw);
        ASSERT_TRUE(same_bits(p.alpha_max, m.alpha_max)) << w << " " << tw;
        ASSERT_EQ(p.binding, m.binding) << w << " " << tw;
        ASSERT_TRUE(same_bits(m.alpha_max, hhv::model::cvt_alpha_ceiling(kCal, model, w, tw)));
        ++bound[static_cast<int>(m.binding)];
      }
    }
  }
  for (int b = 0; b < 4; ++b) EXPECT_GT(bound[b], 0) << "no grid point bound by limit " << b;
}

TEST(CvtCeilingAgreement, PlantLimitsDefaultToTheModelsAndSwitchThemOn) {
  const hhv::plant::CvtLimitParams plant{};
  const hhv::model::CvtLimits<double> model{};
  EXPECT_FALSE(model.enabled);  // the thesis' CVT has no limits
  EXPECT_EQ(plant.pump_max_speed_rad_s, model.pump_max_speed_rad_s);
  EXPECT_EQ(plant.motor_max_speed_rad_s, model.motor_max_speed_rad_s);
  EXPECT_EQ(plant.max_pressure_Pa, model.max_pressure_Pa);
  hhv::plant::CvtLimitParams changed{};
  changed.max_pressure_Pa = 300e5;
  const auto m = changed.model_limits();
  EXPECT_TRUE(m.enabled);
  EXPECT_EQ(m.max_pressure_Pa, 300e5);
  EXPECT_EQ(m.pump_max_speed_rad_s, changed.pump_max_speed_rad_s);
}

TEST(CvtCeilingAgreement, TheHostEcuLimitsItsCommandWhereThePlantLimitsTheSwashplate) {
  const auto ecu = hhv::sim::ecu_calibration(hhv::control::Algorithm::optimal, 0.01);
  const hhv::plant::PlantCalibration plant_cal{};
  const hhv::plant::CvtLimiter plant(plant_cal.model, plant_cal.cvt_limits);
  ASSERT_TRUE(ecu.cvt_limits.enabled);
  int limited = 0;
  for (int i = 0; i <= 200; ++i) {
    for (int j = 1; j <= 200; ++j) {
      const double w = 0.4 * i, tw = 8.0 * j;
      const double ecu_ceiling = hhv::model::cvt_alpha_ceiling(ecu.model, ecu.cvt_limits, w, tw);
      ASSERT_TRUE(same_bits(ecu_ceiling, plant.ceiling(w, tw).alpha_max)) << w << " " << tw;
      if (ecu_ceiling < 1.0) ++limited;
    }
  }
  EXPECT_GT(limited, 0);
}

}  // namespace
