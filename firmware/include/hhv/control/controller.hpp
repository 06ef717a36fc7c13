// The drivetrain controller as the ECU runs it: received frames → codec → Inputs, the pure core at
// each fixed step, Outputs → codec → ECU_COMMAND and ECU_STATUS through the platform's transmit hook.
#pragma once
#include <cstdint>

#include "hhv/can/frame.hpp"
#include "hhv/can/messages.hpp"
#include "hhv/control/calibration.hpp"
#include "hhv/control/core.hpp"
#include "hhv/control/grow_only.hpp"
#include "hhv/control/input_monitor.hpp"
#include "hhv/control/signals.hpp"
#include "hhv/model/model.hpp"

namespace hhv::control {

// The core's enums are the DBC's VAL_ tables, value for value.
static_assert(static_cast<int>(State::init) == static_cast<int>(hhv::can::EcuState::init) &&
                  static_cast<int>(State::standby) == static_cast<int>(hhv::can::EcuState::standby) &&
                  static_cast<int>(State::active) == static_cast<int>(hhv::can::EcuState::active) &&
                  static_cast<int>(State::degraded) == static_cast<int>(hhv::can::EcuState::degraded),
              "State must match the DBC's EcuState VAL_ table");
static_assert(
    static_cast<int>(InactiveReason::none) == static_cast<int>(hhv::can::InactiveReason::none) &&
        static_cast<int>(InactiveReason::init) == static_cast<int>(hhv::can::InactiveReason::init) &&
        static_cast<int>(InactiveReason::not_moving) ==
            static_cast<int>(hhv::can::InactiveReason::not_moving) &&
        static_cast<int>(InactiveReason::decelerating) ==
            static_cast<int>(hhv::can::InactiveReason::decelerating) &&
        static_cast<int>(InactiveReason::no_gain) ==
            static_cast<int>(hhv::can::InactiveReason::no_gain) &&
        static_cast<int>(InactiveReason::constraint) ==
            static_cast<int>(hhv::can::InactiveReason::constraint) &&
        static_cast<int>(InactiveReason::degraded) ==
            static_cast<int>(hhv::can::InactiveReason::degraded),
    "InactiveReason must match the DBC's InactiveReason VAL_ table");
#define HHV_SAME_ENERGY_MODE(name) \
  (static_cast<int>(EnergyMode::name) == static_cast<int>(hhv::can::EnergyMode::name))
static_assert(HHV_SAME_ENERGY_MODE(none) && HHV_SAME_ENERGY_MODE(engine_only) &&
                  HHV_SAME_ENERGY_MODE(assist) && HHV_SAME_ENERGY_MODE(motor_only) &&
                  HHV_SAME_ENERGY_MODE(engine_charging) && HHV_SAME_ENERGY_MODE(regenerating) &&
                  HHV_SAME_ENERGY_MODE(standing_engine_off),
              "EnergyMode must match the DBC's EnergyMode VAL_ table");
#undef HHV_SAME_ENERGY_MODE

/// What the platform gives the controller: a transmit function for one frame. `transmit`
/// returns true if the frame was queued; it is called from step() only, twice per step.
struct PlatformHooks {
  void* user = nullptr;  ///< passed back to transmit
  bool (*transmit)(void* user, const hhv::can::Frame& f) = nullptr;  ///< must not be null
};

/// Whether a controller was constructed with usable arguments.
enum class ControllerStatus : std::uint8_t {
  ok = 0,               ///< ready
  null_transmit = 1,    ///< hooks.transmit is null: step() computes but sends nothing (counted)
  bad_calibration = 2,  ///< a calibration value is out of range (invalid_calibration_field()):
                        ///< the controller stays in INIT and commands CmdValid = 0
};

/// Name of a controller status. Returns a static string. Cost: one switch.
constexpr const char* to_string(ControllerStatus status) noexcept {
  switch (status) {
    case ControllerStatus::ok: return "ok";
    case ControllerStatus::null_transmit: return "null_transmit";
    case ControllerStatus::bad_calibration: return "bad_calibration";
  }
  return "?";
}

/// The first field of `cal` outside its documented range (calibration.hpp), or nullptr if all
/// are in range. Returns a static string naming the field. Cost: O(1).
template <typename Real>
const char* invalid_calibration_field(const ControllerCalibration<Real>& cal) noexcept {
  auto positive = [](Real x) { return is_finite(x) && x > Real(0); };
  auto non_negative = [](Real x) { return is_finite(x) && x >= Real(0); };
  if (!positive(cal.step_period_s)) return "step_period_s";
  if (cal.algorithm != Algorithm::optimal && cal.algorithm != Algorithm::thesis) return "algorithm";
  if (cal.optimiser.coarse_points < 1 || cal.optimiser.coarse_points > 1000) {
    return "optimiser.coarse_points";
  }
  if (cal.optimiser.golden_iterations < 0 || cal.optimiser.golden_iterations > 1000) {
    return "optimiser.golden_iterations";
  }
  for (std::uint8_t i = 0; i < kInputCount; ++i) {
    if (cal.timeouts.timeout_us[i] == 0U) return "timeouts.timeout_us";
  }
  if (cal.recovery_good_steps < 1U) return "recovery_good_steps";
  if (!positive(cal.rate_limit_per_s)) return "rate_limit_per_s";
  if (!positive(cal.degraded_ramp_per_s)) return "degraded_ramp_per_s";
  if (!non_negative(cal.release_gain)) return "release_gain";
  if (!is_finite(cal.engage_gain) || cal.engage_gain < cal.release_gain) return "engage_gain";
  if (!non_negative(cal.target_deadband) || !(cal.target_deadband < Real(1))) {
    return "target_deadband";
  }
  if (!non_negative(cal.min_wheel_speed_rad_s)) return "min_wheel_speed_rad_s";
  if (!non_negative(cal.min_wheel_torque_Nm)) return "min_wheel_torque_Nm";
  if (cal.accumulator.enabled) {
    const AccumulatorCalibration<Real>& a = cal.accumulator;
    auto fraction = [](Real x) { return is_finite(x) && x > Real(0) && x <= Real(1); };
    if (!positive(a.min_pressure_Pa) || !(a.max_pressure_Pa > a.min_pressure_Pa)) {
      return "accumulator.min_pressure_Pa";
    }
    if (!non_negative(a.pressure_margin_Pa)) return "accumulator.pressure_margin_Pa";
    if (!fraction(a.motor.constant_volumetric_efficiency)) {
      return "accumulator.motor.constant_volumetric_efficiency";
    }
    if (!fraction(a.motor.constant_torque_efficiency)) {
      return "accumulator.motor.constant_torque_efficiency";
    }
    if (!positive(a.motor_max_speed_rad_s)) return "accumulator.motor_max_speed_rad_s";
    if (!non_negative(a.equivalence_min) || !(a.equivalence_max >= a.equivalence_min)) {
      return "accumulator.equivalence_min";
    }
    if (!is_finite(a.equivalence_factor) || !is_finite(a.soc_feedback_gain)) {
      return "accumulator.equivalence_factor";
    }
    if (!is_finite(a.soc_target)) return "accumulator.soc_target";
    if (!non_negative(a.idle_fuel_rate_g_s)) return "accumulator.idle_fuel_rate_g_s";
    if (!positive(a.rate_limit_per_s)) return "accumulator.rate_limit_per_s";
    if (!is_finite(a.engine_stop_min_soc)) return "accumulator.engine_stop_min_soc";
    if (!non_negative(a.regen_share)) return "accumulator.regen_share";
    if (!positive(a.usable_energy_J)) return "accumulator.usable_energy_J";
    if (!non_negative(a.restart_fuel_g)) return "accumulator.restart_fuel_g";
    if (!positive(a.engine_stop_horizon_s)) return "accumulator.engine_stop_horizon_s";
    if (!non_negative(a.engine_min_dwell_s)) return "accumulator.engine_min_dwell_s";
  }
  return nullptr;
}

/// Every grow-only counter of the controller (saturating at 2^32 − 1, never reset).
struct Counters {
  InputCounters input[kInputCount] = {};  ///< per input, indexed by index_of(InputId)
  std::uint32_t unknown_id_frames = 0;    ///< frames whose ID is not in the DBC
  std::uint32_t ignored_frames = 0;       ///< DBC frames the ECU does not receive (its own)
  std::uint32_t steps = 0;                ///< step() calls
  std::uint32_t steps_without_sync = 0;   ///< step() calls with no fresh PLANT_SYNC since the last
  std::uint32_t degraded_entries = 0;     ///< transitions into DEGRADED
  std::uint32_t recoveries = 0;           ///< transitions DEGRADED → STANDBY
  std::uint32_t nonfinite_rejections = 0; ///< non-finite optimum, gain or command replaced by 0
  std::uint32_t encode_failures = 0;      ///< output frames the codec refused (not sent)
  std::uint32_t transmit_failures = 0;    ///< frames the transmit hook refused or could not take
};

/// The controller. Construct with a calibration and the platform hooks; call on_frame() for
/// every received frame and step() at the fixed step; it transmits ECU_COMMAND then ECU_STATUS
/// through hooks.transmit. No heap, no exceptions; sizeof is a few hundred bytes plus the model
/// calibration. Not thread-safe: call everything from one context.
template <typename Real>
class Controller {
 public:
  /// Keeps a copy of `cal` and `hooks`; status() tells whether they are usable. Cost: the BSFC
  /// polynomial expansion (≈ 10 flops) and a range check of the calibration.
  Controller(const ControllerCalibration<Real>& cal, const PlatformHooks& hooks) noexcept
      : cal_(cal), bsfc_(hhv::model::scaled_bsfc_polynomial(cal.model)), hooks_(hooks) {
    if (invalid_calibration_field(cal_) != nullptr) {
      status_ = ControllerStatus::bad_calibration;
    } else if (hooks_.transmit == nullptr) {
      status_ = ControllerStatus::null_transmit;
    }
  }

  /// Takes one received frame at `now_us` (simulation time in lockstep, monotonic wall time in
  /// realtime): checks DLC, E2E CRC and counter, decodes with the DBC range check and keeps the
  /// freshest valid value of its input. A valid PLANT_SYNC makes sync_pending() true. Returns
  /// what became of the frame. Cost: 18 CRC table look-ups and one decode; no model evaluation.
  FrameResult on_frame(const hhv::can::Frame& frame, std::uint64_t now_us) noexcept {
    FrameResult result = FrameResult::unknown_id;
    switch (frame.id) {
      case hhv::can::ids::kPlantSync: {
        hhv::can::PlantSync<Real> m{};
        result = monitor_.accept(InputId::sync, frame, now_us, m);
        if (result == FrameResult::accepted) {
          inputs_.sync_step = m.sync_step;
          last_sync_step_ = m.sync_step;
          sync_phase_ = m.sync_phase;
          sync_pending_ = true;
        }
        break;
      }
      case hhv::can::ids::kPlantWheel: {
        hhv::can::PlantWheel<Real> m{};
        result = monitor_.accept(InputId::wheel, frame, now_us, m);
        if (result == FrameResult::accepted) {
          inputs_.wheel_speed_rad_s = m.rear_wheel_speed_rad_s;
          inputs_.vehicle_speed_m_s = m.vehicle_speed_m_s;
        }
        break;
      }
      case hhv::can::ids::kPlantDemand: {
        hhv::can::PlantDemand<Real> m{};
        result = monitor_.accept(InputId::demand, frame, now_us, m);
        if (result == FrameResult::accepted) {
          inputs_.wheel_torque_demand_Nm = m.wheel_torque_demand_nm;
          inputs_.vehicle_accel_demand_m_s2 = m.vehicle_accel_demand_m_s2;
        }
        break;
      }
      case hhv::can::ids::kPlantEngine: {
        hhv::can::PlantEngine<Real> m{};
        result = monitor_.accept(InputId::engine, frame, now_us, m);
        if (result == FrameResult::accepted) {
          inputs_.gear = m.engine_gear;
          inputs_.engine_speed_rad_s = m.engine_speed_rpm * kRadPerSecPerRpm;
          inputs_.engine_torque_Nm = m.engine_torque_nm;
          inputs_.fuel_rate_g_s = m.fuel_rate_g_s;
        }
        break;
      }
      case hhv::can::ids::kPlantCvt: {
        hhv::can::PlantCvt<Real> m{};
        result = monitor_.accept(InputId::cvt, frame, now_us, m);
        if (result == FrameResult::accepted) {
          inputs_.motor_displacement_measured = m.motor_swash_ratio;
          inputs_.pump_displacement_measured = m.pump_swash_ratio;
          inputs_.cvt_pressure_Pa = m.cvt_pressure_bar * kPaPerBar;
        }
        break;
      }
      case hhv::can::ids::kPlantAccum: {
        if (!cal_.accumulator.enabled) {
          result = FrameResult::ignored;
          count_up(ignored_frames_);
          break;
        }
        // Supervised like the other inputs (DLC, CRC, counter, range; timeout in step()), in
        // slot 0 of a monitor of its own: ECU_STATUS has no flags for it (docs/accumulator.md).
        hhv::can::PlantAccum<Real> m{};
        result = accum_monitor_.accept(InputId::sync, frame, now_us, m);
        if (result == FrameResult::accepted) {
          accum_pressure_Pa_ = m.accum_pressure_bar * kPaPerBar;
          accum_soc_ = m.accum_soc;
          brake_demand_Nm_ = m.brake_torque_demand_nm;
        }
        break;
      }
      case hhv::can::ids::kEcuCommand:
      case hhv::can::ids::kEcuEnergy:
      case hhv::can::ids::kEcuStatus:
        result = FrameResult::ignored;
        count_up(ignored_frames_);
        break;
      default:
        result = FrameResult::unknown_id;
        count_up(unknown_id_frames_);
        break;
    }
    refresh_counters();
    return result;
  }

  /// One fixed step at `now_us`: timeouts, the core (supervise, gate, optimise, shape), then
  /// ECU_COMMAND (echoing last_sync_step()) and ECU_STATUS through hooks.transmit, in that
  /// order; clears sync_pending(). Cost: one optimise_at_wheel (≈ 27 model evaluations) when
  /// the CVT may engage, plus two encodes (18 CRC look-ups); none of the model in INIT/DEGRADED.
  void step(std::uint64_t now_us) noexcept {
    count_up(steps_);
    if (!sync_pending_) {
      count_up(steps_without_sync_);
    }
    monitor_.evaluate(cal_.timeouts, now_us, inputs_.validity);
    if (status_ != ControllerStatus::bad_calibration) {
      core_step(cal_, bsfc_, inputs_, core_, outputs_);
    } else {
      outputs_ = Outputs<Real>{};
      for (std::uint8_t i = 0; i < kInputCount; ++i) {
        outputs_.faults.mask[i] = inputs_.validity[i].faults;
      }
      outputs_.sync_step_echo = inputs_.sync_step;
    }
    if (cal_.accumulator.enabled && status_ != ControllerStatus::bad_calibration) {
      energy_management(now_us);
    }
    transmit_command();
    if (cal_.accumulator.enabled) transmit_energy();
    transmit_status();
    sync_pending_ = false;
    refresh_counters();
  }

  /// The outputs of the latest step (INIT, command 0, invalid before the first). Cost: O(1).
  const Outputs<Real>& outputs() const noexcept { return outputs_; }
  /// The inputs as the latest step saw them (freshest valid values, validity). Cost: O(1).
  const Inputs<Real>& inputs() const noexcept { return inputs_; }
  /// Every grow-only counter. Cost: O(1).
  const Counters& counters() const noexcept { return counters_; }
  /// The input supervision (per-input counters and E2E state). Cost: O(1).
  const InputMonitor& monitor() const noexcept { return monitor_; }
  /// The calibration in use. Cost: O(1).
  const ControllerCalibration<Real>& calibration() const noexcept { return cal_; }
  /// The accumulator mode: PLANT_ACCUM's supervision (slot 0 = PLANT_ACCUM). Cost: O(1).
  const InputMonitor& accumulator_monitor() const noexcept { return accum_monitor_; }
  /// The accumulator mode: the energy management's decision of the latest step. Cost: O(1).
  const EnergyDecision<Real>& energy_decision() const noexcept { return energy_decision_; }
  /// Whether the constructor's arguments are usable. Cost: O(1).
  ControllerStatus status() const noexcept { return status_; }
  /// SyncStep of the latest valid PLANT_SYNC (its low 16 bits are echoed in ECU_COMMAND).
  /// Cost: O(1).
  std::uint32_t last_sync_step() const noexcept { return last_sync_step_; }
  /// SyncPhase of the latest valid PLANT_SYNC. Cost: O(1).
  hhv::can::SyncPhase last_sync_phase() const noexcept { return sync_phase_; }
  /// True if a valid PLANT_SYNC arrived since the last step() (lockstep hosts step on it).
  /// Cost: O(1).
  bool sync_pending() const noexcept { return sync_pending_; }
  /// The ECU_COMMAND frame of the latest step (dlc 0 before the first). Cost: O(1).
  const hhv::can::Frame& last_command_frame() const noexcept { return command_frame_; }
  /// The ECU_ENERGY frame of the latest step (accumulator mode; dlc 0 before). Cost: O(1).
  const hhv::can::Frame& last_energy_frame() const noexcept { return energy_frame_; }
  /// The ECU_STATUS frame of the latest step (dlc 0 before the first). Cost: O(1).
  const hhv::can::Frame& last_status_frame() const noexcept { return status_frame_; }

 private:
  /// The accumulator mode, after the core: replaces the core's command by the energy
  /// management's signed α̂m, rate-limited; in INIT the core's (invalid) command stands; in
  /// DEGRADED, with PLANT_ACCUM lost, or until it has been valid for recovery_good_steps steps
  /// in a row, the command ramps to 0 at degraded_ramp_per_s and the engine runs.
  /// Cost: one energy_management_step (≤ 22 BSFC evaluations).
  void energy_management(std::uint64_t now_us) noexcept {
    accum_monitor_.evaluate(cal_.timeouts, now_us, accum_validity_);
    // PLANT_ACCUM recovers like the other inputs: recovery_good_steps valid steps in a row.
    if (!accum_validity_[0].valid) {
      accum_good_run_ = 0;
    } else if (accum_good_run_ < 0xFFFFFFFFU) {
      ++accum_good_run_;
    }
    if (outputs_.state == State::init) return;
    const bool usable = outputs_.state != State::degraded && accum_validity_[0].valid &&
                        accum_good_run_ >= cal_.recovery_good_steps;
    Real target = Real(0), rate = cal_.degraded_ramp_per_s;
    if (usable) {
      energy_decision_ = energy_management_step(
          cal_.accumulator, cal_.model, bsfc_, inputs_.wheel_speed_rad_s,
          inputs_.wheel_torque_demand_Nm, brake_demand_Nm_, inputs_.gear, accum_pressure_Pa_,
          accum_soc_, energy_memory_, cal_.step_period_s);
      target = energy_decision_.alpha_m;
      rate = cal_.accumulator.rate_limit_per_s;
      // The state ECU_STATUS reports is the energy management's: ACTIVE while it commands the
      // motor or stops the engine, STANDBY otherwise (the core's power-split reason is moot).
      const bool acting = energy_decision_.mode != EnergyMode::none &&
                          energy_decision_.mode != EnergyMode::engine_only;
      outputs_.state = acting ? State::active : State::standby;
      if (acting) {
        outputs_.inactive_reason = InactiveReason::none;
      } else if (outputs_.inactive_reason == InactiveReason::none) {
        outputs_.inactive_reason = InactiveReason::no_gain;
      }
    } else {
      energy_decision_ = EnergyDecision<Real>{};  // the engine runs (CmdEngineStop = 0)
      energy_memory_ = EnergyMemory{};
    }
    if (!is_finite(target)) target = Real(0);
    const Real max_step = rate * cal_.step_period_s;
    Real delta = target - accum_command_;
    if (delta > max_step) delta = max_step;
    if (delta < -max_step) delta = -max_step;
    accum_command_ += delta;
    if (!is_finite(accum_command_)) accum_command_ = Real(0);
    outputs_.motor_displacement_command = accum_command_;
    outputs_.command_valid = true;
  }

  static constexpr Real kRadPerSecPerRpm = Real(3.14159265358979323846 / 30.0);  ///< rpm → rad/s
  static constexpr Real kPaPerBar = Real(1e5);                                     ///< bar → Pa

  /// Hands one frame to the platform. Returns false (and counts) if there is no hook or the
  /// hook refused it. Cost: the hook's.
  bool send(const hhv::can::Frame& f) noexcept {
    if (hooks_.transmit == nullptr || !hooks_.transmit(hooks_.user, f)) {
      count_up(transmit_failures_);
      return false;
    }
    return true;
  }

  /// Encodes this step's ECU_COMMAND (next alive counter, CRC) and sends it; a codec refusal
  /// is counted and nothing is sent. Returns nothing. Cost: one encode (9 CRC look-ups).
  void transmit_command() noexcept {
    hhv::can::EcuCommand<Real> m{};
    m.cmd_valid = outputs_.command_valid;
    m.cmd_motor_displacement = outputs_.motor_displacement_command;
    m.cmd_step_echo = static_cast<std::uint16_t>(last_sync_step_ & 0xFFFFU);
    m.cmd_engine_stop = cal_.accumulator.enabled && energy_decision_.engine_stop;
    encode_and_send(m, command_counter_, command_frame_);
  }

  /// Encodes `m` with the alive counter `counter` (then advanced), keeps the frame in `last`
  /// and sends it; a codec refusal is counted and nothing is sent or kept. Returns nothing.
  /// Cost: one encode (9 CRC look-ups) and the hook's.
  template <typename Message>
  void encode_and_send(Message& m, std::uint8_t& counter, hhv::can::Frame& last) noexcept {
    m.alive_counter = counter;
    hhv::can::Frame f{};
    if (hhv::can::encode(m, f) != hhv::can::Status::ok) {
      count_up(encode_failures_);
      return;
    }
    last = f;
    counter = hhv::can::e2e::next_counter(counter);
    send(f);
  }

  /// The accumulator mode: encodes this step's ECU_ENERGY (the energy management's mode,
  /// equivalence factor and cost, PLANT_ACCUM's fault flags) and sends it; a codec refusal is
  /// counted and nothing is sent. Returns nothing. Cost: one encode (9 CRC look-ups).
  void transmit_energy() noexcept {
    hhv::can::EcuEnergy<Real> m{};
    m.energy_mode = static_cast<hhv::can::EnergyMode>(energy_decision_.mode);
    const std::uint8_t f = accum_validity_[0].faults;
    m.flt_accum_timeout = (f & fault::kTimeout) != 0U;
    m.flt_accum_crc = (f & fault::kCrc) != 0U;
    m.flt_accum_counter = (f & fault::kCounter) != 0U;
    m.flt_accum_dlc = (f & fault::kDlc) != 0U;
    m.flt_accum_range = (f & fault::kRange) != 0U;
    m.equivalence_factor = clamp_finite(energy_decision_.equivalence_factor, Real(0), Real(60));
    m.equivalent_fuel_rate_g_s =
        clamp_finite(energy_decision_.equivalent_fuel_g_s, Real(0), Real(60));
    encode_and_send(m, energy_counter_, energy_frame_);
  }

  /// Encodes this step's ECU_STATUS from the outputs (1:1) and sends it; a codec refusal is
  /// counted and nothing is sent. Returns nothing. Cost: one encode (9 CRC look-ups).
  void transmit_status() noexcept {
    hhv::can::EcuStatus<Real> m{};
    m.ecu_state = static_cast<hhv::can::EcuState>(outputs_.state);
    const InputFaults& f = outputs_.faults;
    m.flt_sync_timeout = f.has(InputId::sync, fault::kTimeout);
    m.flt_sync_crc = f.has(InputId::sync, fault::kCrc);
    m.flt_sync_counter = f.has(InputId::sync, fault::kCounter);
    m.flt_sync_dlc = f.has(InputId::sync, fault::kDlc);
    m.flt_sync_range = f.has(InputId::sync, fault::kRange);
    m.flt_wheel_timeout = f.has(InputId::wheel, fault::kTimeout);
    m.flt_wheel_crc = f.has(InputId::wheel, fault::kCrc);
    m.flt_wheel_counter = f.has(InputId::wheel, fault::kCounter);
    m.flt_wheel_dlc = f.has(InputId::wheel, fault::kDlc);
    m.flt_wheel_range = f.has(InputId::wheel, fault::kRange);
    m.flt_demand_timeout = f.has(InputId::demand, fault::kTimeout);
    m.flt_demand_crc = f.has(InputId::demand, fault::kCrc);
    m.flt_demand_counter = f.has(InputId::demand, fault::kCounter);
    m.flt_demand_dlc = f.has(InputId::demand, fault::kDlc);
    m.flt_demand_range = f.has(InputId::demand, fault::kRange);
    m.flt_engine_timeout = f.has(InputId::engine, fault::kTimeout);
    m.flt_engine_crc = f.has(InputId::engine, fault::kCrc);
    m.flt_engine_counter = f.has(InputId::engine, fault::kCounter);
    m.flt_engine_dlc = f.has(InputId::engine, fault::kDlc);
    m.flt_engine_range = f.has(InputId::engine, fault::kRange);
    m.flt_cvt_timeout = f.has(InputId::cvt, fault::kTimeout);
    m.flt_cvt_crc = f.has(InputId::cvt, fault::kCrc);
    m.flt_cvt_counter = f.has(InputId::cvt, fault::kCounter);
    m.flt_cvt_dlc = f.has(InputId::cvt, fault::kDlc);
    m.flt_cvt_range = f.has(InputId::cvt, fault::kRange);
    m.inactive_reason = static_cast<hhv::can::InactiveReason>(outputs_.inactive_reason);
    m.pred_eff_overall_pct =
        clamp_finite(outputs_.predicted_overall_efficiency * Real(100), Real(0), Real(100));
    m.pred_eff_conventional_pct =
        clamp_finite(outputs_.predicted_conventional_efficiency * Real(100), Real(0), Real(100));
    encode_and_send(m, status_counter_, status_frame_);
  }

  /// Gathers the monitor's, the core's and the adapter's counters into counters_. Returns
  /// nothing. Cost: ~40 word copies.
  void refresh_counters() noexcept {
    for (std::uint8_t i = 0; i < kInputCount; ++i) {
      counters_.input[i] = monitor_.counters(static_cast<InputId>(i));
      const std::uint32_t implausible = core_.implausible_values[i];
      // Range faults the core found in decoded values add to the frame range errors.
      const std::uint32_t sum = counters_.input[i].range_errors + implausible;
      counters_.input[i].range_errors = sum < implausible ? 0xFFFFFFFFU : sum;
    }
    counters_.unknown_id_frames = unknown_id_frames_;
    counters_.ignored_frames = ignored_frames_;
    counters_.steps = steps_;
    counters_.steps_without_sync = steps_without_sync_;
    counters_.degraded_entries = core_.supervisor.degraded_entries;
    counters_.recoveries = core_.supervisor.recoveries;
    counters_.nonfinite_rejections = core_.shaper.nonfinite_rejections;
    counters_.encode_failures = encode_failures_;
    counters_.transmit_failures = transmit_failures_;
  }

  ControllerCalibration<Real> cal_;          ///< the calibration in use (a copy)
  hhv::model::BsfcPolynomial<Real> bsfc_;    ///< BSFC map expanded once (Eqs. 3.1–3.2)
  PlatformHooks hooks_;                      ///< the platform's transmit
  ControllerStatus status_ = ControllerStatus::ok;  ///< constructor argument check
  InputMonitor monitor_{};                   ///< per-input supervision
  Inputs<Real> inputs_{};                    ///< freshest valid values, validity of the last step
  CoreState<Real> core_{};                   ///< the pure core's memory
  Outputs<Real> outputs_{};                  ///< outputs of the last step
  Counters counters_{};                      ///< snapshot of every counter
  hhv::can::Frame command_frame_{};          ///< ECU_COMMAND of the last step
  hhv::can::Frame status_frame_{};           ///< ECU_STATUS of the last step
  std::uint32_t last_sync_step_ = 0;         ///< SyncStep of the latest valid PLANT_SYNC
  hhv::can::SyncPhase sync_phase_ = hhv::can::SyncPhase::idle;  ///< its SyncPhase
  bool sync_pending_ = false;                ///< a valid PLANT_SYNC since the last step
  std::uint8_t command_counter_ = 0;         ///< next ECU_COMMAND alive counter
  std::uint8_t status_counter_ = 0;          ///< next ECU_STATUS alive counter
  std::uint32_t unknown_id_frames_ = 0;      ///< grow-only, see Counters
  std::uint32_t ignored_frames_ = 0;         ///< grow-only, see Counters
  std::uint32_t steps_ = 0;                  ///< grow-only, see Counters
  std::uint32_t steps_without_sync_ = 0;     ///< grow-only, see Counters
  std::uint32_t encode_failures_ = 0;        ///< grow-only, see Counters
  std::uint32_t transmit_failures_ = 0;      ///< grow-only, see Counters
  // The accumulator mode.
  InputMonitor accum_monitor_{};             ///< PLANT_ACCUM in slot 0
  InputValidity accum_validity_[kInputCount] = {};  ///< slot 0 used
  Real accum_pressure_Pa_ = Real(0);         ///< freshest valid AccumPressure, Pa
  Real accum_soc_ = Real(0);                 ///< freshest valid AccumSoc
  Real brake_demand_Nm_ = Real(0);           ///< freshest valid BrakeTorqueDemand, N·m
  Real accum_command_ = Real(0);             ///< the rate-limited signed command
  EnergyMemory energy_memory_{};             ///< engine stop/start dwell
  std::uint32_t accum_good_run_ = 0;         ///< consecutive steps with PLANT_ACCUM valid
  std::uint8_t energy_counter_ = 0;          ///< ECU_ENERGY alive counter
  hhv::can::Frame energy_frame_{};           ///< ECU_ENERGY of the latest step
  EnergyDecision<Real> energy_decision_{};   ///< of the latest step
};

}  // namespace hhv::control
