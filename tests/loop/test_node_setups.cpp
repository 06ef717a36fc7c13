// The runner's set-ups without SocketCAN: the SocketCAN paths (waits for PLANT_SYNC and for the
// command, lost-ECU detection, `hhv plant` + `hhv ecu`) driven over a thread-safe loopback hub.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <span>
#include <sstream>
#include <string>
#include <thread>

#include "can/loopback_bus.hpp"
#include "sim/closed_loop.hpp"
#include "sim/cycle.hpp"
#include "can/mute_after_bus.hpp"
#include "hhv/can/messages.hpp"

namespace {

namespace fs = std::filesystem;
using hhv::can::LoopbackHub;
using hhv::sim::LoopOptions;
using hhv::sim::LoopResult;

LoopOptions quiet() {
  LoopOptions o;
  o.progress = false;
  o.run_baseline = false;
  return o;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A 20 s cycle (2000 steps): a start, a short cruise, a stop.
hhv::sim::Cycle short_cycle() {
  const fs::path file = fs::temp_directory_path() / "hhv_node_setups_short.txt";
  std::ofstream out(file);
  out << "short test cycle\nseconds\tmph\n";
  const int mph[] = {0, 0, 2, 4, 6, 8, 10, 12, 14, 15, 15, 15, 15, 14, 12, 10, 8, 5, 2, 0, 0};
  for (int t = 0; t < 21; ++t) out << t << '\t' << mph[t] << '\n';
  out.close();
  return hhv::sim::load_epa_cycle(file.string(), hhv::sim::kExactMphToMs);
}

// `hhv run --bus vcan0`'s path (the controller waits for PLANT_SYNC, the plant for the command)
// on a bus that delivers at once: the same run as on loopback, frame for frame.
TEST(NodeSetups, OneProcessOnAWaitingBusEqualsTheLoopbackRun) {
  const auto cycle = hhv::sim::builtin_cycle("ECE15");
  const fs::path dir = fs::temp_directory_path() / "hhv_node_setups";
  fs::create_directories(dir);
  LoopOptions o = quiet();
  o.trace_path = (dir / "loopback.log").string();
  const LoopResult reference = hhv::sim::run_on_loopback(cycle, o);

  LoopbackHub hub(4096, LoopbackHub::Threading::shared);
  std::uint64_t sim_clock_us = 0;
  hub.set_clock([&sim_clock_us] { return sim_clock_us; });
  auto plant_end = hub.connect();
  auto ecu_end = hub.connect();
  o.trace_path = (dir / "waiting.log").string();
  const LoopResult r =
      hhv::sim::run_closed_loop(cycle, o, {*plant_end, ecu_end.get(), false, &sim_clock_us});
  EXPECT_EQ(r.plant.steps, reference.plant.steps);
  EXPECT_EQ(r.plant.command_timeouts, 0U);
  EXPECT_EQ(r.ecu_lost_episodes, 0U);
  EXPECT_EQ(r.plant.fuel_g, reference.plant.fuel_g);
  EXPECT_EQ(r.plant.distance_m, reference.plant.distance_m);
  EXPECT_TRUE(read_all(dir / "loopback.log") == read_all(dir / "waiting.log"));
  fs::remove_all(dir);
}

// Counts how a node hands its frames to the bus: one by one or in batches.
class CountingBus final : public hhv::can::Bus {
 public:
  explicit CountingBus(hhv::can::Bus& inner) : inner_(inner) {}
  bool send(const hhv::can::Frame& frame) override {
    ++single_sends;
    return inner_.send(frame);
  }
  std::size_t send_all(std::span<const hhv::can::Frame> frames,
                       std::span<bool> taken = {}) override {
    ++batches;
    batched_frames += frames.size();
    return inner_.send_all(frames, taken);
  }
  std::optional<hhv::can::ReceivedFrame> receive(std::chrono::microseconds timeout) override {
    return inner_.receive(timeout);
  }
  void shutdown() override { inner_.shutdown(); }
  hhv::can::BusCounters counters() const override { return inner_.counters(); }
  std::string interface_name() const override { return inner_.interface_name(); }

  std::uint64_t single_sends = 0;
  std::uint64_t batches = 0;
  std::uint64_t batched_frames = 0;

 private:
  hhv::can::Bus& inner_;
};

// On a real bus a receiver wakes per send call: the plant hands each step's sensor frames and
// PLANT_SYNC to the bus as one batch (one sendmmsg on SocketCAN), never frame by frame.
TEST(NodeSetups, ThePlantSendsEachStepsFramesAsOneBatch) {
  const auto cycle = short_cycle();
  LoopbackHub hub(4096, LoopbackHub::Threading::shared);
  std::uint64_t sim_clock_us = 0;
  hub.set_clock([&sim_clock_us] { return sim_clock_us; });
  auto plant_end = hub.connect();
  auto ecu_end = hub.connect();
  CountingBus plant_bus(*plant_end);
  const LoopResult r = hhv::sim::run_closed_loop(cycle, quiet(),
                                                 {plant_bus, ecu_end.get(), false, &sim_clock_us});
  ASSERT_GT(r.plant.steps, 1000U);
  EXPECT_EQ(plant_bus.single_sends, 0U);
  EXPECT_EQ(plant_bus.batches, r.plant.steps);
  EXPECT_EQ(plant_bus.batched_frames, 5U * r.plant.steps);  // 4 sensor frames + PLANT_SYNC
}

// A 4 s cycle (400 steps): a start to 9 mph.
hhv::sim::Cycle tiny_cycle() {
  const fs::path file = fs::temp_directory_path() / "hhv_node_setups_tiny.txt";
  std::ofstream out(file);
  out << "tiny test cycle\nseconds\tmph\n0\t0\n1\t3\n2\t6\n3\t9\n4\t9\n";
  out.close();
  return hhv::sim::load_epa_cycle(file.string(), hhv::sim::kExactMphToMs);
}

// A slow controller: from the PLANT_SYNC of step `silent_from` on it sends nothing for 5 steps,
// then each ECU_COMMAND leaves 5–20 ms late (the ECU's thread sleeps: its steps fall behind).
class SilentThenLateBus final : public hhv::can::Bus {
 public:
  SilentThenLateBus(hhv::can::Bus& inner, std::uint32_t silent_from)
      : inner_(inner), silent_from_(silent_from) {}
  bool send(const hhv::can::Frame& frame) override {
    if (heard_step_ < silent_from_) return inner_.send(frame);
    if (heard_step_ < silent_from_ + 5U) return true;  // lost on the way
    if (frame.id == hhv::can::ids::kEcuCommand) {
      late_ms_ = 5 + (late_ms_ + 7) % 16;  // 5..20 ms, a fixed sequence
      std::this_thread::sleep_for(std::chrono::milliseconds(late_ms_));
    }
    return inner_.send(frame);
  }
  std::optional<hhv::can::ReceivedFrame> receive(std::chrono::microseconds timeout) override {
    auto received = inner_.receive(timeout);
    if (received && !received->error_frame && received->frame.id == hhv::can::ids::kPlantSync) {
      hhv::can::PlantSync<double> sync{};
      if (hhv::can::decode(received->frame, sync) == hhv::can::Status::ok) {
        heard_step_ = sync.sync_step;
      }
    }
    return received;
  }
  void shutdown() override { inner_.shutdown(); }
  hhv::can::BusCounters counters() const override { return inner_.counters(); }
  std::string interface_name() const override { return inner_.interface_name(); }

 private:
  hhv::can::Bus& inner_;
  std::uint32_t silent_from_;
  std::uint32_t heard_step_ = 0;
  int late_ms_ = 0;
};

struct PairResult {
  LoopResult plant;
  hhv::sim::EcuNodeResult ecu;
};

// `hhv plant` and `hhv ecu` in two threads on one hub; the ECU's endpoint muted from
// `silent_from_step` on (never, by default).
PairResult run_pair(const hhv::sim::Cycle& cycle, std::chrono::milliseconds ecu_timeout,
                    std::uint32_t silent_from_step = 0xFFFFFFFFU) {
  LoopbackHub hub(4096, LoopbackHub::Threading::shared);
  auto plant_end = hub.connect();
  auto ecu_end = hub.connect();
  hhv::can::MuteAfterBus ecu_bus(*ecu_end, silent_from_step);
  PairResult out;
  hhv::sim::EcuNodeOptions ecu_options;
  ecu_options.idle_timeout_s = 10.0;
  std::thread ecu([&] { out.ecu = hhv::sim::run_ecu_node(ecu_options, ecu_bus); });
  LoopOptions o = quiet();
  o.ecu_timeout = ecu_timeout;
  o.wait_ecu = std::chrono::seconds(5);
  out.plant = hhv::sim::run_plant_node(cycle, o, *plant_end);
  ecu.join();
  return out;
}

TEST(NodeSetups, PlantAndEcuAloneRunTheCycleTogether) {
  const auto cycle = short_cycle();
  const PairResult r = run_pair(cycle, std::chrono::milliseconds(2000));
  EXPECT_EQ(r.plant.plant.steps, 2000U);
  EXPECT_EQ(r.plant.plant.command_timeouts, 0U);
  EXPECT_EQ(r.plant.plant.commands_accepted, 2000U);
  EXPECT_EQ(r.plant.ecu_lost_episodes, 0U);
  EXPECT_TRUE(r.ecu.saw_plant);
  EXPECT_TRUE(r.ecu.end_of_cycle);
  EXPECT_FALSE(r.ecu.idle_timeout);
  EXPECT_EQ(r.ecu.last_sync_step, 1999U);
  EXPECT_EQ(r.ecu.report.steps, 2000U);
  const LoopResult loopback = hhv::sim::run_on_loopback(cycle, quiet());
  EXPECT_NEAR(r.plant.plant.fuel_g, loopback.plant.fuel_g, 1e-6 * loopback.plant.fuel_g);
}

TEST(NodeSetups, APlantAloneDetectsALostControllerAndFinishes) {
  const auto cycle = short_cycle();
  // Muted from step 500 (5 s): after 3 missed steps of 20 ms the plant waits 1 ms a step.
  const auto start = std::chrono::steady_clock::now();
  const PairResult r = run_pair(cycle, std::chrono::milliseconds(20), 500);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.plant.plant.steps, 2000U);
  EXPECT_EQ(r.plant.ecu_lost_episodes, 1U);
  EXPECT_EQ(r.plant.plant.command_timeouts, 1U);
  EXPECT_GE(r.plant.plant.command_timeout_steps, 1500U - 4U);
  EXPECT_LE(r.plant.plant.command_timeout_steps, 1500U);
  EXPECT_EQ(r.plant.plant.commands_accepted, 500U);
  EXPECT_LT(wall_s, 1500 * 0.020);  // not steps × ecu_timeout
  EXPECT_TRUE(r.ecu.end_of_cycle);  // it still hears the plant to the end
}

// A controller that comes back late after a silence is picked up again: its late answers show it
// is alive, the plant waits the full ecu_timeout (50 ms > 20 ms) again, and it catches up.
TEST(NodeSetups, APlantReadoptsAControllerThatComesBackLate) {
  const auto cycle = tiny_cycle();
  LoopbackHub hub(4096, LoopbackHub::Threading::shared);
  auto plant_end = hub.connect();
  auto ecu_end = hub.connect();
  SilentThenLateBus ecu_bus(*ecu_end, 100);
  hhv::sim::EcuNodeResult ecu_result;
  hhv::sim::EcuNodeOptions ecu_options;
  ecu_options.idle_timeout_s = 10.0;
  std::thread ecu([&] { ecu_result = hhv::sim::run_ecu_node(ecu_options, ecu_bus); });
  LoopOptions o = quiet();
  o.ecu_timeout = std::chrono::milliseconds(50);
  o.wait_ecu = std::chrono::seconds(5);
  const LoopResult r = hhv::sim::run_plant_node(cycle, o, *plant_end);
  ecu.join();
  EXPECT_EQ(r.plant.steps, 400U);
  EXPECT_EQ(r.ecu_lost_episodes, 1U);
  EXPECT_EQ(r.ecu_recoveries, 1U);
  EXPECT_EQ(r.plant.command_timeouts, 1U);
  EXPECT_GT(r.plant.commands_late, 0U);
  // Picked up within 30 steps of the silence's end: the other 265 steps answered.
  EXPECT_GE(r.plant.commands_accepted, 400U - 5U - 30U);
  EXPECT_LE(r.plant.command_timeout_steps, 30U);
  EXPECT_TRUE(ecu_result.end_of_cycle);
}

}  // namespace
