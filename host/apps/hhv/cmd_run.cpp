// `hhv run`: the plant and the controller in one process on one bus (in-process loopback by
// default, or a SocketCAN interface), in lockstep or real time; prints the summary or JSON.
#include <iostream>
#include <memory>
#include <string>

#include "apps/hhv/calibration_file.hpp"
#include "apps/hhv/commands.hpp"
#include "apps/hhv/loop_cli.hpp"
#include "apps/hhv/loop_options.hpp"
#include "sim/closed_loop.hpp"

namespace hhv::app {
namespace {

/// The values of `hhv run`'s options: those of the plant side, the bus, the controller.
struct RunOptions : PlantSideCli {
  std::string bus = "loopback";
  std::string controller = "optimal";
  double mute_ecu_after_s = -1.0;
  bool list_calibration = false;
};

}  // namespace

Command add_run_command(CLI::App& app) {
  auto opt = std::make_shared<RunOptions>();
  CLI::App* sub = app.add_subcommand(
      "run", "Closed loop: plant and controller in one process on one CAN bus");
  add_cycle_option(*sub, opt->cycle);
  sub->add_option("--bus", opt->bus,
                  "loopback (in-process bus) or a SocketCAN interface such as vcan0")
      ->capture_default_str();
  add_mode_option(*sub, opt->mode,
                  "lockstep: each step waits for the controller's command (deterministic, as fast "
                  "as possible); realtime: paced to the wall clock");
  sub->add_option("--controller", opt->controller,
                  "optimal (bounded search), thesis (Appendix C), map (the calibration maps of "
                  "`hhv maps`, <= 2 model evaluations a step) or off (conventional vehicle)")
      ->check(CLI::IsMember({"optimal", "thesis", "map", "off"}))
      ->capture_default_str();
  add_plant_side_outputs(*sub, *opt,
                         {"Write every frame on the bus to this candump log (.log)",
                          "Skip the three controller-off runs that give the baselines (conventional, stop/start, +DFCO)"});
  add_ecu_timeout_option(*sub, opt->ecu_timeout_ms,
                         "On a SocketCAN bus in lockstep: how long a step waits for the command");
  add_sender_conflict_option(*sub, opt->on_sender_conflict);
  add_realtime_options(*sub, *opt);
  sub->add_flag("--list-calibration", opt->list_calibration,
                "Print the names --calibration accepts (JSON: name, unit, min, max, what) and exit");
  sub->add_option("--mute-ecu-after-s", opt->mute_ecu_after_s,
                  "Fault injection: from this simulation time on nothing the in-process controller "
                  "sends reaches the bus (it still hears it); the plant falls back to alpha_m = 0")
      ->check(CLI::Range(0.0, 1e9));
  return {sub, [opt]() {
            if (opt->list_calibration) {
              std::cout << calibration_table_json() << '\n';
              return 0;
            }
            auto cycle = load_cycle_or_report(opt->cycle);
            if (!cycle) return 2;
            return report_failures([&]() {
              sim::LoopOptions options = loop_options_from(*opt, parse_controller(opt->controller));
              apply_realtime_options(*opt);
              if (opt->mute_ecu_after_s >= 0.0) options.mute_ecu_after_s = opt->mute_ecu_after_s;
              const sim::LoopResult result = opt->bus == "loopback"
                                                 ? sim::run_on_loopback(*cycle, options)
                                                 : sim::run_on_socketcan(*cycle, options, opt->bus);
              return print_loop_result(result, opt->json, "hhv run:", opt.get());
            });
          }};
}

}  // namespace hhv::app
