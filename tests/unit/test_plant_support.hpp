// Helpers shared by the plant's unit tests: the EPA cycles from HHV_SHARED_DIR and a loop that
// runs a Plant with a scripted ECU (none, a constant α̂m, or any callback) on an in-memory bus.
#pragma once
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "hhv/can/messages.hpp"
#include "plant/plant.hpp"
#include "sim/cycle.hpp"

namespace hhv::plant::testing {

/// $HHV_SHARED_DIR, else the compile definition, else "".
inline std::string shared_dir() {
  if (const char* env = std::getenv("HHV_SHARED_DIR"); env != nullptr && *env != '\0') return env;
#ifdef HHV_SHARED_DIR
  return HHV_SHARED_DIR;
#else
  return "";
#endif
}

/// The EPA cycle file `file` (e.g. "nycccol.txt") from shared_dir()/cycles, if present.
inline std::optional<hhv::sim::Cycle> epa_cycle(const std::string& file) {
  const std::filesystem::path p = std::filesystem::path(shared_dir()) / "cycles" / file;
  if (!std::filesystem::exists(p)) return std::nullopt;
  return hhv::sim::load_epa_cycle(p.string(), hhv::sim::kExactMphToMs);
}

/// An ECU_COMMAND frame with the given fields.
inline hhv::can::Frame command_frame(double alpha, std::uint16_t echo, std::uint8_t counter,
                                     bool valid = true) {
  hhv::can::EcuCommand<double> c;
  c.cmd_valid = valid;
  c.cmd_motor_displacement = alpha;
  c.cmd_step_echo = echo;
  c.alive_counter = counter;
  hhv::can::Frame f{};
  EXPECT_EQ(hhv::can::encode(c, f), hhv::can::Status::ok);
  return f;
}

/// Scripted ECU: given the step and the plant's frames of that step, returns the α̂m to command,
/// or nothing to stay silent.
using ScriptedEcu =
    std::function<std::optional<double>(std::uint64_t step, const std::vector<hhv::can::Frame>&)>;

/// Runs the plant to the end of its cycle; each step: emit, the ECU answers (echoing the step),
/// advance. `on_step` sees every record. Returns the number of steps run.
inline std::uint64_t run(Plant& plant, const ScriptedEcu& ecu,
                         const std::function<void(const StepRecord&)>& on_step = {}) {
  std::vector<hhv::can::Frame> frames;
  frames.reserve(8);
  std::uint8_t counter = 0;
  std::uint64_t steps = 0;
  while (!plant.finished()) {
    frames.clear();
    plant.emit_frames(frames);
    if (ecu) {
      if (const auto alpha = ecu(plant.step_index(), frames)) {
        plant.on_frame(command_frame(*alpha, static_cast<std::uint16_t>(plant.step_index() & 0xFFFF),
                                     counter),
                       plant.now_us());
        counter = hhv::can::e2e::next_counter(counter);
      }
    }
    plant.advance();
    if (on_step) on_step(plant.last_record());
    ++steps;
  }
  return steps;
}

/// An ECU that always commands `alpha`.
inline ScriptedEcu constant_ecu(double alpha) {
  return [alpha](std::uint64_t, const std::vector<hhv::can::Frame>&) {
    return std::optional<double>(alpha);
  };
}

/// A cycle from (time, speed) pairs.
inline hhv::sim::Cycle make_cycle(const std::string& name, std::vector<double> t,
                                  std::vector<double> v) {
  hhv::sim::Cycle c;
  c.name = name;
  c.time_s = std::move(t);
  c.speed_m_s = std::move(v);
  return c;
}

/// The controller-off calibration (no controller expected on the bus).
inline PlantCalibration no_controller_calibration() {
  PlantCalibration cal;
  cal.expect_controller = false;
  return cal;
}

}  // namespace hhv::plant::testing
