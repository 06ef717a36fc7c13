// The plant's control step in the accumulator mode: the motor drives from or pumps into the
// accumulator (α̂m ∈ [−1, 1]), the engine drives through the mechanical path or stops (stop/start),
// friction brakes the rest.
#include <algorithm>
#include <cmath>

#include "hhv/model/accumulator_motor.hpp"
#include "hhv/model/gear_schedule.hpp"
#include "plant/plant.hpp"

namespace hhv::plant {

void Plant::advance_accumulator() {
  const hhv::model::Calibration<double>& m = cal_.model;
  const AccumulatorParams& ap = cal_.accumulator;

  const CommandDecision cmd = begin_control_step();
  const double gearbox_ratio = hhv::model::gear_ratio(m, gear_);
  const double inv_r = 1.0 / m.wheel_radius_m;
  const double v_start = vehicle_.speed_m_s();
  const double t0 = static_cast<double>(step_index_) * cal_.control_period_s;
  const double motor_per_wheel = m.cvt_to_spur_ratio * m.differential_ratio;  // ω2/ωw, Eq. 2.61
  const hhv::model::AccumulatorMotorParams<double>& mp = ap.motor;
  // The motor's stroke for a torque to round-off (2^-40), and below kEngineNeededNm the
  // residual demand is that round-off, not the engine's (N·m).
  constexpr int kStrokeHalvings = 40;
  constexpr double kEngineNeededNm = 1e-3;
  constexpr double kStopShare = 0.02;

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

    // Engine limit (mechanical path, α̂m = 0 in Eq. 2.40) plus or minus the motor's torque
    // (Eq. 2.60 efficiencies, accumulator_motor.hpp). A stopped engine the ECU keeps stopped
    // adds nothing: the motor alone drives (the driver is limited to it while its stroke ramps).
    const bool held_off = !engine_.state().running && cmd.engine_stop;
    const double engine_speed0 =
        powertrain_.coupled_engine_speed_rad_s(wheel_speed0, gearbox_ratio);
    const double mech_max =
        held_off ? 0.0
                 : powertrain_.max_wheel_torque_Nm(engine_.max_torque_Nm(engine_speed0),
                                                   gearbox_ratio, 0.0);
    const double hyd_cmd_Nm =
        hhv::model::accumulator_motor_wheel_torque_Nm(m, mp, a, p, motor_speed0);
    max_wheel_torque = std::max(0.0, mech_max + hyd_cmd_Nm);
    drv = driver_.step(dt_s_, ref, v0, max_wheel_torque);
    double drive_Nm = std::max(0.0, drv.torque_request_Nm);
    const double brake_Nm = std::max(0.0, -drv.torque_request_Nm);

    // The split. Braking: the motor (α̂m < 0) takes up to the whole brake demand, no motoring.
    // Driving: the motor's torque (either sign), never more than the demand; the stroke that
    // gives exactly the demand by bisection when the command would give more.
    double a_eff = 0.0;
    if (brake_Nm > 0.0) {
      a_eff = std::min(a, 0.0);
      if (-hhv::model::accumulator_motor_wheel_torque_Nm(m, mp, a_eff, p, motor_speed0) > brake_Nm)
        a_eff = hhv::model::accumulator_motor_alpha_for_torque(m, mp, -brake_Nm, p, motor_speed0,
                                                               kStrokeHalvings);
    } else if (drive_Nm > 0.0) {
      a_eff = a;
      if (hhv::model::accumulator_motor_wheel_torque_Nm(m, mp, a_eff, p, motor_speed0) > drive_Nm)
        a_eff = hhv::model::accumulator_motor_alpha_for_torque(m, mp, drive_Nm, p, motor_speed0,
                                                               kStrokeHalvings);
    }
    // Flow out of the accumulator this step (Eq. 2.30 with the motor's speed): never past the
    // working range, so p_min ≤ p ≤ p_max holds exactly.
    double fluid_out =
        hhv::model::accumulator_motor_flow_out_m3_s(m, mp, a_eff, p, motor_speed0) * dt_s_;
    if (fluid_out > accumulator_.room_out_m3() && fluid_out > 0.0) {
      a_eff *= accumulator_.room_out_m3() / fluid_out;
      fluid_out = accumulator_.room_out_m3();
    } else if (-fluid_out > accumulator_.room_in_m3() && fluid_out < 0.0) {
      a_eff *= accumulator_.room_in_m3() / -fluid_out;
      fluid_out = -accumulator_.room_in_m3();
    }
    double hyd_Nm = hhv::model::accumulator_motor_wheel_torque_Nm(m, mp, a_eff, p, motor_speed0);
    regen_Nm = brake_Nm > 0.0 ? -hyd_Nm : 0.0;
    friction_Nm = brake_Nm - regen_Nm;
    double engine_wheel_Nm = brake_Nm > 0.0 ? 0.0 : drive_Nm - hyd_Nm;  // ≥ 0

    // Stop/start: the engine stops when the ECU lets it (CmdEngineStop, never on a lost
    // command) and the motor meets the whole demand; otherwise it runs. Held off, it restarts
    // against the ECU's wish (counted as forced) only when the driver asks for more than the
    // motor gives at full stroke (or at the accumulator's limit).
    // A running engine stops when the motor carries all but kStopShare of the demand (the
    // ECU's stroke is quantised on the bus); the driver then gets what the motor gives.
    const bool engine_needed =
        engine_wheel_Nm > std::max(kEngineNeededNm, kStopShare * drive_Nm);
    const bool motor_at_most = a >= 1.0 || !can_draw;
    const bool forced = held_off && drv.saturated_high && motor_at_most;
    const bool stop = cmd.engine_stop && (held_off ? !forced : !engine_needed);
    if (stop && drive_Nm > 0.0) {  // the motor alone
      drive_Nm = std::max(0.0, hyd_Nm);
      engine_wheel_Nm = 0.0;
    }
    if (forced) ++engine_forced_starts_;

    const VehicleStep vstep = vehicle_.step(dt_s_, drive_Nm, brake_Nm);
    const double wheel_speed = vstep.mean_speed_m_s * inv_r;  // Eq. 2.6
    last_point_ = powertrain_.operating_point(wheel_speed, engine_wheel_Nm, gearbox_ratio, 0.0);
    if (stop) {
      engine_state = engine_.step_stopped(dt_s_);
      engine_off_s_ += dt_s_;
    } else {
      engine_state = engine_.step(dt_s_, last_point_.engine_speed_rad_s,
                                  last_point_.engine_torque_Nm, last_point_.engine_power_W,
                                  last_point_.bsfc_g_per_kWh, last_point_.fuel_map_g_s);
    }
    const double e_before = accumulator_.energy_J();
    accumulator_.flow_out(fluid_out);
    const double e_after = accumulator_.energy_J();

    // Ledger: the vehicle's brake work splits in the ratio of the torques (one Coulomb force);
    // the drive work splits between the engine's and the motor's torque. A restart's fuel is
    // an engine loss.
    const double fuel_J =
        (engine_state.fuel_rate_g_s * dt_s_ + engine_state.restart_fuel_g) * fuel_J_per_g_;
    const double brake_power_J = stop ? 0.0 : last_point_.engine_power_W * dt_s_;
    const double regen_J = brake_Nm > 0.0 ? vstep.work.brake_J * regen_Nm / brake_Nm : 0.0;
    const double hyd_drive_J = drive_Nm > 0.0 ? vstep.work.drive_J * hyd_Nm / drive_Nm : 0.0;
    ledger_.fuel_J += fuel_J;
    if (engine_state.at_idle_floor) {  // the idle flow, not the start enrichment on top
      ledger_.idle_fuel_J +=
          (engine_state.fuel_rate_g_s - engine_state.restart_fuel_rate_g_s) * dt_s_ * fuel_J_per_g_;
    }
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

  fill_step_record(cmd, engine_state, v_start, max_wheel_torque, ceiling_hi);
  StepRecord& rec = record_;
  rec.brake_torque_Nm = friction_Nm;
  rec.regen_torque_Nm = regen_Nm;
  rec.pump_ratio = 0.0;
  rec.pressure_Pa = rec.accumulator_pressure_Pa = accumulator_.pressure_Pa();
  rec.soc = accumulator_.soc();
  rec.engine_running = engine_state.running;
}

}  // namespace hhv::plant
