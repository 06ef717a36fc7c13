// Benchmark of the generated CAN codec and the E2E check on the host (Google Benchmark): encode and
// decode of the smallest and the largest message, and protect + check of one frame. Not a test.
#include <cstdint>

#include <benchmark/benchmark.h>

#include "hhv/can/e2e.hpp"
#include "hhv/can/messages.hpp"

namespace {

void BM_EncodePlantWheel(benchmark::State& state) {
  hhv::can::PlantWheel<double> wheel{};
  wheel.rear_wheel_speed_rad_s = 42.42;
  wheel.vehicle_speed_m_s = 12.94;
  hhv::can::Frame frame{};
  for (auto _ : state) {
    wheel.alive_counter = hhv::can::e2e::next_counter(wheel.alive_counter);
    benchmark::DoNotOptimize(hhv::can::encode(wheel, frame));
    benchmark::DoNotOptimize(frame);
  }
}
BENCHMARK(BM_EncodePlantWheel);

void BM_DecodePlantWheel(benchmark::State& state) {
  hhv::can::PlantWheel<double> wheel{};
  wheel.rear_wheel_speed_rad_s = 42.42;
  hhv::can::Frame frame{};
  if (hhv::can::encode(wheel, frame) != hhv::can::Status::ok) state.SkipWithError("encode");
  for (auto _ : state) {
    benchmark::DoNotOptimize(frame);
    benchmark::DoNotOptimize(hhv::can::decode(frame, wheel));
    benchmark::DoNotOptimize(wheel);
  }
}
BENCHMARK(BM_DecodePlantWheel);

void BM_EncodeDecodeEcuStatus(benchmark::State& state) {  // 31 signals, the largest message
  hhv::can::EcuStatus<float> status{};
  status.pred_eff_overall_pct = 31.4F;
  status.flt_cvt_range = true;
  hhv::can::Frame frame{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(hhv::can::encode(status, frame));
    benchmark::DoNotOptimize(frame);
    benchmark::DoNotOptimize(hhv::can::decode(frame, status));
  }
}
BENCHMARK(BM_EncodeDecodeEcuStatus);

void BM_E2eProtectAndCheck(benchmark::State& state) {
  hhv::can::Frame frame{};
  frame.id = hhv::can::ids::kPlantWheel;
  frame.dlc = 8;
  hhv::can::E2eReceiverState receiver{};
  std::uint8_t counter = 0;
  for (auto _ : state) {
    counter = hhv::can::e2e::next_counter(counter);
    benchmark::DoNotOptimize(frame);
    constexpr std::uint16_t kDataId = hhv::can::data_ids::kPlantWheel;
    benchmark::DoNotOptimize(hhv::can::e2e::protect(frame, kDataId, counter));
    benchmark::ClobberMemory();
    benchmark::DoNotOptimize(hhv::can::e2e::check(frame, kDataId, receiver));
  }
}
BENCHMARK(BM_E2eProtectAndCheck);

}  // namespace
