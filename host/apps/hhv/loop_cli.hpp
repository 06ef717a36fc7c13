// What `hhv run`, `hhv plant` and `hhv ecu` share on the command line: the names of modes and
// controllers, loading the cycle, and turning exceptions into one error line.
#pragma once
#include <cmath>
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
  if (name == "map") return sim::ControllerMode::map;
  return sim::ControllerMode::optimal;
}

/// A CLI11 check: the value is a finite number with lo < value <= hi (lo <= value if
/// `lo_inclusive`). CLI::PositiveNumber and CLI::Range let NaN through, and an infinity or a huge
/// value then overflowed the conversion to microseconds (undefined behaviour).
inline CLI::Validator finite_between(double lo, double hi, bool lo_inclusive = false) {
  const std::string bounds = (lo_inclusive ? "[" : "(") + CLI::detail::to_string(lo) + ", " +
                             CLI::detail::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, lo_inclusive, bounds](std::string& text) -> std::string {
        double v = 0.0;
        const bool number = CLI::detail::lexical_cast(text, v);
        const bool above_lo = lo_inclusive ? v >= lo : v > lo;
        if (!number || !std::isfinite(v) || !above_lo || !(v <= hi)) {
          return "value " + text + " is not a finite number in " + bounds;
        }
        return std::string{};
      },
      "FINITE in " + bounds);
}

/// The cycle by built-in name or file (exact mph → m/s, as the dynamic plant uses), or nullopt
/// after printing the loader's one-line error.
inline std::optional<sim::Cycle> load_cycle_or_report(const std::string& name_or_path) {
  try {
    sim::Cycle cycle = sim::resolve_cycle(name_or_path, sim::kExactMphToMs);
    // The plant steps every 10 ms: a cycle of 1e9 s ran (uninterruptibly, in the baseline) for
    // days, and 1e308 s overflowed the step count (undefined behaviour). Cap: 1e6 s (11.6 days).
    constexpr double kMaxDuration_s = 1e6;
    if (!(cycle.duration_s() <= kMaxDuration_s)) {
      std::fprintf(stderr,
                   "hhv: error: %s: the cycle lasts %g s; the dynamic plant simulates at most "
                   "%g s (check the time column)\n",
                   name_or_path.c_str(), cycle.duration_s(), kMaxDuration_s);
      return std::nullopt;
    }
    return cycle;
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
