// The plant's control step in the accumulator mode: the motor drives from or pumps into the
// accumulator (α̂m ∈ [−1, 1]), the engine drives through the mechanical path, friction brakes the rest.
#include <algorithm>
#include <cmath>

#include "hhv/model/gear_schedule.hpp"
#include "plant/plant.hpp"

namespace hhv::plant {

void Plant::advance_accumulator() {
  const hhv::model::Calibration<double>& m = cal_.model;
  const AccumulatorParams& ap = cal_.accumulator;

  const CommandDecision cmd = link_.decide(step_index_);
  if (cmd.timed_out && cal_.expect_controller) {
    ++command_timeout_steps_;
    if (!in_timeout_) ++command_timeouts_;
  }
  in_timeout_ = cmd.timed_out;
  gear_ = hhv::model::gear_for_speed(m, vehicle_.speed_m_s());  // Table 3-7
  const double gearbox_ratio = hhv::model::gear_ratio(m, gear_);
  const double inv_r = 1.0 / m.wheel_radius_m;
  const double v_start = vehicle_.speed_m_s();
  const double t0 = static_cast<double>(step_index_) * cal_.control_period_s;
  const double motor_per_wheel = m.cvt_to_spur_ratio * m.differential_ratio;  // ω2/ωw, Eq. 2.61
  const double vm = m.motor_max_displacement_m3_rad;
  const double eta_v = ap.motor_volumetric_efficiency, eta_t = ap.motor_torque_efficiency;

  double max_wheel_torque = 0.0, ceiling_hi = 1.0, regen_Nm = 0.0, friction_Nm = 0.0;
  EngineState engine_state = engine_.state();
  DriverOutput drv{};
  for (std::uint32_t i = 0; i < substeps_; ++i) {
    const double t = t0 + static_cast<double>(i) * dt_s_;
    const CycleSample ref = reference_.sample(t);
    const double v0 = vehicle_.speed_m_s();
    const double wheel_speed0 = v0 * inv_r;  // Eq. 2.6
    const double motor_speed0 = motor_per_wheel * wheel_speed0;
    const double p = accumulator_.pressure_Pa();
    // Per-wheel torque of the motor at full stroke, ideal: ξ2 ξd P Vm / 2 (Eq. 2.39's ψ Tw).
    const double unit_Nm = 0.5 * motor_per_wheel * p * vm;
    // Limits of the stroke now: the motor's speed (declutched above it), p_min, p_max.
    const bool speed_ok = motor_speed0 <= cal_.cvt_limits.motor_max_speed_rad_s;
    const bool can_draw = speed_ok && accumulator_.room_out_m3() > 0.0;
    const bool can_pump = speed_ok && accumulator_.room_in_m3() > 0.0;
    ceiling_hi = can_draw ? 1.0 : 0.0;
    actuator_.step(cmd.alpha_m, ceiling_hi, -1.0);
    double a = actuator_.position();
    if (cmd.alpha_m > 0.0 && !can_draw) accumulator_empty_s_ += dt_s_;
    if (cmd.alpha_m < 0.0 && !can_pump) accumulator_full_s_ += dt_s_;
    if ((a > 0.0 && !can_draw) || (a < 0.0 && !can_pump)) a = 0.0;

    // Engine limit (mechanical path, α̂m = 0 in Eq. 2.40) plus or minus the motor's torque.
    const double engine_speed0 =
        powertrain_.coupled_engine_speed_rad_s(wheel_speed0, gearbox_ratio);
    const double mech_max =
        powertrain_.max_wheel_torque_Nm(engine_.max_torque_Nm(engine_speed0), gearbox_ratio, 0.0);
    const double hyd_cmd_Nm = a > 0.0 ? a * unit_Nm * eta_t : a * unit_Nm / eta_t;
    max_wheel_torque = std::max(0.0, mech_max + hyd_cmd_Nm);
    drv = driver_.step(dt_s_, ref, v0, max_wheel_torque);
    const double drive_Nm = std::max(0.0, drv.torque_request_Nm);
    const double brake_Nm = std::max(0.0, -drv.torque_request_Nm);

    // The split. Braking: the motor (α̂m < 0) takes up to the whole brake demand, no motoring.
    // Driving: the motor's torque (either sign), never more than the demand.
    double a_eff = 0.0;
    if (brake_Nm > 0.0) {
      a_eff = std::min(a, 0.0);
      if (unit_Nm > 0.0 && -a_eff * unit_Nm / eta_t > brake_Nm) a_eff = -brake_Nm * eta_t / unit_Nm;
    } else if (drive_Nm > 0.0) {
      a_eff = a;
      if (unit_Nm > 0.0 && a_eff * unit_Nm * eta_t > drive_Nm) a_eff = drive_Nm / (unit_Nm * eta_t);
    }
    // Flow out of the accumulator this step (Eq. 2.30 with the motor's speed): never past the
    // working range, so p_min ≤ p ≤ p_max holds exactly.
    double fluid_out = a_eff > 0.0 ? vm * a_eff * motor_speed0 / eta_v * dt_s_
                                   : vm * a_eff * motor_speed0 * eta_v * dt_s_;
    if (fluid_out > accumulator_.room_out_m3() && fluid_out > 0.0) {
      a_eff *= accumulator_.room_out_m3() / fluid_out;
      fluid_out = accumulator_.room_out_m3();
    } else if (-fluid_out > accumulator_.room_in_m3() && fluid_out < 0.0) {
      a_eff *= accumulator_.room_in_m3() / -fluid_out;
      fluid_out = -accumulator_.room_in_m3();
    }
    const double hyd_Nm = a_eff > 0.0 ? a_eff * unit_Nm * eta_t : a_eff * unit_Nm / eta_t;
    regen_Nm = brake_Nm > 0.0 ? -hyd_Nm : 0.0;
    friction_Nm = brake_Nm - regen_Nm;
    const double engine_wheel_Nm = brake_Nm > 0.0 ? 0.0 : drive_Nm - hyd_Nm;  // ≥ 0

    const VehicleStep vstep = vehicle_.step(dt_s_, drive_Nm, brake_Nm);
    const double wheel_speed = vstep.mean_speed_m_s * inv_r;  // Eq. 2.6
    last_point_ = powertrain_.operating_point(wheel_speed, engine_wheel_Nm, gearbox_ratio, 0.0);
    engine_state = engine_.step(dt_s_, last_point_.engine_speed_rad_s, last_point_.engine_torque_Nm,
                                last_point_.engine_power_W, last_point_.bsfc_g_per_kWh,
                                last_point_.fuel_map_g_s);
    const double e_before = accumulator_.energy_J();
    accumulator_.flow_out(fluid_out);
    const double e_after = accumulator_.energy_J();

    // Ledger: the vehicle's brake work splits in the ratio of the torques (one Coulomb force);
    // the drive work splits between the engine's and the motor's torque.
    const double fuel_J = engine_state.fuel_rate_g_s * fuel_J_per_g_ * dt_s_;
    const double brake_power_J = last_point_.engine_power_W * dt_s_;
    const double regen_J = brake_Nm > 0.0 ? vstep.work.brake_J * regen_Nm / brake_Nm : 0.0;
    const double hyd_drive_J = drive_Nm > 0.0 ? vstep.work.drive_J * hyd_Nm / drive_Nm : 0.0;
    ledger_.fuel_J += fuel_J;
    if (engine_state.at_idle_floor) ledger_.idle_fuel_J += fuel_J;
    ledger_.engine_brake_J += brake_power_J;
    ledger_.engine_loss_J += fuel_J - brake_power_J;
    ledger_.drivetrain_loss_J += brake_power_J - (vstep.work.drive_J - hyd_drive_J);
    ledger_.wheel_drive_J += vstep.work.drive_J;
    ledger_.aero_J += vstep.work.aero_J;
    ledger_.rolling_J += vstep.work.rolling_J;
    ledger_.brake_J += vstep.work.brake_J - regen_J;
    ledger_.regen_J += regen_J;
    ledger_.grade_J += vstep.work.grade_J;
    ledger_.hydraulic_loss_J += (regen_J - hyd_drive_J) - (e_after - e_before);

    const double err = std::fabs(drv.speed_error_m_s);
    speed_error_sq_sum_ += err * err;
    speed_error_max_ = std::max(speed_error_max_, err);
    if (drv.saturated_high) torque_limited_s_ += dt_s_;
    if (engine_state.over_wot) over_wot_s_ += dt_s_;
    if (engine_state.over_speed) over_speed_s_ += dt_s_;
    accumulator_pressure_min_Pa_ = std::min(accumulator_pressure_min_Pa_, accumulator_.pressure_Pa());
    accumulator_pressure_max_Pa_ = std::max(accumulator_pressure_max_Pa_, accumulator_.pressure_Pa());
  }
  last_driver_ = drv;
  internal_steps_ += substeps_;
  ledger_.kinetic_end_J = vehicle_.kinetic_energy_J();
  ledger_.accumulator_end_J = accumulator_.energy_J();
  last_cvt_ = CvtPoint{};
  last_cvt_.motor_speed_rad_s = motor_per_wheel * vehicle_.wheel_speed_rad_s();
  last_cvt_.pressure_Pa = accumulator_.pressure_Pa();  // the pump strokes 0: α̂p = 0
  ++step_index_;

  const double t_end = static_cast<double>(step_index_) * cal_.control_period_s;
  const CycleSample ref_end = reference_.sample(t_end);
  StepRecord& rec = record_;
  rec.step = step_index_ - 1;
  rec.time_s = t_end;
  rec.cycle_speed_m_s = ref_end.speed_m_s;
  rec.cycle_accel_m_s2 = ref_end.accel_m_s2;
  rec.vehicle_speed_m_s = vehicle_.speed_m_s();
  rec.accel_m_s2 = (vehicle_.speed_m_s() - v_start) / cal_.control_period_s;
  rec.distance_m = vehicle_.position_m();
  rec.speed_error_m_s = ref_end.speed_m_s - vehicle_.speed_m_s();
  rec.wheel_speed_rad_s = last_point_.wheel_speed_rad_s;
  rec.wheel_torque_demand_Nm = last_driver_.torque_request_Nm;
  rec.wheel_torque_Nm = std::max(0.0, last_driver_.torque_request_Nm);
  rec.brake_torque_Nm = friction_Nm;
  rec.regen_torque_Nm = regen_Nm;
  rec.max_wheel_torque_Nm = max_wheel_torque;
  rec.gear = gear_;
  rec.engine_speed_rad_s = engine_state.speed_rad_s;
  rec.engine_torque_Nm = engine_state.torque_Nm;
  rec.engine_power_W = engine_state.brake_power_W;
  rec.fuel_rate_g_s = engine_state.fuel_rate_g_s;
  rec.fuel_g = engine_.fuel_g();
  rec.motor_cmd = cmd.alpha_m;
  rec.motor_actual = actuator_.position();
  rec.motor_ceiling = ceiling_hi;
  rec.pump_ratio = 0.0;
  rec.pressure_Pa = rec.accumulator_pressure_Pa = accumulator_.pressure_Pa();
  rec.soc = accumulator_.soc();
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

}  // namespace hhv::plant
