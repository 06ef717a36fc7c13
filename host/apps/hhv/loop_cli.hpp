// What `hhv run`, `hhv plant` and `hhv ecu` share on the command line: the names of modes and
// controllers, loading the cycle, and turning exceptions into one error line.
#pragma once
#include <cstdio>
#include <exception>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "can/bus.hpp"
#include "sim/closed_loop.hpp"
#include "sim/cycle.hpp"

namespace hhv::app {

inline sim::RunMode parse_mode(const std::string& name) {
  return name == "realtime" ? sim::RunMode::realtime : sim::RunMode::lockstep;
}

inline sim::ControllerMode parse_controller(const std::string& name) {
  if (name == "thesis") return sim::ControllerMode::thesis;
  if (name == "off") return sim::ControllerMode::off;
  return sim::ControllerMode::optimal;
}

/// The cycle by built-in name or file (exact mph → m/s, as the dynamic plant uses), or nullopt
/// after printing the loader's one-line error.
inline std::optional<sim::Cycle> load_cycle_or_report(const std::string& name_or_path) {
  try {
    return sim::resolve_cycle(name_or_path, sim::kExactMphToMs);
  } catch (const sim::CycleError& e) {
    std::fprintf(stderr, "hhv: error: %s\n", e.what());
    return std::nullopt;
  }
}

/// Runs `body`; a bus, file or argument failure becomes "hhv: error: …" and exit status 1
/// (bus, files) or 2 (a bad value).
inline int report_failures(const std::function<int()>& body) {
  try {
    return body();
  } catch (const can::BusError& e) {
    std::fprintf(stderr, "hhv: error: %s\n", e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "hhv: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hhv: error: %s\n", e.what());
    return 1;
  }
}

/// Exit status of a run stopped by a signal: 128 + its number, by shell convention.
inline int interrupted_status(int signal_number) { return 128 + (signal_number > 0 ? signal_number : 2); }

}  // namespace hhv::app
