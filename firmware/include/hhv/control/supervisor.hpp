// The controller's state machine: INIT → STANDBY ⇄ ACTIVE, any input fault → DEGRADED, and
// DEGRADED → STANDBY only after a run of steps in which every input is valid.
#pragma once
#include <cstdint>

#include "hhv/control/grow_only.hpp"
#include "hhv/control/signals.hpp"

namespace hhv::control {

/// The supervisor's memory between steps. Plain data.
struct SupervisorState {
  State state = State::init;        ///< current state
  std::uint32_t good_step_run = 0;  ///< consecutive steps in which every input was valid
  std::uint32_t degraded_entries = 0;  ///< grow-only: times DEGRADED was entered
  std::uint32_t recoveries = 0;        ///< grow-only: times DEGRADED was left for STANDBY
};

/// How this step's inputs look to the supervisor.
struct InputHealth {
  bool all_valid = false;  ///< every input received, fresh and without fault this step
  bool any_fault = false;  ///< some input fails some check (timeout included) this step
};

/// Summarises the validity of every input. Returns the health. Cost: kInputCount iterations.
constexpr InputHealth health_of(const InputValidity (&validity)[kInputCount]) noexcept {
  InputHealth h{true, false};
  for (std::uint8_t i = 0; i < kInputCount; ++i) {
    h.all_valid = h.all_valid && validity[i].valid;
    h.any_fault = h.any_fault || validity[i].faults != fault::kNone;
  }
  return h;
}

/// Phase 1 of a step, before the command is computed: the fault and recovery transitions.
///
///   from        | condition                                   | to
///   ------------+---------------------------------------------+----------
///   INIT        | any input fault (timeout since start incl.) | DEGRADED
///   INIT        | every input valid                           | STANDBY
///   INIT        | otherwise (inputs still arriving)           | INIT
///   STANDBY     | any input fault                             | DEGRADED
///   ACTIVE      | any input fault                             | DEGRADED
///   DEGRADED    | recovery_good_steps consecutive good steps  | STANDBY
///   DEGRADED    | otherwise                                   | DEGRADED
///
/// A good step is one in which every input is valid. STANDBY ⇄ ACTIVE is phase 2
/// (state_after_command). Returns the next state (also stored in `s`). Cost: O(1).
inline State supervise(SupervisorState& s, const InputHealth& health,
                       std::uint32_t recovery_good_steps) noexcept {
  const bool good = health.all_valid && !health.any_fault;
  s.good_step_run = good ? (s.good_step_run < 0xFFFFFFFFU ? s.good_step_run + 1U : s.good_step_run)
                         : 0U;
  switch (s.state) {
    case State::init:
      if (health.any_fault) {
        s.state = State::degraded;
        count_up(s.degraded_entries);
      } else if (good) {
        s.state = State::standby;
      }
      break;
    case State::standby:
    case State::active:
      if (health.any_fault || !health.all_valid) {
        s.state = State::degraded;
        count_up(s.degraded_entries);
      }
      break;
    case State::degraded:
      if (s.good_step_run >= recovery_good_steps) {
        s.state = State::standby;
        count_up(s.recoveries);
      }
      break;
  }
  return s.state;
}

/// Phase 2 of a step, once the command is shaped: in STANDBY or ACTIVE, ACTIVE while the
/// command is > 0 and STANDBY while it is 0; INIT and DEGRADED are kept. Returns the next state
/// (also stored in `s`). Cost: O(1).
template <typename Real>
State state_after_command(SupervisorState& s, Real motor_displacement_command) noexcept {
  if (s.state == State::standby || s.state == State::active) {
    s.state = motor_displacement_command > Real(0) ? State::active : State::standby;
  }
  return s.state;
}

}  // namespace hhv::control
