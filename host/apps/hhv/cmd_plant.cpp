// `hhv plant`: the plant alone on a SocketCAN interface — one side of the HIL set-up; the
// controller is `hhv ecu` (or an MCU) on the same bus. Prints the run's summary or JSON.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "apps/hhv/commands.hpp"
#include "apps/hhv/loop_cli.hpp"
#include "can/socketcan_bus.hpp"
#include "sim/closed_loop.hpp"
#include "sim/results.hpp"
#include "sim/stop_signal.hpp"

namespace hhv::app {
namespace {

struct PlantOptions {
  std::string bus;
  std::string cycle = "ECE15";
  std::string mode = "lockstep";
  std::string trace;
  std::string csv;
  bool json = false;
  bool accumulator = false;
  bool no_baseline = false;
  bool no_progress = false;
  double ecu_timeout_ms = 100.0;
  double wait_ecu_s = 5.0;
};

}  // namespace

Command add_plant_command(CLI::App& app) {
  auto opt = std::make_shared<PlantOptions>();
  CLI::App* sub = app.add_subcommand(
      "plant", "HIL: the plant simulator alone on a SocketCAN bus (run `hhv ecu` on the same bus)");
  sub->add_option("--bus", opt->bus, "SocketCAN interface, e.g. vcan0")->required();
  sub->add_option("--cycle", opt->cycle,
                  "Built-in cycle name (ECE15) or an EPA schedule file (seconds<TAB>mph)")
      ->capture_default_str();
  sub->add_option("--mode", opt->mode, "lockstep or realtime")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  sub->add_option("--ecu-timeout-ms", opt->ecu_timeout_ms,
                  "Lockstep: how long each step waits for the ECU's command before falling back "
                  "to alpha_m = 0 (counted)")
      ->check(finite_between(0.0, 3.6e6))  // at most an hour
      ->capture_default_str();
  sub->add_option("--wait-ecu-s", opt->wait_ecu_s,
                  "Lockstep: how long the first step waits for the ECU to appear (0 = no wait)")
      ->check(finite_between(0.0, 86400.0, true))  // at most a day
      ->capture_default_str();
  sub->add_option("--trace", opt->trace, "Write every frame sent and received to a candump log");
  sub->add_option("--csv", opt->csv, "Write one row per control step to this CSV file");
  sub->add_flag("--json", opt->json, "Print the result as one JSON object");
  sub->add_flag("--no-baseline", opt->no_baseline, "Skip the controller-off baseline run");
  sub->add_flag("--no-progress", opt->no_progress, "No progress line on the terminal");
  sub->add_flag("--accumulator", opt->accumulator,
                "Hydraulic accumulator and regenerative braking (docs/accumulator.md); off by default");
  return {sub, [opt]() {
            if (opt->bus == "loopback") {
              std::fprintf(stderr,
                           "hhv: error: hhv plant needs a SocketCAN interface (--bus vcan0); the "
                           "in-process loopback bus has no other process on it: use 'hhv run'\n");
              return 2;
            }
            auto cycle = load_cycle_or_report(opt->cycle);
            if (!cycle) return 2;
            sim::LoopOptions options;
            options.mode = parse_mode(opt->mode);
            options.controller = sim::ControllerMode::optimal;  // a controller is expected
            options.trace_path = opt->trace;
            options.csv_path = opt->csv;
            options.run_baseline = !opt->no_baseline;
            options.progress = !opt->no_progress;
            options.plant.accumulator.enabled = opt->accumulator;
            options.ecu_timeout =
                std::chrono::microseconds(static_cast<std::int64_t>(opt->ecu_timeout_ms * 1000.0));
            options.wait_ecu =
                std::chrono::microseconds(static_cast<std::int64_t>(opt->wait_ecu_s * 1e6));
            return report_failures([&]() {
              can::SocketCanBus bus(opt->bus);
              sim::LoopResult result = sim::run_plant_node(*cycle, options, bus);
              if (opt->json) {
                std::cout << sim::to_json(result).dump(2) << '\n';
              } else {
                std::string text = sim::to_text(result);
                const std::string from = "hhv run:";
                if (text.rfind(from, 0) == 0) text.replace(0, from.size(), "hhv plant:");
                std::cout << text;
              }
              if (result.plant.command_timeouts > 0) {
                std::fprintf(stderr,
                             "hhv plant: the controller did not answer in %llu step(s) (%llu "
                             "fallback episode(s) to alpha_m = 0)\n",
                             static_cast<unsigned long long>(result.plant.command_timeout_steps),
                             static_cast<unsigned long long>(result.plant.command_timeouts));
              }
              return result.interrupted ? interrupted_status(sim::StopSignal::signal_number()) : 0;
            });
          }};
}

}  // namespace hhv::app
