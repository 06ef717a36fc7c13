// Unit tests of the controller's pure core: NaN/inf/huge values of every input field never reach
// the command, the gating and its inactive reasons, the predictions, the ranges match the DBC.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "hhv/can/messages.hpp"
#include "hhv/control/core.hpp"

namespace {

namespace ctl = hhv::control;
namespace model = hhv::model;

/// Inputs at 10 m/s and 1 m/s² in third gear (α̂m* = 1, a gain of about 0.23 points),
/// every input valid.
template <typename Real>
ctl::Inputs<Real> engaging_inputs() {
  const model::Calibration<double> cal{};
  ctl::Inputs<Real> in{};
  in.wheel_speed_rad_s = static_cast<Real>(model::wheel_speed_rad_s(cal, 10.0));
  in.vehicle_speed_m_s = Real(10);
  in.wheel_torque_demand_Nm = static_cast<Real>(model::wheel_torque_Nm(cal, 10.0, 1.0));
  in.vehicle_accel_demand_m_s2 = Real(1);
  in.gear = 3;
  in.engine_speed_rad_s = Real(200);
  in.engine_torque_Nm = Real(100);
  in.fuel_rate_g_s = Real(2);
  in.cvt_pressure_Pa = Real(2e7);
  for (auto& v : in.validity) v = {true, true, 0, 0};
  return in;
}

template <typename Real>
struct Core {
  ctl::ControllerCalibration<Real> cal{};
  model::BsfcPolynomial<Real> bsfc = model::scaled_bsfc_polynomial(cal.model);
  ctl::CoreState<Real> st{};
  ctl::Outputs<Real> out{};
  const ctl::Outputs<Real>& step(const ctl::Inputs<Real>& in) {
    ctl::core_step(cal, bsfc, in, st, out);
    return out;
  }
};

template <typename Real>
class CoreTest : public ::testing::Test {};
using Reals = ::testing::Types<float, double>;
TYPED_TEST_SUITE(CoreTest, Reals);

TYPED_TEST(CoreTest, NanInfOrHugeInAnyFieldIsARangeFaultOfItsInputAndNeverReachesTheCommand) {
  using Real = TypeParam;
  struct Field {
    const char* name;
    ctl::InputId input;
    std::function<void(ctl::Inputs<Real>&, Real)> set;
  };
  const std::vector<Field> fields = {
      {"wheel_speed_rad_s", ctl::InputId::wheel, [](auto& in, Real x) { in.wheel_speed_rad_s = x; }},
      {"vehicle_speed_m_s", ctl::InputId::wheel, [](auto& in, Real x) { in.vehicle_speed_m_s = x; }},
      {"wheel_torque_demand_Nm", ctl::InputId::demand,
       [](auto& in, Real x) { in.wheel_torque_demand_Nm = x; }},
      {"vehicle_accel_demand_m_s2", ctl::InputId::demand,
       [](auto& in, Real x) { in.vehicle_accel_demand_m_s2 = x; }},
      {"engine_speed_rad_s", ctl::InputId::engine, [](auto& in, Real x) { in.engine_speed_rad_s = x; }},
      {"engine_torque_Nm", ctl::InputId::engine, [](auto& in, Real x) { in.engine_torque_Nm = x; }},
      {"fuel_rate_g_s", ctl::InputId::engine, [](auto& in, Real x) { in.fuel_rate_g_s = x; }},
      {"motor_displacement_measured", ctl::InputId::cvt,
       [](auto& in, Real x) { in.motor_displacement_measured = x; }},
      {"pump_displacement_measured", ctl::InputId::cvt,
       [](auto& in, Real x) { in.pump_displacement_measured = x; }},
      {"cvt_pressure_Pa", ctl::InputId::cvt, [](auto& in, Real x) { in.cvt_pressure_Pa = x; }},
  };
  const Real bad[] = {std::numeric_limits<Real>::quiet_NaN(), std::numeric_limits<Real>::infinity(),
                      -std::numeric_limits<Real>::infinity(), std::numeric_limits<Real>::max(),
                      Real(-1e30)};
  for (const Field& f : fields) {
    for (Real x : bad) {
      Core<Real> core;
      const ctl::Inputs<Real> good = engaging_inputs<Real>();
      for (int k = 0; k < 25; ++k) core.step(good);
      ASSERT_EQ(core.out.state, ctl::State::active);
      const Real before = core.out.motor_displacement_command;
      ctl::Inputs<Real> in = good;
      f.set(in, x);
      for (int k = 0; k < 30; ++k) {
        const auto& out = core.step(in);
        ASSERT_TRUE(std::isfinite(out.motor_displacement_command)) << f.name << " = " << x;
        ASSERT_GE(out.motor_displacement_command, Real(0));
        ASSERT_LE(out.motor_displacement_command, before);
        EXPECT_EQ(out.state, ctl::State::degraded) << f.name << " = " << x;
        EXPECT_EQ(out.faults.mask[ctl::index_of(f.input)], ctl::fault::kRange) << f.name;
        EXPECT_EQ(out.model_evaluations, 0) << "the model never sees the bad value";
      }
      EXPECT_EQ(core.out.motor_displacement_command, Real(0));
      EXPECT_EQ(core.st.implausible_values[ctl::index_of(f.input)], 30U);
    }
  }
}

TYPED_TEST(CoreTest, AGearAboveFiveIsARangeFault) {
  using Real = TypeParam;
  Core<Real> core;
  ctl::Inputs<Real> in = engaging_inputs<Real>();
  in.gear = 9;
  EXPECT_EQ(core.step(in).state, ctl::State::degraded);
  EXPECT_TRUE(core.out.faults.has(ctl::InputId::engine, ctl::fault::kRange));
}

TYPED_TEST(CoreTest, GatingSaysWhyTheCvtIsNotEngaged) {
  using Real = TypeParam;
  const model::Calibration<double> cal{};
  struct Case {
    const char* what;
    Real wheel_speed, torque;
    std::uint8_t gear;
    ctl::InactiveReason reason;
  };
  const Real w10 = static_cast<Real>(model::wheel_speed_rad_s(cal, 10.0));
  const Case cases[] = {
      {"stationary", Real(0), Real(200), 1, ctl::InactiveReason::not_moving},
      {"creeping below threshold", Real(0.4), Real(200), 1, ctl::InactiveReason::not_moving},
      {"braking", w10, Real(-200), 3, ctl::InactiveReason::decelerating},
      {"coasting", w10, Real(0.5), 3, ctl::InactiveReason::decelerating},
      {"neutral", w10, Real(200), 0, ctl::InactiveReason::constraint},
      {"cruise, α̂m* = 0",
       w10, static_cast<Real>(model::wheel_torque_Nm(cal, 10.0, 0.3)), 3, ctl::InactiveReason::no_gain},
      {"above WOT in every α̂m", w10, Real(3900), 3, ctl::InactiveReason::constraint},
      {"accelerating, α̂m* = 1",
       w10, static_cast<Real>(model::wheel_torque_Nm(cal, 10.0, 1.0)), 3, ctl::InactiveReason::none},
  };
  for (const Case& c : cases) {
    Core<Real> core;
    ctl::Inputs<Real> in = engaging_inputs<Real>();
    in.wheel_speed_rad_s = c.wheel_speed;
    in.wheel_torque_demand_Nm = c.torque;
    in.gear = c.gear;
    core.step(in);  // INIT → STANDBY
    EXPECT_EQ(core.out.inactive_reason, ctl::InactiveReason::init);
    core.step(in);
    EXPECT_EQ(core.out.inactive_reason, c.reason) << c.what << ": " << to_string(core.out.inactive_reason);
    EXPECT_EQ(core.out.state == ctl::State::active, c.reason == ctl::InactiveReason::none) << c.what;
    const bool gated_off = c.reason == ctl::InactiveReason::not_moving ||
                           c.reason == ctl::InactiveReason::decelerating || c.gear == 0;
    EXPECT_EQ(core.out.model_evaluations == 0, gated_off) << c.what << ": no model when gated off";
  }
}

TYPED_TEST(CoreTest, PredictionsAreTheModelAtTheCommandAndAtZero) {
  using Real = TypeParam;
  Core<Real> core;
  const ctl::Inputs<Real> in = engaging_inputs<Real>();
  core.step(in);  // INIT → STANDBY
  core.step(in);  // the command starts its rate-limited ramp towards α̂m* = 1
  const Real cmd = core.out.motor_displacement_command;
  ASSERT_GT(cmd, Real(0));
  ASSERT_LT(cmd, Real(1));
  const Real xi = model::gear_ratio(core.cal.model, 3);
  const auto at_cmd = model::evaluate_at_wheel(core.cal.model, core.bsfc, in.wheel_speed_rad_s,
                                               in.wheel_torque_demand_Nm, xi, cmd);
  const auto at_0 = model::evaluate_at_wheel(core.cal.model, core.bsfc, in.wheel_speed_rad_s,
                                             in.wheel_torque_demand_Nm, xi, Real(0));
  EXPECT_TRUE(core.out.prediction_valid);
  EXPECT_EQ(core.out.predicted_overall_efficiency, at_cmd.overall_efficiency);
  EXPECT_EQ(core.out.predicted_conventional_efficiency, at_0.overall_efficiency);
  EXPECT_EQ(core.out.optimum_motor_displacement, Real(1));
  EXPECT_GT(core.out.predicted_gain, core.cal.engage_gain);
  EXPECT_EQ(core.out.model_evaluations, 28) << "27 for the optimiser, 1 for the prediction";
}

TEST(ControllerCore, PlausibleRangesAreTheDbcRanges) {
  namespace s = hhv::can::signals;
  const ctl::PlausibleRanges<double> r{};
  auto same = [](const double (&range)[2], const hhv::can::SignalInfo& sig, double scale) {
    EXPECT_DOUBLE_EQ(range[0], sig.minimum * scale) << sig.name;
    EXPECT_DOUBLE_EQ(range[1], sig.maximum * scale) << sig.name;
  };
  same(r.wheel_speed_rad_s, s::kPlantWheelRearWheelSpeed, 1.0);
  same(r.vehicle_speed_m_s, s::kPlantWheelVehicleSpeed, 1.0);
  same(r.wheel_torque_demand_Nm, s::kPlantDemandWheelTorqueDemand, 1.0);
  same(r.vehicle_accel_demand_m_s2, s::kPlantDemandVehicleAccelDemand, 1.0);
  same(r.engine_speed_rad_s, s::kPlantEngineEngineSpeed, 3.14159265358979323846 / 30.0);
  same(r.engine_torque_Nm, s::kPlantEngineEngineTorque, 1.0);
  same(r.fuel_rate_g_s, s::kPlantEngineFuelRate, 1.0);
  same(r.displacement, s::kPlantCvtMotorSwashRatio, 1.0);
  same(r.displacement, s::kPlantCvtPumpSwashRatio, 1.0);
  same(r.cvt_pressure_Pa, s::kPlantCvtCvtPressure, 1e5);
  EXPECT_EQ(r.max_gear, s::kPlantEngineEngineGear.maximum);
}

TEST(ControllerCore, FloatCoreCommandsWhatTheDoubleCoreCommandsWithin1e3) {
  // The same input sequence through both instantiations: a sweep of speeds and accelerations
  // (scheduled gear), each held for 25 steps so the rate-limited command settles.
  const model::Calibration<double> cal{};
  Core<double> d;
  Core<float> f;
  int active = 0, steps = 0;
  double worst = 0.0;
  for (double v = 1.0; v <= 30.0; v += 1.0) {
    for (double a = -0.5; a <= 2.5; a += 0.1) {
      ctl::Inputs<double> in = engaging_inputs<double>();
      in.wheel_speed_rad_s = model::wheel_speed_rad_s(cal, v);
      in.vehicle_speed_m_s = v;
      in.wheel_torque_demand_Nm = model::wheel_torque_Nm(cal, v, a);
      in.vehicle_accel_demand_m_s2 = a;
      in.gear = static_cast<std::uint8_t>(model::gear_for_speed(cal, v));
      ctl::Inputs<float> in_f = engaging_inputs<float>();
      in_f.wheel_speed_rad_s = static_cast<float>(in.wheel_speed_rad_s);
      in_f.vehicle_speed_m_s = static_cast<float>(v);
      in_f.wheel_torque_demand_Nm = static_cast<float>(in.wheel_torque_demand_Nm);
      in_f.vehicle_accel_demand_m_s2 = static_cast<float>(a);
      in_f.gear = in.gear;
      for (int k = 0; k < 25; ++k) {
        d.step(in);
        f.step(in_f);
        ++steps;
        active += d.out.state == ctl::State::active;
        ASSERT_EQ(f.out.state, d.out.state) << "v = " << v << ", a = " << a;
        ASSERT_EQ(f.out.inactive_reason, d.out.inactive_reason) << "v = " << v << ", a = " << a;
        const double diff = std::fabs(static_cast<double>(f.out.motor_displacement_command) -
                                      d.out.motor_displacement_command);
        worst = std::max(worst, diff);
        ASSERT_LE(diff, 1e-3) << "v = " << v << ", a = " << a;
      }
    }
  }
  EXPECT_GT(active, steps / 20) << "the sweep exercises the engaged CVT";
  RecordProperty("active_steps", active);
  RecordProperty("worst_float_double_command_difference", std::to_string(worst));
}

}  // namespace
