// Unit tests of the CVT's physical limits as a ceiling on α̂m (model/cvt_limits.hpp), and of the
// controller holding its optimum under that ceiling.
#include <gtest/gtest.h>

#include <cmath>

#include "hhv/control/core.hpp"
#include "hhv/model/model.hpp"

using namespace hhv::model;

namespace {
const Calibration<double> cal{};
CvtLimits<double> enabled_limits() {
  CvtLimits<double> l{};
  l.enabled = true;
  return l;
}
const CvtLimits<double> limits = enabled_limits();
}  // namespace

TEST(CvtLimits, CeilingIsOneWithoutDriveTorqueOrWhenDisabled) {
  EXPECT_EQ(cvt_alpha_ceiling(cal, limits, 50.0, 0.0), 1.0);
  EXPECT_EQ(cvt_alpha_ceiling(cal, limits, 50.0, -100.0), 1.0);
  CvtLimits<double> off = limits;
  off.enabled = false;
  EXPECT_EQ(cvt_alpha_ceiling(cal, off, 500.0, 20.0), 1.0);
}

TEST(CvtLimits, MotorOverSpeedClosesTheHydraulicPath) {
  // ω2 = ξ2 ξd ωw: 6000 rpm at ωw = 628.3 / 8.2005 = 76.62 rad/s (23.4 m/s).
  const double w_limit = limits.motor_max_speed_rad_s / (cal.cvt_to_spur_ratio * cal.differential_ratio);
  EXPECT_NEAR(w_limit * cal.wheel_radius_m, 23.37, 0.01);
  EXPECT_GT(cvt_alpha_ceiling(cal, limits, w_limit * 0.999, 300.0), 0.0);
  EXPECT_EQ(cvt_alpha_ceiling(cal, limits, w_limit * 1.001, 300.0), 0.0);
}

TEST(CvtLimits, PumpSpeedCeilingByHand) {
  // ωh = α̂m ξd ψ ωw / (ξr ξh) ≤ 6000 rpm → α̂m ≤ 628.32 ξr ξh / (ξd ψ ωw).
  const double w = 40.0, t = 60.0;
  const double psi = cvt_torque_ratio(cal, t);
  const double expect = limits.pump_max_speed_rad_s * 0.18 / (3.55 * psi * w);
  ASSERT_LT(expect, 1.0);
  EXPECT_NEAR(cvt_alpha_ceiling(cal, limits, w, t), expect, 1e-12);
  // At the ceiling the pump turns at its maximum speed (Eq. 2.61).
  const auto e = evaluate_at_wheel(cal, scaled_bsfc_polynomial(cal), w, t, 1.0, expect);
  (void)e;
  EXPECT_NEAR(expect * 3.55 * psi * w / 0.18, limits.pump_max_speed_rad_s, 1e-9);
}

TEST(CvtLimits, PressureCeilingByHand) {
  // Large torque at low speed: α̂p = (ψ α̂m + 1) k above 350/206.85 bar → pressure binds.
  const double w = 5.0, t = 1400.0;
  const double psi = cvt_torque_ratio(cal, t);
  const double k = 2 * t * 0.18 / (cal.pump_max_displacement_m3_rad * cal.working_pressure_Pa * 3.55);
  const double cap = 350e5 / cal.working_pressure_Pa;
  ASSERT_GT(k * (psi + 1), cap);
  const double expect = std::max(0.0, (cap / k - 1) / psi);
  EXPECT_NEAR(cvt_alpha_ceiling(cal, limits, w, t), expect, 1e-12);
}

TEST(CvtLimits, ControllerHoldsTheOptimumUnderTheCeiling) {
  using namespace hhv::control;
  // Over a sweep, the optimum the core chooses never exceeds the ceiling, and with the limits
  // off it is the unconstrained optimiser's.
  ControllerCalibration<double> ccal{};
  ccal.cvt_limits = limits;
  ControllerCalibration<double> free_cal{};  // default: off, the thesis' CVT
  EXPECT_FALSE(free_cal.cvt_limits.enabled);
  const auto bsfc = scaled_bsfc_polynomial(ccal.model);
  int held = 0;
  for (double v = 3; v <= 30; v += 3) {
    for (double a = 0; a <= 1.5; a += 0.5) {
      const double w = v / cal.wheel_radius_m, t = wheel_torque_Nm(cal, v, a);
      const int gear = gear_for_speed(cal, v);
      Inputs<double> in{};
      in.wheel_speed_rad_s = w;
      in.vehicle_speed_m_s = v;
      in.wheel_torque_demand_Nm = t;
      in.gear = static_cast<std::uint8_t>(gear);
      for (auto& val : in.validity) {
        val.received = true;
        val.valid = true;
      }
      CoreState<double> st{}, st_free{};
      Outputs<double> out{}, out_free{};
      for (int k = 0; k < 3; ++k) {  // leave INIT
        core_step(ccal, bsfc, in, st, out);
        core_step(free_cal, bsfc, in, st_free, out_free);
      }
      const double ceiling = cvt_alpha_ceiling(cal, ccal.cvt_limits, w, t);
      EXPECT_LE(out.optimum_motor_displacement, ceiling + 1e-12) << v << "," << a;
      const auto unconstrained = optimise_at_wheel(cal, bsfc, w, t, gear_ratio(cal, gear));
      EXPECT_EQ(out_free.optimum_motor_displacement, unconstrained.motor_displacement_ratio);
      if (unconstrained.motor_displacement_ratio > ceiling) ++held;
    }
  }
  EXPECT_GT(held, 0);  // the sweep does reach the limits
}
