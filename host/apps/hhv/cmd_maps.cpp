// `hhv maps`: generates the controller's calibration maps of α̂m (map mode) from the model and
// writes them as the firmware's generated header, or checks a committed one against them.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "apps/hhv/commands.hpp"
#include "sim/alpha_maps.hpp"

namespace hhv::app {
namespace {

/// The values of `hhv maps`' options.
struct MapsOptions {
  std::string output;  ///< --output: header path, "" = standard output
  std::string check;   ///< --check: compare this header with a fresh generation
  bool summary = false;  ///< --summary: one JSON line on stderr (breakpoints, bytes, misses)
};

}  // namespace

Command add_maps_command(CLI::App& app) {
  auto opt = std::make_shared<MapsOptions>();
  CLI::App* sub = app.add_subcommand(
      "maps", "Generate the controller's alpha_m calibration maps (--controller map) as a C++ "
              "header, or check a committed one");
  sub->add_option("--output", opt->output,
                  "Write the header here (firmware/include/hhv/control/generated/alpha_map.hpp); "
                  "default: standard output");
  sub->add_option("--check", opt->check,
                  "Exit 1 unless this header equals a fresh generation");
  sub->add_flag("--summary", opt->summary,
                "Print breakpoints, bytes and check-point misses as one JSON line on stderr");
  return {sub, [opt]() {
            const sim::AlphaMaps maps = sim::generate_alpha_maps();
            const std::string header = sim::alpha_map_header(maps);
            if (opt->summary) std::fprintf(stderr, "%s\n", sim::alpha_map_summary_json(maps).c_str());
            if (!opt->check.empty()) {
              std::ifstream in(opt->check, std::ios::binary);
              if (!in) {
                std::fprintf(stderr, "hhv: error: cannot read '%s'\n", opt->check.c_str());
                return 2;
              }
              std::ostringstream text;
              text << in.rdbuf();
              if (text.str() != header) {
                std::fprintf(stderr,
                             "hhv maps: %s differs from a fresh generation; regenerate it with "
                             "'hhv maps --output %s'\n",
                             opt->check.c_str(), opt->check.c_str());
                return 1;
              }
              return 0;
            }
            if (opt->output.empty()) {
              std::cout << header;
              return 0;
            }
            std::ofstream out(opt->output, std::ios::binary);
            out << header;
            if (!out) {
              std::fprintf(stderr, "hhv: error: cannot write '%s'\n", opt->output.c_str());
              return 1;
            }
            return 0;
          }};
}

}  // namespace hhv::app
