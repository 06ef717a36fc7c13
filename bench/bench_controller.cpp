// Benchmarks of the drivetrain controller on the host: one lockstep step (5 frames in, step,
// 2 frames out) with the CVT engaged, gated off, and with the thesis algorithm; float and double.
#include <benchmark/benchmark.h>

#include <cstdint>

#include "hhv/can/messages.hpp"
#include "hhv/control/controller.hpp"
#include "hhv/model/model.hpp"

namespace {

namespace can = hhv::can;
namespace ctl = hhv::control;

/// Encodes one lockstep step of plant frames at a fixed operating point.
template <typename Real>
struct Frames {
  can::Frame f[5]{};
  std::uint8_t counter = 0;
  double wheel_speed_rad_s, torque_Nm;
  int gear;

  void make(std::uint32_t step) {
    can::PlantWheel<Real> w{};
    w.rear_wheel_speed_rad_s = static_cast<Real>(wheel_speed_rad_s);
    w.vehicle_speed_m_s = static_cast<Real>(wheel_speed_rad_s * 0.305);
    w.alive_counter = counter;
    can::PlantDemand<Real> d{};
    d.wheel_torque_demand_nm = static_cast<Real>(torque_Nm);
    d.alive_counter = counter;
    can::PlantEngine<Real> e{};
    e.engine_gear = static_cast<std::uint8_t>(gear);
    e.engine_speed_rpm = Real(2000);
    e.alive_counter = counter;
    can::PlantCvt<Real> c{};
    c.cvt_pressure_bar = Real(206.8);
    c.alive_counter = counter;
    can::PlantSync<Real> s{};
    s.sync_phase = can::SyncPhase::running;
    s.sync_step = step;
    s.alive_counter = counter;
    static_cast<void>(can::encode(w, f[0]));
    static_cast<void>(can::encode(d, f[1]));
    static_cast<void>(can::encode(e, f[2]));
    static_cast<void>(can::encode(c, f[3]));
    static_cast<void>(can::encode(s, f[4]));
    counter = can::e2e::next_counter(counter);
  }
};

bool sink(void* user, const can::Frame& f) {
  *static_cast<std::uint32_t*>(user) += f.data[0];
  return true;
}

template <typename Real>
void lockstep(benchmark::State& state, double v, double a, ctl::Algorithm algorithm) {
  const hhv::model::Calibration<double> model{};
  ctl::ControllerCalibration<Real> cal{};
  cal.algorithm = algorithm;
  std::uint32_t checksum = 0;
  ctl::Controller<Real> c(cal, ctl::PlatformHooks{&checksum, &sink});
  Frames<Real> frames{{}, 0, hhv::model::wheel_speed_rad_s(model, v),
                      hhv::model::wheel_torque_Nm(model, v, a), hhv::model::gear_for_speed(model, v)};
  // 16 steps of frames, encoded beforehand: the alive counters cycle with period 16.
  can::Frame script[16][5];
  for (std::uint32_t k = 0; k < 16; ++k) {
    frames.make(k);
    for (int i = 0; i < 5; ++i) script[k][i] = frames.f[i];
  }
  std::uint32_t step = 0;
  long evaluations = 0;
  for (auto _ : state) {
    const std::uint64_t now = std::uint64_t{step} * 10000U;
    for (const can::Frame& f : script[step % 16U]) c.on_frame(f, now);
    c.step(now);
    evaluations += c.outputs().model_evaluations;
    ++step;
  }
  benchmark::DoNotOptimize(checksum);
  state.counters["evaluations_per_step"] =
      benchmark::Counter(static_cast<double>(evaluations) / static_cast<double>(step));
  state.SetLabel(ctl::to_string(c.outputs().state));
}

// 10 m/s, 1 m/s²: the CVT is engaged, the optimiser runs every step.
void BM_ControllerStep_Engaged_Double(benchmark::State& s) { lockstep<double>(s, 10, 1, ctl::Algorithm::optimal); }
void BM_ControllerStep_Engaged_Float(benchmark::State& s) { lockstep<float>(s, 10, 1, ctl::Algorithm::optimal); }
// 10 m/s, −1 m/s²: braking, gated off, no model evaluation.
void BM_ControllerStep_GatedOff_Double(benchmark::State& s) { lockstep<double>(s, 10, -1, ctl::Algorithm::optimal); }
// The thesis' Appendix C algorithm at the engaged point, for comparison.
void BM_ControllerStep_Thesis_Double(benchmark::State& s) { lockstep<double>(s, 10, 1, ctl::Algorithm::thesis); }

BENCHMARK(BM_ControllerStep_Engaged_Double);
BENCHMARK(BM_ControllerStep_Engaged_Float);
BENCHMARK(BM_ControllerStep_GatedOff_Double);
BENCHMARK(BM_ControllerStep_Thesis_Double);

}  // namespace
