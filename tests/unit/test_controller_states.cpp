// Unit tests of the controller's state machine: the supervisor's table row by row, and every
// transition as seen on the bus (ECU_STATUS state, inactive reason, ECU_COMMAND validity).
#include <gtest/gtest.h>

#include <cmath>

#include "hhv/control/supervisor.hpp"
#include "test_controller_bus.hpp"

namespace {

using hhv::can::EcuState;
using hhv::can::InactiveReason;
using hhv::control::InputHealth;
using hhv::control::State;
using hhv::control::SupervisorState;

constexpr InputHealth kGood{true, false};
constexpr InputHealth kArriving{false, false};  // not every input received yet, none faulty
constexpr InputHealth kFault{false, true};

TEST(Supervisor, TableRowByRow) {
  struct Row {
    State from;
    InputHealth health;
    std::uint32_t run_before;
    State to;
  };
  const std::uint32_t n = 3;
  const Row rows[] = {
      {State::init, kFault, 0, State::degraded},
      {State::init, kGood, 0, State::standby},
      {State::init, kArriving, 0, State::init},
      {State::standby, kFault, 5, State::degraded},
      {State::active, kFault, 5, State::degraded},
      {State::standby, kGood, 5, State::standby},
      {State::active, kGood, 5, State::active},
      {State::degraded, kGood, n - 2, State::degraded},  // run becomes n − 1
      {State::degraded, kGood, n - 1, State::standby},   // run becomes n
      {State::degraded, kFault, n + 5, State::degraded},
      {State::degraded, kArriving, n + 5, State::degraded},
  };
  for (const Row& r : rows) {
    SupervisorState s{};
    s.state = r.from;
    s.good_step_run = r.run_before;
    EXPECT_EQ(hhv::control::supervise(s, r.health, n), r.to)
        << to_string(r.from) << " with all_valid=" << r.health.all_valid
        << " any_fault=" << r.health.any_fault << " run=" << r.run_before;
    EXPECT_EQ(s.state, r.to);
    EXPECT_EQ(s.degraded_entries, r.to == State::degraded && r.from != State::degraded ? 1U : 0U);
    EXPECT_EQ(s.recoveries, r.from == State::degraded && r.to == State::standby ? 1U : 0U);
  }
}

TEST(Supervisor, AnyBadStepRestartsTheRecoveryRun) {
  SupervisorState s{};
  s.state = State::degraded;
  for (int k = 0; k < 4; ++k) hhv::control::supervise(s, kGood, 5);
  EXPECT_EQ(s.good_step_run, 4U);
  hhv::control::supervise(s, kFault, 5);
  EXPECT_EQ(s.good_step_run, 0U);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(hhv::control::supervise(s, kGood, 5), State::degraded);
  EXPECT_EQ(hhv::control::supervise(s, kGood, 5), State::standby);
}

TEST(Supervisor, StandbyAndActiveFollowTheCommandOnly) {
  SupervisorState s{};
  s.state = State::standby;
  EXPECT_EQ(hhv::control::state_after_command(s, 0.2), State::active);
  EXPECT_EQ(hhv::control::state_after_command(s, 0.0), State::standby);
  s.state = State::degraded;
  EXPECT_EQ(hhv::control::state_after_command(s, 0.5), State::degraded);
  s.state = State::init;
  EXPECT_EQ(hhv::control::state_after_command(s, 0.5), State::init);
}

TEST(ControllerStates, InitUntilEveryInputHasArrivedThenStandbyThenActive) {
  hhv_test::Rig<double> rig;
  // Step 0: only wheel and sync arrive.
  rig.run_step_with({rig.plant.wheel(), rig.plant.sync()});
  EXPECT_EQ(rig.last_status().ecu_state, EcuState::init);
  EXPECT_EQ(rig.last_status().inactive_reason, InactiveReason::init);
  EXPECT_FALSE(rig.last_command().cmd_valid) << "INIT commands nothing";
  EXPECT_EQ(hhv_test::status_flag_count(rig.last_status()), 0) << "not yet a timeout";
  // Step 1: everything.
  rig.run_step();
  EXPECT_EQ(rig.last_status().ecu_state, EcuState::standby);
  EXPECT_EQ(rig.last_status().inactive_reason, InactiveReason::init) << "entering step";
  EXPECT_TRUE(rig.last_command().cmd_valid);
  EXPECT_EQ(rig.last_command().cmd_motor_displacement, 0.0);
  // Step 2: the CVT engages at the scripted point.
  rig.run_step();
  EXPECT_EQ(rig.last_status().ecu_state, EcuState::active);
  EXPECT_EQ(rig.last_status().inactive_reason, InactiveReason::none);
  EXPECT_GT(rig.last_command().cmd_motor_displacement, 0.0);
}

TEST(ControllerStates, InitToDegradedWhenAnInputNeverArrives) {
  hhv_test::Rig<double> rig;
  for (int k = 0; k <= 3; ++k) {  // t = 0..30 ms: PLANT_CVT still "arriving"
    rig.run_step_with({rig.plant.wheel(), rig.plant.demand(), rig.plant.engine(), rig.plant.sync()});
    EXPECT_EQ(rig.ctl.outputs().state, State::init) << "t = " << 10 * k << " ms";
  }
  rig.run_step_with({rig.plant.wheel(), rig.plant.demand(), rig.plant.engine(), rig.plant.sync()});
  EXPECT_EQ(rig.last_status().ecu_state, EcuState::degraded) << "40 ms without PLANT_CVT";
  EXPECT_TRUE(rig.last_status().flt_cvt_timeout);
  EXPECT_EQ(hhv_test::status_flag_count(rig.last_status()), 1);
  EXPECT_TRUE(rig.last_command().cmd_valid) << "DEGRADED commands the conventional vehicle";
  EXPECT_EQ(rig.last_command().cmd_motor_displacement, 0.0);
}

TEST(ControllerStates, ActiveToStandbyWhenDecelerating) {
  hhv_test::Rig<double> rig;
  for (int k = 0; k < 30; ++k) rig.run_step();
  ASSERT_EQ(rig.ctl.outputs().state, State::active);
  ASSERT_EQ(rig.ctl.outputs().motor_displacement_command, 1.0);
  rig.plant.wheel_torque_demand_nm = -300.0;  // braking
  rig.plant.vehicle_accel_demand_m_s2 = -1.0;
  int active_steps = 0;
  for (int k = 0; k < 30 && rig.ctl.outputs().state == State::active; ++k) {
    rig.run_step();
    EXPECT_EQ(rig.last_status().inactive_reason, InactiveReason::decelerating);
    active_steps += rig.ctl.outputs().state == State::active;
  }
  EXPECT_EQ(rig.ctl.outputs().state, State::standby);
  EXPECT_EQ(rig.ctl.outputs().motor_displacement_command, 0.0);
  const double per_step =
      rig.ctl.calibration().rate_limit_per_s * rig.ctl.calibration().step_period_s;
  EXPECT_EQ(active_steps, std::lround(1.0 / per_step) - 1)
      << "ACTIVE while the rate limit brings 1 to 0";
  EXPECT_EQ(rig.ctl.counters().degraded_entries, 0U);
}

TEST(ControllerStates, StandbyToDegradedAndActiveToDegraded) {
  for (bool active : {false, true}) {
    hhv_test::Rig<double> rig;
    if (!active) rig.plant.wheel_torque_demand_nm = -10.0;
    for (int k = 0; k < 5; ++k) rig.run_step();
    ASSERT_EQ(rig.ctl.outputs().state, active ? State::active : State::standby);
    auto frames = rig.plant.step_frames();
    frames[3].data[6] ^= 0x80;  // PLANT_CVT CRC
    rig.run_step_with(frames);
    EXPECT_EQ(rig.last_status().ecu_state, EcuState::degraded);
    EXPECT_TRUE(rig.last_status().flt_cvt_crc);
    EXPECT_EQ(rig.ctl.counters().degraded_entries, 1U);
  }
}

TEST(ControllerStates, DegradedRecoversOnlyAfterAnUnbrokenRunOfGoodSteps) {
  hhv::control::ControllerCalibration<double> cal{};
  cal.recovery_good_steps = 6;
  hhv_test::Rig<double> rig(cal);
  for (int k = 0; k < 5; ++k) rig.run_step();
  auto broken = [&] {
    auto frames = rig.plant.step_frames();
    frames[0].dlc = 5;  // PLANT_WHEEL DLC
    rig.run_step_with(frames);
  };
  broken();
  ASSERT_EQ(rig.ctl.outputs().state, State::degraded);
  for (int k = 0; k < 5; ++k) rig.run_step();  // 5 good steps, one short
  EXPECT_EQ(rig.ctl.outputs().state, State::degraded);
  broken();                                    // the run restarts
  for (int k = 0; k < 5; ++k) {
    rig.run_step();
    EXPECT_EQ(rig.ctl.outputs().state, State::degraded);
    EXPECT_EQ(rig.last_status().inactive_reason, InactiveReason::degraded);
  }
  rig.run_step();
  EXPECT_EQ(rig.last_status().ecu_state, EcuState::standby);
  EXPECT_EQ(rig.last_status().inactive_reason, InactiveReason::degraded) << "the entering step";
  EXPECT_EQ(rig.ctl.outputs().motor_displacement_command, 0.0);
  rig.run_step();
  EXPECT_EQ(rig.last_status().ecu_state, EcuState::active) << "then engages again";
  EXPECT_EQ(rig.ctl.counters().degraded_entries, 1U) << "the second fault came while DEGRADED";
  EXPECT_EQ(rig.ctl.counters().recoveries, 1U);
}

TEST(ControllerStates, DegradedRampsTheCommandToZeroAtTheDegradedRate) {
  hhv_test::Rig<double> rig;
  for (int k = 0; k < 30; ++k) rig.run_step();
  ASSERT_EQ(rig.ctl.outputs().motor_displacement_command, 1.0);
  const double per_step =
      rig.ctl.calibration().degraded_ramp_per_s * rig.ctl.calibration().step_period_s;
  double prev = 1.0;
  for (int k = 0; k < 15; ++k) {
    rig.run_step_with({rig.plant.sync()});  // every sensor lost
    const double cmd = rig.ctl.outputs().motor_displacement_command;
    if (k >= 3) {  // the timeout takes effect after 30 ms
      EXPECT_EQ(rig.ctl.outputs().state, State::degraded);
      EXPECT_NEAR(prev - cmd, std::min(per_step, prev), 1e-12) << "step " << k;
    }
    prev = cmd;
  }
  EXPECT_EQ(prev, 0.0);
  const auto status = rig.last_status();
  EXPECT_TRUE(status.flt_wheel_timeout && status.flt_demand_timeout && status.flt_engine_timeout &&
              status.flt_cvt_timeout);
  EXPECT_FALSE(status.flt_sync_timeout);
}

}  // namespace
