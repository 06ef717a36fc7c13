// The plant on the bus: its frames decode with the generated codec in the agreed order with
// advancing alive counters; ECU commands are E2E-checked, echo-matched, and a silent ECU times out.
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>

#include "hhv/model/gear_schedule.hpp"
#include "test_plant_support.hpp"

namespace {

using namespace hhv::plant;
using namespace hhv::plant::testing;
namespace can = hhv::can;

TEST(PlantBus, FramesDecodeInOrderWithAdvancingCountersAndSyncLast) {
  PlantCalibration cal = no_controller_calibration();
  const auto cycle = hhv::sim::builtin_cycle("ECE15");
  Plant plant(cal, cycle);
  const std::uint32_t order[5] = {can::ids::kPlantWheel, can::ids::kPlantDemand,
                                  can::ids::kPlantEngine, can::ids::kPlantCvt, can::ids::kPlantSync};
  std::vector<can::Frame> frames;
  for (std::uint64_t k = 0; k < 2000; ++k) {
    frames.clear();
    plant.emit_frames(frames);
    ASSERT_EQ(frames.size(), 5u);
    for (int i = 0; i < 5; ++i) {
      ASSERT_EQ(frames[i].id, order[i]);
      ASSERT_EQ(can::e2e::counter_of(frames[i]), k % 16) << "frame " << i << " step " << k;
    }
    can::PlantWheel<double> wheel;
    can::PlantDemand<double> demand;
    can::PlantEngine<double> engine;
    can::PlantCvt<double> cvt;
    can::PlantSync<double> sync;
    ASSERT_EQ(can::decode(frames[0], wheel), can::Status::ok);
    ASSERT_EQ(can::decode(frames[1], demand), can::Status::ok);
    ASSERT_EQ(can::decode(frames[2], engine), can::Status::ok);
    ASSERT_EQ(can::decode(frames[3], cvt), can::Status::ok);
    ASSERT_EQ(can::decode(frames[4], sync), can::Status::ok);
    ASSERT_EQ(sync.sync_step, k);
    ASSERT_EQ(sync.sync_phase, can::SyncPhase::running);
    ASSERT_EQ(sync.sync_sim_time_ms, (k * 10) % 65536);
    // Quantised to the DBC's LSB: the state at the start of step k = the end of step k − 1.
    const StepRecord& r = plant.last_record();
    ASSERT_NEAR(wheel.vehicle_speed_m_s, r.vehicle_speed_m_s, 0.005 + 1e-9);
    ASSERT_NEAR(demand.wheel_torque_demand_nm, r.wheel_torque_demand_Nm, 0.05 + 1e-9);
    ASSERT_NEAR(engine.engine_speed_rpm, r.engine_speed_rad_s * 30.0 / 3.14159265358979, 0.125 + 1e-6);
    ASSERT_NEAR(engine.fuel_rate_g_s, r.fuel_rate_g_s, 0.0005 + 1e-9);
    ASSERT_NEAR(cvt.cvt_pressure_bar, r.pressure_Pa * 1e-5, 0.05 + 1e-9);
    // The gear the next step will use: Table 3-7 at the current speed.
    ASSERT_EQ(engine.engine_gear, hhv::model::gear_for_speed(cal.model, r.vehicle_speed_m_s));
    plant.advance();
  }
}

TEST(PlantBus, LastStepSaysEndOfCycle) {
  const auto cycle = make_cycle("short", {0.0, 0.1}, {0.0, 0.0});
  Plant plant(no_controller_calibration(), cycle);
  ASSERT_EQ(plant.total_steps(), 10u);
  std::vector<can::Frame> frames;
  can::PlantSync<double> sync;
  while (!plant.finished()) {
    frames.clear();
    plant.emit_frames(frames);
    ASSERT_EQ(can::decode(frames.back(), sync), can::Status::ok);
    EXPECT_EQ(sync.sync_phase, plant.step_index() == 9 ? can::SyncPhase::end_of_cycle
                                                       : can::SyncPhase::running);
    plant.advance();
  }
  EXPECT_EQ(plant.now_us(), 100000u);
  plant.advance();  // after the end: nothing happens
  EXPECT_EQ(plant.step_index(), 10u);
}

TEST(PlantBus, SilentControllerFallsBackToMechanicalPathAndCountsOneTimeout) {
  const auto cycle = hhv::sim::builtin_cycle("ECE15");
  PlantCalibration cal;  // a controller is expected, none answers
  Plant silent(cal, cycle);
  const auto steps = run(silent, {}, [](const StepRecord& r) {
    ASSERT_EQ(r.motor_cmd, 0.0);
    ASSERT_EQ(r.motor_actual, 0.0);
  });
  const auto s = silent.summary();
  EXPECT_TRUE(silent.finished());
  EXPECT_EQ(s.command_timeouts, 1u);
  // Usable for 3 steps after "step −1": steps 0..2 wait, every later step is a timeout.
  EXPECT_EQ(s.command_timeout_steps, steps - 3);
  // The physics is the controller-off run's.
  Plant off(no_controller_calibration(), cycle);
  run(off, {});
  EXPECT_EQ(off.summary().command_timeouts, 0u);
  EXPECT_EQ(off.summary().fuel_g, s.fuel_g);
}

TEST(PlantBus, CommandEchoingTheStepIsUsed) {
  Plant plant(PlantCalibration{}, hhv::sim::builtin_cycle("ECE15"));
  double max_actual = 0.0;
  run(plant, constant_ecu(0.25), [&](const StepRecord& r) {
    ASSERT_EQ(r.motor_cmd, 0.25);
    ASSERT_TRUE(r.command_fresh);
    ASSERT_LE(r.motor_actual, r.motor_ceiling + 1e-12);
    max_actual = std::max(max_actual, r.motor_actual);
  });
  EXPECT_GT(max_actual, 0.2);
  EXPECT_EQ(plant.summary().command_timeouts, 0u);
  EXPECT_EQ(plant.summary().commands_accepted, plant.total_steps());
  EXPECT_EQ(plant.summary().e2e_errors, 0u);
}

TEST(PlantBus, BadCommandsAreCountedAndIgnored) {
  Plant plant(PlantCalibration{}, hhv::sim::builtin_cycle("ECE15"));
  std::vector<can::Frame> frames;
  plant.emit_frames(frames);
  // Wrong echo: stale.
  plant.on_frame(command_frame(0.5, 77, 0), 0);
  // Corrupted CRC.
  can::Frame bad = command_frame(0.5, 0, 1);
  bad.data[3] ^= 0x10;
  plant.on_frame(bad, 0);
  // Wrong DLC.
  can::Frame short_frame = command_frame(0.5, 0, 2);
  short_frame.dlc = 6;
  plant.on_frame(short_frame, 0);
  EXPECT_FALSE(plant.command_received_for_current_step());
  // A good one (the dropped frames did not move the counter reference: 0 → 1 is in sequence),
  // then the same counter again (repeated).
  plant.on_frame(command_frame(0.4, 0, 1), 0);
  EXPECT_TRUE(plant.command_received_for_current_step());
  plant.on_frame(command_frame(0.9, 0, 1), 0);
  // An unknown ID is ignored.
  can::Frame other{};
  other.id = 0x7FF;
  other.dlc = 8;
  plant.on_frame(other, 0);
  plant.advance();
  const auto& c = plant.link_counters();
  EXPECT_EQ(c.commands_stale, 1u);
  EXPECT_EQ(c.crc_errors, 1u);
  EXPECT_EQ(c.dlc_errors, 1u);
  EXPECT_EQ(c.repeated_counters, 1u);
  EXPECT_EQ(c.ignored_frames, 1u);
  EXPECT_EQ(c.skipped_counters, 0u);
  EXPECT_EQ(c.commands_accepted, 1u);
  EXPECT_EQ(plant.last_record().motor_cmd, 0.4);  // not the repeated 0.9
  EXPECT_EQ(plant.summary().e2e_errors, 3u);       // crc + dlc + repeated
}

TEST(PlantBus, CommandLossRampsTheSwashplateDownAfterTheTimeout) {
  const auto cycle = make_cycle("cruise", {0.0, 10.0, 30.0}, {0.0, 10.0, 10.0});
  PlantCalibration cal;
  cal.cvt_limits.pump_max_speed_rad_s = 1e9;  // keep the limits out of this test
  cal.cvt_limits.max_pressure_Pa = 1e12;
  Plant plant(cal, cycle);
  const std::uint64_t stop_at = 1500;
  std::vector<StepRecord> rows;
  run(
      plant,
      [&](std::uint64_t k, const std::vector<can::Frame>&) -> std::optional<double> {
        if (k < stop_at) return 0.2;
        return std::nullopt;
      },
      [&](const StepRecord& r) { rows.push_back(r); });
  const double per_step = cal.actuator.rate_limit_per_s * cal.control_period_s;
  ASSERT_GT(rows[stop_at - 1].motor_actual, 0.19);
  for (std::uint64_t k = stop_at; k < stop_at + 3; ++k) EXPECT_EQ(rows[k].motor_cmd, 0.2) << k;
  EXPECT_EQ(rows[stop_at + 3].motor_cmd, 0.0);
  EXPECT_TRUE(rows[stop_at + 3].command_timed_out);
  for (std::uint64_t k = stop_at + 3; k < rows.size(); ++k) {
    ASSERT_LE(rows[k - 1].motor_actual - rows[k].motor_actual, per_step + 1e-12) << k;
    ASSERT_LE(rows[k].motor_actual, rows[k - 1].motor_actual) << k;
  }
  EXPECT_LT(rows.back().motor_actual, 1e-6);
  EXPECT_EQ(plant.summary().command_timeouts, 1u);
}

TEST(PlantBus, CmdValidZeroHoldsTheMechanicalPathWithoutATimeout) {
  Plant plant(PlantCalibration{}, hhv::sim::builtin_cycle("ECE15"));
  std::vector<can::Frame> frames;
  std::uint8_t counter = 0;
  while (!plant.finished()) {
    frames.clear();
    plant.emit_frames(frames);
    plant.on_frame(command_frame(0.7, static_cast<std::uint16_t>(plant.step_index()), counter, false),
                   plant.now_us());
    counter = can::e2e::next_counter(counter);
    plant.advance();
    ASSERT_EQ(plant.last_record().motor_actual, 0.0);
  }
  EXPECT_EQ(plant.summary().command_timeouts, 0u);
  EXPECT_EQ(plant.link_counters().commands_invalid, plant.total_steps());
}

TEST(PlantBus, RunsAreBitIdentical) {
  const auto cycle = hhv::sim::builtin_cycle("ECE15");
  auto once = [&](std::vector<can::Frame>& all, std::vector<StepRecord>& rows) {
    Plant plant(PlantCalibration{}, cycle);
    std::vector<can::Frame> frames;
    std::uint8_t counter = 0;
    while (!plant.finished()) {
      frames.clear();
      plant.emit_frames(frames);
      all.insert(all.end(), frames.begin(), frames.end());
      const double alpha = 0.1 + 0.3 * static_cast<double>(plant.step_index() % 50) / 50.0;
      plant.on_frame(command_frame(alpha, static_cast<std::uint16_t>(plant.step_index()), counter),
                     plant.now_us());
      counter = can::e2e::next_counter(counter);
      plant.advance();
      rows.push_back(plant.last_record());
    }
    return plant.summary();
  };
  std::vector<can::Frame> fa, fb;
  std::vector<StepRecord> ra, rb;
  const auto a = once(fa, ra), b = once(fb, rb);
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    ASSERT_EQ(fa[i].id, fb[i].id);
    ASSERT_EQ(std::memcmp(fa[i].data, fb[i].data, 8), 0) << i;
  }
  for (std::size_t i = 0; i < ra.size(); ++i) {
    ASSERT_EQ(ra[i].fuel_g, rb[i].fuel_g);
    ASSERT_EQ(ra[i].vehicle_speed_m_s, rb[i].vehicle_speed_m_s);
    ASSERT_EQ(ra[i].motor_actual, rb[i].motor_actual);
  }
  EXPECT_EQ(a.fuel_g, b.fuel_g);
  EXPECT_EQ(a.energy.drivetrain_loss_J, b.energy.drivetrain_loss_J);
}

TEST(PlantBus, BadCalibrationIsOneClearLine) {
  PlantCalibration cal;
  cal.internal_step_s = 0.003;
  try {
    Plant plant(cal, hhv::sim::builtin_cycle("ECE15"));
    FAIL() << "accepted an internal step that does not divide the control period";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("internal_step_s"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
  EXPECT_THROW(Plant(PlantCalibration{}, make_cycle("one", {0.0}, {0.0})), std::invalid_argument);
}

}  // namespace
