// The closed loop's plant side: the plant (PlantNode) and, in this process, the controller
// (ControllerNode) on a bus, run by run_nodes() under a pacer; its options and its result.
#pragma once
#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "can/bus.hpp"
#include "plant/plant.hpp"
#include "sim/baseline.hpp"
#include "sim/cycle.hpp"
#include "sim/ecu_node.hpp"
#include "sim/ecu_run.hpp"
#include "sim/frame_stats.hpp"
#include "sim/pacer.hpp"
#include "sim/paired_calibration.hpp"
#include "sim/realtime.hpp"

namespace hhv::sim {

/// Which controller runs on the ECU side.
enum class ControllerMode { optimal, thesis, off, map };

const char* to_string(ControllerMode mode);

/// Options of a run; the defaults are those of `hhv run` with no options.
struct LoopOptions {
  RunMode mode = RunMode::lockstep;
  ControllerMode controller = ControllerMode::optimal;
  plant::PlantCalibration plant{};  ///< expect_controller is set from `controller`
  /// Write every frame of the bus here as a candump log ("" = none).
  std::string trace_path;
  /// Write one row per control step here ("" = none).
  std::string csv_path;
  /// Lockstep on a real bus: how long the plant waits for the command echoing the current step
  /// before it goes on with its fallback. (On the in-process loopback bus every frame has arrived
  /// by the time send() returns, so nobody waits.)
  std::chrono::microseconds ecu_timeout{100000};
  /// Lockstep plant on a real bus: how long to wait for the ECU's first command at the start.
  std::chrono::microseconds wait_ecu{0};
  /// Also run the same plant and cycle with the controller off, for the baseline figures.
  bool run_baseline = true;
  /// Show progress on stderr when it is a terminal.
  bool progress = true;
  /// Changes to the in-process controller's calibration (`--calibration FILE`; empty: none).
  ControllerTuning tune_controller;
  /// Fault injection (`--mute-ecu-after-s`): from the control step at this simulation time on,
  /// nothing the in-process controller sends reaches the bus (can::MuteAfterBus); it still
  /// hears everything. Infinite: no fault.
  double mute_ecu_after_s = std::numeric_limits<double>::infinity();
};

/// Everything a run reports (results.hpp prints it).
struct LoopResult {
  std::string cycle;
  std::string bus;
  RunMode mode = RunMode::lockstep;
  ControllerMode controller = ControllerMode::optimal;
  plant::PlantSummary plant{};
  std::optional<plant::PlantSummary> baseline;  ///< controller off, same cycle and plant
  std::optional<plant::PlantSummary> baseline_stop_start;       ///< and idle stop/start
  std::optional<plant::PlantSummary> baseline_stop_start_dfco;  ///< and fuel cut-off
  FrameStats frames{};
  std::optional<EcuReport> ecu;    ///< when a controller ran in this process
  std::uint64_t cvt_active_steps = 0;  ///< plant steps whose actual α̂m was > 0
  double wall_s = 0.0;             ///< the closed-loop run's own wall time
  double realtime_factor = 0.0;    ///< simulated time / wall_s
  double cpu_s = 0.0;              ///< CPU time the closed-loop run took (one thread)
  double realtime_factor_cpu = 0.0;  ///< simulated time / cpu_s: the figure on a loaded machine
  double baseline_wall_s = 0.0;    ///< the three baseline runs together
  std::optional<JitterStats> jitter;  ///< real-time runs
  bool interrupted = false;        ///< stopped early by SIGINT/SIGTERM
  /// Real bus, lockstep: times the controller missed 3 steps in a row (then each step waits
  /// only 1 ms for it until it is heard again; a notice goes to stderr both ways; EcuWatch).
  std::uint64_t ecu_lost_episodes = 0;
  /// Real bus, lockstep: times a lost controller answered its step again.
  std::uint64_t ecu_recoveries = 0;
};

/// The buses of a run and how they deliver.
struct LoopBuses {
  can::Bus& plant;             ///< the plant's endpoint (traced with --trace)
  can::Bus* ecu = nullptr;     ///< the in-process controller's endpoint; nullptr: none here
  /// Every frame sent has arrived when send() returns (the in-process loopback bus).
  bool synchronous = false;
  /// Set to the simulation time at each step's start, e.g. the clock of a loopback hub;
  /// in lockstep the trace is then stamped with it. nullptr: wall-clock stamps.
  std::uint64_t* sim_clock_us = nullptr;
};

/// The closed loop alone (no baseline) on `buses`: a PlantNode, a ControllerNode when
/// buses.ecu is set and a controller is wanted, a StepRecorder, under the pacer of
/// options.mode. A stop signal ends it after the current step (a notice on stderr). Throws
/// can::BusError (trace file) or std::runtime_error (CSV file, plant calibration).
LoopResult run_closed_loop(const Cycle& cycle, const LoopOptions& options, const LoopBuses& buses);

/// Plant and controller in this process on an in-process loopback bus, then the baseline if
/// asked for. In lockstep the bus is stamped with simulation time: byte-identical traces.
LoopResult run_on_loopback(const Cycle& cycle, const LoopOptions& options);

/// Plant and controller in this process on two raw sockets of SocketCAN interface `iface`,
/// then the baseline if asked for. Throws can::BusError with one line when it cannot be used.
LoopResult run_on_socketcan(const Cycle& cycle, const LoopOptions& options,
                            const std::string& iface);

/// The plant alone on `bus` (the `hhv plant` side of the HIL set-up): the controller is another
/// process. In lockstep it waits up to options.ecu_timeout for each command.
LoopResult run_plant_node(const Cycle& cycle, const LoopOptions& options, can::Bus& bus);

}  // namespace hhv::sim
