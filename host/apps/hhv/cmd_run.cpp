// `hhv run`: the plant and the controller in one process on one bus (in-process loopback by
// default, or a SocketCAN interface), in lockstep or real time; prints the summary or JSON.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "apps/hhv/commands.hpp"
#include "apps/hhv/loop_cli.hpp"
#include "sim/closed_loop.hpp"
#include "sim/results.hpp"
#include "sim/stop_signal.hpp"

namespace hhv::app {
namespace {

struct RunOptions {
  std::string cycle = "ECE15";
  std::string bus = "loopback";
  std::string mode = "lockstep";
  std::string controller = "optimal";
  std::string trace;
  std::string csv;
  bool json = false;
  bool accumulator = false;
  bool no_baseline = false;
  bool no_progress = false;
  double ecu_timeout_ms = 100.0;
  double ecu_silent_after_s = -1.0;
};

}  // namespace

Command add_run_command(CLI::App& app) {
  auto opt = std::make_shared<RunOptions>();
  CLI::App* sub = app.add_subcommand(
      "run", "Closed loop: plant and controller in one process on one CAN bus");
  sub->add_option("--cycle", opt->cycle,
                  "Built-in cycle name (ECE15) or an EPA schedule file (seconds<TAB>mph)")
      ->capture_default_str();
  sub->add_option("--bus", opt->bus,
                  "loopback (in-process bus) or a SocketCAN interface such as vcan0")
      ->capture_default_str();
  sub->add_option("--mode", opt->mode,
                  "lockstep: each step waits for the controller's command (deterministic, as fast "
                  "as possible); realtime: paced to the wall clock")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  sub->add_option("--controller", opt->controller,
                  "optimal (bounded search), thesis (Appendix C) or off (conventional vehicle)")
      ->check(CLI::IsMember({"optimal", "thesis", "off"}))
      ->capture_default_str();
  sub->add_option("--trace", opt->trace, "Write every frame on the bus to this candump log (.log)");
  sub->add_option("--csv", opt->csv, "Write one row per control step to this CSV file");
  sub->add_flag("--json", opt->json, "Print the result as one JSON object");
  sub->add_flag("--no-baseline", opt->no_baseline,
                "Skip the controller-off run that gives the baseline figures");
  sub->add_flag("--no-progress", opt->no_progress, "No progress line on the terminal");
  sub->add_flag("--accumulator", opt->accumulator,
                "Hydraulic accumulator and regenerative braking (docs/accumulator.md); off by default");
  sub->add_option("--ecu-timeout-ms", opt->ecu_timeout_ms,
                  "On a SocketCAN bus in lockstep: how long a step waits for the command")
      ->check(finite_between(0.0, 3.6e6))  // at most an hour
      ->capture_default_str();
  // Test hook: the in-process controller goes silent from this simulation time on.
  sub->add_option("--ecu-silent-after-s", opt->ecu_silent_after_s)->group("");
  return {sub, [opt]() {
            auto cycle = load_cycle_or_report(opt->cycle);
            if (!cycle) return 2;
            sim::LoopOptions options;
            options.mode = parse_mode(opt->mode);
            options.controller = parse_controller(opt->controller);
            options.trace_path = opt->trace;
            options.csv_path = opt->csv;
            options.run_baseline = !opt->no_baseline;
            options.progress = !opt->no_progress;
            options.plant.accumulator.enabled = opt->accumulator;
            options.ecu_timeout =
                std::chrono::microseconds(static_cast<std::int64_t>(opt->ecu_timeout_ms * 1000.0));
            if (opt->ecu_silent_after_s >= 0.0) options.ecu_silent_after_s = opt->ecu_silent_after_s;
            return report_failures([&]() {
              const sim::LoopResult result = opt->bus == "loopback"
                                                 ? sim::run_on_loopback(*cycle, options)
                                                 : sim::run_on_socketcan(*cycle, options, opt->bus);
              if (opt->json) {
                std::cout << sim::to_json(result).dump(2) << '\n';
              } else {
                std::cout << sim::to_text(result);
              }
              return result.interrupted ? interrupted_status(sim::StopSignal::signal_number()) : 0;
            });
          }};
}

}  // namespace hhv::app
