// The ECU's diagnostic trouble codes: one per input × check and one for DEGRADED, ISO 14229-1
// status bits, a counter-based debounce, freeze frames, kept in memory a soft reset leaves alone.
#pragma once
#include <cstdint>

#include "hhv/control/grow_only.hpp"
#include "hhv/control/signals.hpp"
#include "hhv/uds/protocol.hpp"

namespace hhv::uds {

/// DTC status bits (ISO 14229-1 D.2).
namespace status {
inline constexpr std::uint8_t kTestFailed = 0x01;
inline constexpr std::uint8_t kTestFailedThisOperationCycle = 0x02;
inline constexpr std::uint8_t kPendingDtc = 0x04;
inline constexpr std::uint8_t kConfirmedDtc = 0x08;
inline constexpr std::uint8_t kTestNotCompletedSinceLastClear = 0x10;
inline constexpr std::uint8_t kTestFailedSinceLastClear = 0x20;
inline constexpr std::uint8_t kTestNotCompletedThisOperationCycle = 0x40;
inline constexpr std::uint8_t kWarningIndicatorRequested = 0x80;  ///< not supported (always 0)
/// The bits this server supports (DTCStatusAvailabilityMask): all but warningIndicatorRequested.
inline constexpr std::uint8_t kAvailabilityMask = 0x7F;
/// The status after ClearDiagnosticInformation and of a memory never written.
inline constexpr std::uint8_t kCleared = kTestNotCompletedSinceLastClear | kTestNotCompletedThisOperationCycle;
}  // namespace status

/// The debounce (a fault detection counter per DTC, −128..127, as AUTOSAR Dem's counter-based
/// debounce): a failing step jumps a negative counter to 0 and adds kFailStep; a passing step
/// subtracts kPassStep. At +127 the test has failed, at −128 it has passed. So two failing
/// steps in a row (20 ms) report a fault, and a fault that fails every step it can be seen in
/// is never passed; sixteen passing steps (160 ms) after a failure report the pass.
inline constexpr std::int16_t kFailStep = 64;
inline constexpr std::int16_t kPassStep = 16;
inline constexpr std::int8_t kFailedThreshold = 127;
inline constexpr std::int8_t kPassedThreshold = -128;

/// The checks of an input, in ECU_STATUS's order (hhv::control::fault bits 0..4).
inline constexpr std::uint8_t kChecksPerInput = 5;
/// Number of DTCs: the six inputs × five checks, then DEGRADED.
inline constexpr std::uint8_t kDtcCount = control::kInputCount * kChecksPerInput + 1;
/// Index of the DEGRADED DTC.
inline constexpr std::uint8_t kDegradedDtc = kDtcCount - 1;

/// Failure type bytes (ISO 15031-6 / SAE J2012) of the five checks: missing message (timeout),
/// signal protection calculation incorrect (CRC), alive / sequence counter incorrect (counter),
/// invalid serial data received (DLC), signal invalid (range).
inline constexpr std::uint8_t kFailureType[kChecksPerInput] = {0x87, 0x83, 0x82, 0x81, 0x86};

/// The 3-byte DTC number of DTC `index`: for input i and check c, U3001 + i (0xF001 + i: a
/// manufacturer network code) with check c's failure type byte; DEGRADED is P1A00-00
/// (0x1A0000). Returns it. Cost: O(1).
constexpr std::uint32_t dtc_number(std::uint8_t index) noexcept {
  if (index >= kDegradedDtc) return 0x1A0000U;
  const std::uint32_t input = index / kChecksPerInput;
  return ((0xF001U + input) << 8) | kFailureType[index % kChecksPerInput];
}

/// The index of DTC `number`, or kDtcCount if the server has no such DTC. Cost: kDtcCount
/// comparisons.
constexpr std::uint8_t dtc_index(std::uint32_t number) noexcept {
  for (std::uint8_t i = 0; i < kDtcCount; ++i) {
    if (dtc_number(i) == number) return i;
  }
  return kDtcCount;
}

/// What a freeze frame keeps: the inputs, state and command of the step a DTC's test failed.
/// All float, so the float image and the double host store the same bytes.
struct FreezeFrame {
  std::uint32_t sync_step = 0;        ///< SyncStep of the latest PLANT_SYNC
  std::uint8_t state = 0;             ///< EcuState of the step
  std::uint8_t gear = 0;              ///< selected gear
  float wheel_speed_rad_s = 0;        ///< rear wheel speed
  float vehicle_speed_m_s = 0;        ///< vehicle speed
  float wheel_torque_demand_Nm = 0;   ///< demanded torque per driven wheel
  float engine_speed_rad_s = 0;       ///< engine speed
  float cvt_pressure_bar = 0;         ///< CVT working pressure
  float accum_soc = 0;                ///< accumulator state of charge (0 outside the mode)
  float motor_displacement_command = 0;  ///< α̂m sent in the step
};

/// Bytes of a freeze frame as DID 0xFD10 carries it: uint32, 2 × uint8, 7 × float32, big-endian.
inline constexpr std::uint8_t kFreezeFrameBytes = 4 + 1 + 1 + 7 * 4;

/// Writes `ff` at `out` (kFreezeFrameBytes). Returns the bytes written. Cost: O(34).
inline std::uint8_t encode_freeze_frame(const FreezeFrame& ff, std::uint8_t* out) noexcept {
  put_be32(out, ff.sync_step);
  out[4] = ff.state;
  out[5] = ff.gear;
  const float values[7] = {ff.wheel_speed_rad_s, ff.vehicle_speed_m_s, ff.wheel_torque_demand_Nm,
                           ff.engine_speed_rad_s, ff.cvt_pressure_bar, ff.accum_soc,
                           ff.motor_displacement_command};
  for (std::uint8_t i = 0; i < 7; ++i) put_be_float(out + 6 + 4 * i, values[i]);
  return kFreezeFrameBytes;
}

/// One DTC's memory.
struct DtcRecord {
  std::uint8_t status = status::kCleared;  ///< ISO 14229-1 status bits
  std::int8_t fault_detection_counter = 0; ///< the debounce, −128..127
  bool has_freeze_frame = false;           ///< a freeze frame is stored (since the last clear)
  FreezeFrame freeze_frame{};              ///< the inputs when the test first failed since the clear
  std::uint32_t failures = 0;              ///< grow-only: times the test failed (debounced)
};

/// A fixed word at both ends: memory that does not hold it (RAM after power-on) is cleared.
inline constexpr std::uint32_t kMemoryMagic = 0x44544331U;  // "DTC1"

/// The DTC memory: it lives outside the controller, so a soft reset (ECUReset) keeps it; on the
/// Cortex-M4F it is in the .noinit RAM section, which the start-up code does not zero. Plain
/// data, 1,380 bytes.
struct DtcMemory {
  std::uint32_t magic = kMemoryMagic;
  DtcRecord records[kDtcCount] = {};
  std::uint32_t operation_cycles = 0;  ///< grow-only: operation cycles begun (power-on, resets)
  std::uint32_t clears = 0;            ///< grow-only: ClearDiagnosticInformation requests served
  std::uint32_t magic_end = ~kMemoryMagic;
};

/// What the DTC tests see of one control step.
struct StepSample {
  std::uint8_t faults[control::kInputCount] = {};  ///< fault::k… bits of each input this step
  bool valid[control::kInputCount] = {};           ///< the input was valid (passed every check)
  std::uint8_t inputs_expected = control::kCoreInputCount;  ///< inputs from this one on: no test
  bool monitoring = false;  ///< enable condition: a valid PLANT_SYNC seen since reset
  control::State state = control::State::init;   ///< the step's state
  FreezeFrame snapshot{};                          ///< what a freeze frame would keep
};

/// Clears DTC `r` (ClearDiagnosticInformation): status kCleared, debounce 0, no freeze frame.
/// The failure count stays (grow-only). Returns nothing. Cost: O(1).
inline void clear_record(DtcRecord& r) noexcept {
  r.status = status::kCleared;
  r.fault_detection_counter = 0;
  r.has_freeze_frame = false;
  r.freeze_frame = FreezeFrame{};
}

/// Makes `m` usable: memory without the magic words at both ends (RAM after power-on) is
/// cleared, counters included. Returns true if it was already valid. Cost: O(kDtcCount).
inline bool adopt_or_clear(DtcMemory& m) noexcept {
  if (m.magic == kMemoryMagic && m.magic_end == ~kMemoryMagic) return true;
  m.magic = kMemoryMagic;
  for (DtcRecord& r : m.records) {
    clear_record(r);
    r.failures = 0;
  }
  m.operation_cycles = 0;
  m.clears = 0;
  m.magic_end = ~kMemoryMagic;
  return false;
}

/// The start of an operation cycle (power-on or an ECU reset): a DTC whose test completed in the cycle
/// just ended without failing loses pendingDTC; testFailedThisOperationCycle clears and
/// testNotCompletedThisOperationCycle sets; the debounce restarts at 0. testFailed stays until
/// the test passes again; confirmedDTC until a clear (no ageing). Returns nothing.
/// Cost: O(kDtcCount).
inline void start_operation_cycle(DtcMemory& m) noexcept {
  for (DtcRecord& r : m.records) {
    const bool completed = (r.status & status::kTestNotCompletedThisOperationCycle) == 0U;
    const bool failed = (r.status & status::kTestFailedThisOperationCycle) != 0U;
    if (completed && !failed) r.status = static_cast<std::uint8_t>(r.status & ~status::kPendingDtc);
    r.status = static_cast<std::uint8_t>((r.status & ~status::kTestFailedThisOperationCycle) |
                                         status::kTestNotCompletedThisOperationCycle);
    r.fault_detection_counter = 0;
  }
  control::count_up(m.operation_cycles);
}

/// One test result of DTC `r` this step (`failed`, else passed) through the debounce; on the
/// debounced failure the status bits set (and the freeze frame is kept if none is stored), on
/// the debounced pass testFailed clears. Returns nothing. Cost: O(1), a freeze-frame copy.
inline void report_result(DtcRecord& r, bool failed, const FreezeFrame& snapshot) noexcept {
  std::int16_t fdc = r.fault_detection_counter;
  if (failed) {
    if (fdc < 0) fdc = 0;
    fdc = static_cast<std::int16_t>(fdc + kFailStep);
    if (fdc > kFailedThreshold) fdc = kFailedThreshold;
  } else {
    fdc = static_cast<std::int16_t>(fdc - kPassStep);
    if (fdc < kPassedThreshold) fdc = kPassedThreshold;
  }
  r.fault_detection_counter = static_cast<std::int8_t>(fdc);
  constexpr std::uint8_t kNotCompleted =
      status::kTestNotCompletedSinceLastClear | status::kTestNotCompletedThisOperationCycle;
  if (fdc == kFailedThreshold) {
    if ((r.status & status::kTestFailed) == 0U) control::count_up(r.failures);
    if (!r.has_freeze_frame) {
      r.freeze_frame = snapshot;
      r.has_freeze_frame = true;
    }
    r.status = static_cast<std::uint8_t>(
        (r.status & ~kNotCompleted) | status::kTestFailed | status::kTestFailedThisOperationCycle |
        status::kPendingDtc | status::kConfirmedDtc | status::kTestFailedSinceLastClear);
  } else if (fdc == kPassedThreshold) {
    r.status = static_cast<std::uint8_t>(r.status & ~(kNotCompleted | status::kTestFailed));
  }
}

/// The tests of one control step: for each expected input and check, failed if the check's
/// fault bit is set, passed if the input was valid, no result otherwise (e.g. a CRC test while
/// the input is timed out); DEGRADED failed in DEGRADED, passed in STANDBY or ACTIVE. Nothing
/// while monitoring is off (no PLANT_SYNC yet: the plant is not there) or DTC setting is off
/// (ControlDTCSetting). Returns nothing. Cost: kDtcCount report_result() calls at most.
inline void record_step(DtcMemory& m, const StepSample& s, bool dtc_setting_on) noexcept {
  if (!dtc_setting_on || !s.monitoring) return;
  for (std::uint8_t i = 0; i < control::kInputCount && i < s.inputs_expected; ++i) {
    for (std::uint8_t c = 0; c < kChecksPerInput; ++c) {
      const bool failed = (s.faults[i] & (1U << c)) != 0U;
      if (failed || s.valid[i]) {
        report_result(m.records[i * kChecksPerInput + c], failed, s.snapshot);
      }
    }
  }
  if (s.state == control::State::degraded) {
    report_result(m.records[kDegradedDtc], true, s.snapshot);
  } else if (s.state == control::State::standby || s.state == control::State::active) {
    report_result(m.records[kDegradedDtc], false, s.snapshot);
  }
}

}  // namespace hhv::uds
