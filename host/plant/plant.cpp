// The dynamic plant simulator: validation of its calibration, the frames of each control step,
// and the fixed sequence of phases of every internal step with the energy bookkeeping.
#include "plant/plant.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "hhv/model/gear_schedule.hpp"

namespace hhv::plant {

namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Checks the calibration and the cycle; throws std::invalid_argument with one line.
std::uint32_t checked_substeps(const PlantCalibration& cal, const hhv::sim::Cycle& cycle) {
  if (!(cal.control_period_s > 0.0) || !std::isfinite(cal.control_period_s)) {
    throw std::invalid_argument("plant calibration: control_period_s = " +
                                fmt(cal.control_period_s) + " must be > 0 (use 0.01)");
  }
  if (!(cal.internal_step_s > 0.0) || !(cal.internal_step_s <= cal.control_period_s)) {
    throw std::invalid_argument("plant calibration: internal_step_s = " + fmt(cal.internal_step_s) +
                                " must be in (0, control_period_s] (use 0.001)");
  }
  const double ratio = cal.control_period_s / cal.internal_step_s;
  const double n = std::round(ratio);
  if (std::fabs(ratio - n) > 1e-9 * n) {
    throw std::invalid_argument("plant calibration: internal_step_s = " + fmt(cal.internal_step_s) +
                                " does not divide control_period_s = " + fmt(cal.control_period_s) +
                                " (use e.g. 0.001)");
  }
  if (!(cal.command_timeout_s > 0.0)) {
    throw std::invalid_argument("plant calibration: command_timeout_s = " +
                                fmt(cal.command_timeout_s) + " must be > 0 (use 0.03)");
  }
  if (cycle.time_s.size() < 2 || cycle.time_s.size() != cycle.speed_m_s.size()) {
    throw std::invalid_argument("plant: cycle '" + cycle.name +
                                "' needs at least two (time, speed) samples");
  }
  return static_cast<std::uint32_t>(n);
}

/// Checks the accumulator's parameters when it is enabled; throws std::invalid_argument.
const AccumulatorParams& checked_accumulator(const AccumulatorParams& a) {
  if (!a.enabled) return a;
  auto bad = [](const std::string& what) {
    throw std::invalid_argument("plant calibration: accumulator." + what);
  };
  if (!(a.gas_volume_m3 > 0.0)) bad("gas_volume_m3 = " + fmt(a.gas_volume_m3) + " must be > 0 (use 0.015)");
  if (!(a.precharge_pressure_Pa > 0.0 && a.precharge_pressure_Pa < a.min_pressure_Pa))
    bad("precharge_pressure_Pa = " + fmt(a.precharge_pressure_Pa) +
        " must be in (0, min_pressure_Pa) (use 0.9 x min_pressure_Pa)");
  if (!(a.min_pressure_Pa < a.max_pressure_Pa))
    bad("min_pressure_Pa must be below max_pressure_Pa (use 120e5 and 350e5)");
  if (!(a.polytropic_index >= 1.0 && a.polytropic_index <= 1.7) || a.polytropic_index == 1.0)
    bad("polytropic_index = " + fmt(a.polytropic_index) + " must be in (1, 1.7] (use 1.4)");
  if (!(a.initial_soc >= 0.0 && a.initial_soc <= 1.0))
    bad("initial_soc = " + fmt(a.initial_soc) + " must be in [0, 1] (use 0.5)");
  const auto& mp = a.motor;
  if (!(mp.constant_volumetric_efficiency > 0.0 && mp.constant_volumetric_efficiency <= 1.0) ||
      !(mp.constant_torque_efficiency > 0.0 && mp.constant_torque_efficiency <= 1.0))
    bad("motor constant efficiencies must be in (0, 1] (use 0.95 and 0.93)");
  return a;
}

}  // namespace

Plant::Plant(const PlantCalibration& cal, const hhv::sim::Cycle& cycle)
    : cal_(cal),
      cycle_(cycle),
      dt_s_(cal.internal_step_s),
      substeps_(checked_substeps(cal, cycle)),
      period_us_(static_cast<std::uint64_t>(std::llround(cal.control_period_s * 1e6))),
      total_steps_(static_cast<std::uint64_t>(
          std::ceil(cycle.duration_s() / cal.control_period_s - 1e-9))),
      fuel_J_per_g_(cal.model.fuel_lhv_kWh_per_g * 3.6e6),
      reference_(cycle_),
      driver_(cal_.driver, cal_.model),
      vehicle_(VehicleParams::from(cal_.model)),
      engine_(cal_.engine, cal_.model),
      powertrain_(cal_.powertrain, cal_.model),
      actuator_(cal_.actuator, cal_.internal_step_s),
      cvt_(cal_.model, cal_.cvt_limits),
      link_(static_cast<std::uint32_t>(
                std::max(1.0, std::round(cal.command_timeout_s / cal.control_period_s))),
            cal.accumulator.enabled),
      accumulator_(checked_accumulator(cal.accumulator)) {
  // The internal step is control_period / substeps exactly, so steps add up to the period.
  dt_s_ = cal_.control_period_s / substeps_;
  const CycleSample ref = reference_.sample(0.0);
  vehicle_.set_speed(ref.speed_m_s);  // a cycle may start moving
  ledger_.kinetic_start_J = ledger_.kinetic_end_J = vehicle_.kinetic_energy_J();
  gear_ = hhv::model::gear_for_speed(cal_.model, vehicle_.speed_m_s());
  last_point_.engine_speed_rad_s = cal_.model.engine_min_speed_rad_s;
  last_cvt_.pressure_Pa = cal_.model.working_pressure_Pa;
  record_.cycle_speed_m_s = ref.speed_m_s;
  record_.cycle_accel_m_s2 = ref.accel_m_s2;
  record_.vehicle_speed_m_s = vehicle_.speed_m_s();
  record_.gear = gear_;
  record_.engine_speed_rad_s = engine_.state().speed_rad_s;
  record_.fuel_rate_g_s = engine_.state().fuel_rate_g_s;
  record_.pressure_Pa = last_cvt_.pressure_Pa;
  if (cal_.accumulator.enabled) {
    last_cvt_.pressure_Pa = accumulator_.pressure_Pa();  // the CVT's P is the accumulator's
    record_.pressure_Pa = record_.accumulator_pressure_Pa = accumulator_.pressure_Pa();
    record_.soc = soc_start_ = accumulator_.soc();
    ledger_.accumulator_start_J = ledger_.accumulator_end_J = accumulator_.energy_J();
    accumulator_pressure_min_Pa_ = accumulator_pressure_max_Pa_ = accumulator_.pressure_Pa();
  }
}

void Plant::emit_frames(std::vector<hhv::can::Frame>& out) {
  SensorReadings s;
  s.vehicle_speed_m_s = vehicle_.speed_m_s();
  s.rear_wheel_speed_rad_s = vehicle_.wheel_speed_rad_s();  // Eq. 2.6
  s.wheel_torque_demand_Nm = last_driver_.torque_request_Nm;
  s.vehicle_accel_demand_m_s2 = reference_.sample(static_cast<double>(step_index_) *
                                                  cal_.control_period_s).accel_m_s2;
  s.gear = static_cast<std::uint8_t>(hhv::model::gear_for_speed(cal_.model, vehicle_.speed_m_s()));
  s.engine_speed_rad_s = engine_.state().speed_rad_s;
  s.engine_torque_Nm = engine_.state().torque_Nm;
  s.fuel_rate_g_s = engine_.state().fuel_rate_g_s;
  s.motor_swash_ratio = actuator_.position();
  s.pump_swash_ratio = last_cvt_.pump_ratio;
  s.cvt_pressure_Pa = last_cvt_.pressure_Pa;
  if (cal_.accumulator.enabled) {
    // What the driver asks before the drive limit: with the engine stopped the limit is the
    // motor's stroke of the moment, and the ECU must see a launch to answer it.
    s.wheel_torque_demand_Nm = last_driver_.unsaturated_request_Nm;
    s.accumulator = true;
    s.accumulator_pressure_Pa = accumulator_.pressure_Pa();
    s.accumulator_soc = accumulator_.soc();
    s.brake_torque_demand_Nm = std::max(0.0, -last_driver_.torque_request_Nm);
  }
  const auto phase = step_index_ + 1 >= total_steps_ ? hhv::can::SyncPhase::end_of_cycle
                                                     : hhv::can::SyncPhase::running;
  const auto sim_ms = static_cast<std::uint16_t>((now_us() / 1000U) & 0xFFFFU);
  sensors_.emit(s, static_cast<std::uint32_t>(step_index_), phase, sim_ms, out);
}

void Plant::on_frame(const hhv::can::Frame& f, std::uint64_t /*now_us*/) {
  link_.on_frame(f, step_index_);
}

void Plant::advance() {
  if (finished()) return;
  if (cal_.accumulator.enabled) {
    advance_accumulator();
    return;
  }
  const hhv::model::Calibration<double>& m = cal_.model;

  // Phase 0 (once per control step): the command and the gear.
  const CommandDecision cmd = begin_control_step();
  const double gearbox_ratio = hhv::model::gear_ratio(m, gear_);
  const double inv_r = 1.0 / m.wheel_radius_m;
  const double v_start = vehicle_.speed_m_s();
  const double t0 = static_cast<double>(step_index_) * cal_.control_period_s;

  CvtCeiling ceiling{};
  double max_wheel_torque = 0.0;
  EngineState engine_state = engine_.state();
  VehicleStep vstep{};
  double last_drive_Nm = 0.0, last_wheel_speed = 0.0, last_alpha_eff = 0.0;
  EnergyLedger acc{};
  double error_sq = 0.0, error_max = 0.0, torque_limited_s = 0.0, pressure_over_max_s = 0.0,
         over_wot_s = 0.0, over_speed_s = 0.0;
  for (std::uint32_t i = 0; i < substeps_; ++i) {
    const double t = t0 + static_cast<double>(i) * dt_s_;
    // 1. reference
    const CycleSample ref = reference_.sample(t);
    const double v0 = vehicle_.speed_m_s();
    const double wheel_speed0 = v0 * inv_r;  // Eq. 2.6
    // 2. engine limit: WOT at the engine speed (kinematic with the mechanical path alone; the
    //    model's Πe/Te of the previous internal step while the CVT carries power).
    const double alpha_now = actuator_.position();
    const double engine_speed_est = (alpha_now > 0.0 && last_point_.loaded)
                                        ? last_point_.engine_speed_rad_s
                                        : powertrain_.coupled_engine_speed_rad_s(wheel_speed0,
                                                                                 gearbox_ratio);
    max_wheel_torque = powertrain_.max_wheel_torque_Nm(engine_.max_torque_Nm(engine_speed_est),
                                                       gearbox_ratio, alpha_now);
    // 3. driver
    const DriverOutput drv = driver_.step(dt_s_, ref, v0, max_wheel_torque);
    const double drive_Nm = std::max(0.0, drv.torque_request_Nm);
    const double brake_Nm = std::max(0.0, -drv.torque_request_Nm);
    // 4. CVT limits and 5. actuator
    // The ceiling only matters while the swashplate is, or is asked to be, off zero.
    ceiling = (cmd.alpha_m > 0.0 || actuator_.position() > 0.0)
                  ? cvt_.ceiling(wheel_speed0, drive_Nm)
                  : CvtCeiling{1.0, CvtLimit::none};
    if (actuator_.step(cmd.alpha_m, ceiling.alpha_max)) {
      switch (ceiling.binding) {
        case CvtLimit::motor_speed: motor_speed_limited_s_ += dt_s_; break;
        case CvtLimit::pump_speed: pump_speed_limited_s_ += dt_s_; break;
        case CvtLimit::pressure: pressure_limited_s_ += dt_s_; break;
        case CvtLimit::none: break;  // no drive torque: the CVT carries nothing
      }
    }
    // 6. vehicle
    vstep = vehicle_.step(dt_s_, drive_Nm, brake_Nm);
    const double wheel_speed = vstep.mean_speed_m_s * inv_r;  // Eq. 2.6
    // 7. powertrain: no power through the CVT without drive torque.
    const double alpha_eff = drive_Nm > 0.0 ? actuator_.position() : 0.0;
    last_point_ = powertrain_.operating_point(wheel_speed, drive_Nm, gearbox_ratio, alpha_eff);
    last_drive_Nm = drive_Nm;
    last_wheel_speed = wheel_speed;
    last_alpha_eff = alpha_eff;
    // 8. engine
    engine_state = engine_.step(dt_s_, last_point_.engine_speed_rad_s, last_point_.engine_torque_Nm,
                                last_point_.engine_power_W, last_point_.bsfc_g_per_kWh,
                                last_point_.fuel_map_g_s);
    // 9. ledger and tracking (local sums: kept in registers, added to the run's once per step)
    const double fuel_J = engine_state.fuel_rate_g_s * fuel_J_per_g_ * dt_s_;
    const double brake_power_J = last_point_.engine_power_W * dt_s_;
    acc.fuel_J += fuel_J;
    if (engine_state.at_idle_floor) acc.idle_fuel_J += fuel_J;
    acc.engine_brake_J += brake_power_J;
    acc.engine_loss_J += fuel_J - brake_power_J;
    acc.drivetrain_loss_J += brake_power_J - vstep.work.drive_J;
    acc.wheel_drive_J += vstep.work.drive_J;
    acc.aero_J += vstep.work.aero_J;
    acc.rolling_J += vstep.work.rolling_J;
    acc.brake_J += vstep.work.brake_J;
    acc.grade_J += vstep.work.grade_J;
    const double err = std::fabs(drv.speed_error_m_s);
    error_sq += err * err;
    error_max = std::max(error_max, err);
    if (drv.saturated_high) torque_limited_s += dt_s_;
    if (cvt_.over_pressure(drive_Nm, alpha_eff)) pressure_over_max_s += dt_s_;
    if (engine_state.over_wot) over_wot_s += dt_s_;
    if (engine_state.over_speed) over_speed_s += dt_s_;
    if (i + 1 == substeps_) last_driver_ = drv;
  }
  ledger_.fuel_J += acc.fuel_J;
  ledger_.idle_fuel_J += acc.idle_fuel_J;
  ledger_.engine_brake_J += acc.engine_brake_J;
  ledger_.engine_loss_J += acc.engine_loss_J;
  ledger_.drivetrain_loss_J += acc.drivetrain_loss_J;
  ledger_.wheel_drive_J += acc.wheel_drive_J;
  ledger_.aero_J += acc.aero_J;
  ledger_.rolling_J += acc.rolling_J;
  ledger_.brake_J += acc.brake_J;
  ledger_.grade_J += acc.grade_J;
  speed_error_sq_sum_ += error_sq;
  speed_error_max_ = std::max(speed_error_max_, error_max);
  internal_steps_ += substeps_;
  torque_limited_s_ += torque_limited_s;
  pressure_over_max_s_ += pressure_over_max_s;
  over_wot_s_ += over_wot_s;
  over_speed_s_ += over_speed_s;
  ledger_.kinetic_end_J = vehicle_.kinetic_energy_J();
  last_cvt_ = cvt_.point(last_wheel_speed, last_drive_Nm, last_alpha_eff);  // for record, sensors
  ++step_index_;

  // The row of this step: end-of-step state, instantaneous values of the last internal step.
  fill_step_record(cmd, engine_state, v_start, max_wheel_torque, ceiling.alpha_max);
  record_.brake_torque_Nm = std::max(0.0, -last_driver_.torque_request_Nm);
  record_.pump_ratio = last_cvt_.pump_ratio;
  record_.pressure_Pa = last_cvt_.pressure_Pa;
}

CommandDecision Plant::begin_control_step() {
  const CommandDecision cmd = link_.decide(step_index_);
  if (cmd.timed_out && cal_.expect_controller) {
    ++command_timeout_steps_;
    if (!in_timeout_) ++command_timeouts_;
  }
  in_timeout_ = cmd.timed_out;
  gear_ = hhv::model::gear_for_speed(cal_.model, vehicle_.speed_m_s());  // Table 3-7
  return cmd;
}

void Plant::fill_step_record(const CommandDecision& cmd, const EngineState& engine_state,
                             double v_start_m_s, double max_wheel_torque_Nm,
                             double motor_ceiling) {
  const double t_end = static_cast<double>(step_index_) * cal_.control_period_s;
  const CycleSample ref_end = reference_.sample(t_end);
  StepRecord& rec = record_;
  rec.step = step_index_ - 1;
  rec.time_s = t_end;
  rec.cycle_speed_m_s = ref_end.speed_m_s;
  rec.cycle_accel_m_s2 = ref_end.accel_m_s2;
  rec.vehicle_speed_m_s = vehicle_.speed_m_s();
  rec.accel_m_s2 = (vehicle_.speed_m_s() - v_start_m_s) / cal_.control_period_s;
  rec.distance_m = vehicle_.position_m();
  rec.speed_error_m_s = ref_end.speed_m_s - vehicle_.speed_m_s();
  rec.wheel_speed_rad_s = last_point_.wheel_speed_rad_s;
  rec.wheel_torque_demand_Nm = last_driver_.torque_request_Nm;
  rec.wheel_torque_Nm = std::max(0.0, last_driver_.torque_request_Nm);
  rec.max_wheel_torque_Nm = max_wheel_torque_Nm;
  rec.gear = gear_;
  rec.engine_speed_rad_s = engine_state.speed_rad_s;
  rec.engine_torque_Nm = engine_state.torque_Nm;
  rec.engine_power_W = engine_state.brake_power_W;
  rec.fuel_rate_g_s = engine_state.fuel_rate_g_s;
  rec.fuel_g = engine_.fuel_g();
  rec.motor_cmd = cmd.alpha_m;
  rec.motor_actual = actuator_.position();
  rec.motor_ceiling = motor_ceiling;
  rec.drivetrain_efficiency = last_point_.drivetrain_efficiency;
  const double fuel_power_W = engine_state.fuel_rate_g_s * fuel_J_per_g_;
  rec.efficiency = (last_point_.loaded && fuel_power_W > 0.0)
                       ? 2.0 * last_point_.wheel_torque_Nm * last_point_.wheel_speed_rad_s /
                             fuel_power_W
                       : 0.0;
  rec.command_fresh = cmd.fresh;
  rec.command_timed_out = cmd.timed_out;
  rec.torque_limited = last_driver_.saturated_high;
  rec.idle_fuel = engine_state.at_idle_floor;
}

PlantSummary Plant::summary() const {
  PlantSummary s;
  s.steps = step_index_;
  s.duration_s = static_cast<double>(step_index_) * cal_.control_period_s;
  s.distance_m = vehicle_.position_m();
  s.fuel_g = engine_.fuel_g();
  s.idle_fuel_g = ledger_.idle_fuel_J / fuel_J_per_g_;
  const double miles = s.distance_m / 1609.344;
  const double gallons = s.fuel_g * 1e-3 / cal_.model.fuel_density_kg_m3 / 0.003785411784;
  s.fuel_economy_mpg = gallons > 0.0 ? miles / gallons : 0.0;
  s.avg_efficiency_pct = ledger_.fuel_J > 0.0 ? 100.0 * ledger_.wheel_drive_J / ledger_.fuel_J : 0.0;
  s.speed_error_max_mps = speed_error_max_;
  s.speed_error_rms_mps =
      internal_steps_ > 0 ? std::sqrt(speed_error_sq_sum_ / static_cast<double>(internal_steps_))
                          : 0.0;
  s.energy = ledger_;
  s.closure_error_pct = ledger_.closure_error_pct();
  s.torque_limited_s = torque_limited_s_;
  s.motor_speed_limited_s = motor_speed_limited_s_;
  s.pump_speed_limited_s = pump_speed_limited_s_;
  s.pressure_limited_s = pressure_limited_s_;
  s.pressure_over_max_s = pressure_over_max_s_;
  s.engine_over_wot_s = over_wot_s_;
  s.engine_over_speed_s = over_speed_s_;
  s.command_timeouts = command_timeouts_;
  s.command_timeout_steps = command_timeout_steps_;
  s.commands_accepted = link_.counters().commands_accepted;
  s.commands_stale = link_.counters().commands_stale;
  s.e2e_errors = link_.counters().e2e_errors();
  s.sensor_saturations = sensors_.counters().saturated_values;
  s.model_evaluations = powertrain_.refreshes();
  s.corrected_fuel_g = s.fuel_g;
  s.corrected_fuel_economy_mpg = s.fuel_economy_mpg;
  if (cal_.accumulator.enabled) {
    s.accumulator = true;
    s.soc_start = soc_start_;
    s.soc_end = accumulator_.soc();
    s.accumulator_pressure_min_Pa = accumulator_pressure_min_Pa_;
    s.accumulator_pressure_max_Pa = accumulator_pressure_max_Pa_;
    s.accumulator_full_s = accumulator_full_s_;
    s.accumulator_empty_s = accumulator_empty_s_;
    s.engine_off_s = engine_off_s_;
    s.engine_stops = engine_.stops();
    s.engine_starts = engine_.starts();
    s.engine_forced_starts = engine_forced_starts_;
    s.restart_fuel_g = static_cast<double>(engine_.starts()) *
                       cal_.engine.restart_fuel_idle_s * cal_.engine.idle_fuel_rate_g_s;
    const double delta_J = ledger_.accumulator_end_J - ledger_.accumulator_start_J;
    s.corrected_fuel_g =
        s.fuel_g - delta_J / (cal_.accumulator.correction_engine_efficiency * fuel_J_per_g_);
    const double corrected_gallons =
        s.corrected_fuel_g * 1e-3 / cal_.model.fuel_density_kg_m3 / 0.003785411784;
    s.corrected_fuel_economy_mpg = corrected_gallons > 0.0 ? miles / corrected_gallons : 0.0;
  }
  return s;
}

}  // namespace hhv::plant
