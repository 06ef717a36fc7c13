// The controller core's data: its inputs (freshest valid value of every bus signal, with per-input
// validity), its outputs (α̂m command, state, fault flags, inactive reason, predictions), no CAN types.
#pragma once
#include <cstdint>

namespace hhv::control {

/// Controller state. The values are those of the DBC's EcuState VAL_ table (ECU_STATUS.EcuState):
/// INIT after reset, STANDBY while not commanding, ACTIVE while commanding, DEGRADED on an input
/// fault. controller.hpp checks at compile time that they equal hhv::can::EcuState.
enum class State : std::uint8_t {
  init = 0,
  standby = 1,
  active = 2,
  degraded = 3,
};

/// Name of a state as in the DBC. Returns a static string, "?" if undefined. Cost: one switch.
constexpr const char* to_string(State state) noexcept {
  switch (state) {
    case State::init: return "INIT";
    case State::standby: return "STANDBY";
    case State::active: return "ACTIVE";
    case State::degraded: return "DEGRADED";
  }
  return "?";
}

/// Why the hybrid path is not used this step (none while it is). The values are those of the
/// DBC's InactiveReason VAL_ table (ECU_STATUS.InactiveReason); controller.hpp checks they match.
enum class InactiveReason : std::uint8_t {
  none = 0,          ///< the CVT is engaged (the target α̂m > 0)
  init = 1,          ///< not every input has been received yet (state INIT)
  not_moving = 2,    ///< wheel speed at or below the activation threshold
  decelerating = 3,  ///< wheel torque demand at or below the activation threshold (braking, coasting)
  no_gain = 4,       ///< the predicted efficiency gain of the CVT does not beat the hysteresis
  constraint = 5,    ///< no feasible α̂m > 0 (g1–g3), neutral gear, or a non-finite optimum
  degraded = 6,      ///< an input is lost or invalid (state DEGRADED): the command ramps to 0
};

/// Name of an inactive reason as in the DBC. Returns a static string, "?" if undefined.
/// Cost: one switch.
constexpr const char* to_string(InactiveReason reason) noexcept {
  switch (reason) {
    case InactiveReason::none: return "NONE";
    case InactiveReason::init: return "INIT";
    case InactiveReason::not_moving: return "NOT_MOVING";
    case InactiveReason::decelerating: return "DECELERATING";
    case InactiveReason::no_gain: return "NO_GAIN";
    case InactiveReason::constraint: return "CONSTRAINT";
    case InactiveReason::degraded: return "DEGRADED";
  }
  return "?";
}

/// The supervised input messages, in the order of ECU_STATUS's fault flags.
enum class InputId : std::uint8_t {
  sync = 0,    ///< PLANT_SYNC
  wheel = 1,   ///< PLANT_WHEEL
  demand = 2,  ///< PLANT_DEMAND
  engine = 3,  ///< PLANT_ENGINE
  cvt = 4,     ///< PLANT_CVT
};

/// Number of supervised inputs.
inline constexpr std::uint8_t kInputCount = 5;

/// Index of an input in per-input arrays. Returns 0..kInputCount-1. Cost: O(1).
constexpr std::uint8_t index_of(InputId id) noexcept { return static_cast<std::uint8_t>(id); }

/// Name of an input as the DBC spells its message. Returns a static string. Cost: one switch.
constexpr const char* to_string(InputId id) noexcept {
  switch (id) {
    case InputId::sync: return "PLANT_SYNC";
    case InputId::wheel: return "PLANT_WHEEL";
    case InputId::demand: return "PLANT_DEMAND";
    case InputId::engine: return "PLANT_ENGINE";
    case InputId::cvt: return "PLANT_CVT";
  }
  return "?";
}

/// The checks of one input, as bits of a fault mask; the five checks of ECU_STATUS's flags
/// (FltXxxTimeout, FltXxxCrc, FltXxxCounter, FltXxxDlc, FltXxxRange), in that order.
namespace fault {
inline constexpr std::uint8_t kNone = 0x00;
inline constexpr std::uint8_t kTimeout = 0x01;  ///< no valid frame within the input's timeout
inline constexpr std::uint8_t kCrc = 0x02;      ///< E2E CRC mismatch
inline constexpr std::uint8_t kCounter = 0x04;  ///< alive counter repeated or skipped
inline constexpr std::uint8_t kDlc = 0x08;      ///< DLC is not 8
inline constexpr std::uint8_t kRange = 0x10;    ///< a value outside its range, NaN or infinite
inline constexpr std::uint8_t kAll = 0x1F;      ///< every check
}  // namespace fault

/// Fault masks of every input for one step (bits of hhv::control::fault). Plain data.
struct InputFaults {
  std::uint8_t mask[kInputCount] = {};  ///< indexed by index_of(InputId)

  /// True if input `id` fails check `bit` (one of fault::k…). Cost: O(1).
  constexpr bool has(InputId id, std::uint8_t bit) const noexcept {
    return (mask[index_of(id)] & bit) != 0U;
  }
  /// True if any input fails any check. Cost: kInputCount reads.
  constexpr bool any() const noexcept {
    for (std::uint8_t i = 0; i < kInputCount; ++i) {
      if (mask[i] != 0U) {
        return true;
      }
    }
    return false;
  }
};

/// What the monitor says of one input at this step.
struct InputValidity {
  bool received = false;      ///< a valid frame arrived at least once since reset
  bool valid = false;         ///< received, fresh (age within its timeout) and no fault this step
  std::uint64_t age_us = 0;   ///< time since the last valid frame (or since start if none)
  std::uint8_t faults = 0;    ///< fault::k… bits seen since the previous step, timeout included
};

/// The pure core's inputs: the freshest valid value of every signal the controller uses, in SI
/// units (converted from the DBC's), and the validity of each input message.
template <typename Real>
struct Inputs {
  // PLANT_SYNC
  std::uint32_t sync_step = 0;             ///< SyncStep of the latest valid PLANT_SYNC
  // PLANT_WHEEL
  Real wheel_speed_rad_s = Real(0);        ///< rear (driven) wheel speed ωw
  Real vehicle_speed_m_s = Real(0);        ///< vehicle speed vx
  // PLANT_DEMAND
  Real wheel_torque_demand_Nm = Real(0);   ///< demanded torque per driven wheel Tw (Eq. 2.7)
  Real vehicle_accel_demand_m_s2 = Real(0);  ///< demanded acceleration v̇x
  // PLANT_ENGINE
  std::uint8_t gear = 0;                   ///< selected gear 1..5, 0 = neutral (Table 3-7)
  Real engine_speed_rad_s = Real(0);       ///< engine speed ωe
  Real engine_torque_Nm = Real(0);         ///< engine brake torque Te
  Real fuel_rate_g_s = Real(0);            ///< engine fuel mass flow
  // PLANT_CVT
  Real motor_displacement_measured = Real(0);  ///< measured α̂m
  Real pump_displacement_measured = Real(0);   ///< measured α̂p
  Real cvt_pressure_Pa = Real(0);              ///< CVT working pressure P
  /// Validity of each input message, indexed by index_of(InputId).
  InputValidity validity[kInputCount] = {};
};

/// The pure core's outputs for one step; the controller encodes them 1:1 into ECU_COMMAND and
/// ECU_STATUS.
template <typename Real>
struct Outputs {
  Real motor_displacement_command = Real(0);  ///< α̂m sent to the plant, finite, in [0, 1]
  bool command_valid = false;                 ///< false only in INIT (CmdValid = 0)
  State state = State::init;                  ///< ECU_STATUS.EcuState
  InactiveReason inactive_reason = InactiveReason::init;  ///< ECU_STATUS.InactiveReason
  InputFaults faults{};                       ///< ECU_STATUS.Flt… flags of this step
  Real optimum_motor_displacement = Real(0);  ///< the optimiser's α̂m* (0 when it did not run)
  Real target_motor_displacement = Real(0);   ///< after gating and hysteresis, before rate limit
  bool prediction_valid = false;              ///< the two predictions below were computed
  Real predicted_overall_efficiency = Real(0);       ///< Η at the commanded α̂m (Eq. 2.54), 0..1
  Real predicted_conventional_efficiency = Real(0);  ///< Η at α̂m = 0 (Eq. 2.54), 0..1
  Real predicted_gain = Real(0);   ///< Η(α̂m*) − Η(0) (Η(0) taken as 0 when α̂m = 0 is infeasible)
  std::uint32_t sync_step_echo = 0;           ///< SyncStep this output answers
  std::uint32_t good_step_run = 0;            ///< consecutive steps with every input valid
  int model_evaluations = 0;                  ///< objective evaluations spent in this step
};

}  // namespace hhv::control
