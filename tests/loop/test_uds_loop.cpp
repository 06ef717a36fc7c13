// UDS in the in-process closed loop (ECE-15, lockstep, loopback bus): a tester on the ECU's bus
// injects faults, reads the DTCs and the freeze frame, clears them and resets the ECU mid-run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "can/bus.hpp"
#include "can/loopback_bus.hpp"
#include "hhv/can/messages.hpp"
#include "hhv/uds/protocol.hpp"
#include "sim/closed_loop.hpp"
#include "sim/cycle.hpp"

namespace {

using Bytes = std::vector<std::uint8_t>;

/// A decorator on the controller's endpoint that is also the fault injector and the tester: it
/// corrupts or drops plant frames in step windows, injects UDS requests at given steps (an
/// ISO-TP client: SF, or FF + CFs after the ECU's FC) and collects the ECU's responses.
class TesterBus final : public hhv::can::Bus {
 public:
  explicit TesterBus(hhv::can::Bus& inner) : inner_(inner) {}

  std::function<void(std::uint32_t step, TesterBus& t)> script;
  std::map<std::uint32_t, Bytes> responses;  ///< by the step they completed in
  std::uint32_t max_frames_per_step = 0;
  std::uint32_t wheel_crc_from = 0, wheel_crc_to = 0;     ///< PLANT_WHEEL CRC spoilt in [from, to)
  std::uint32_t demand_drop_from = 0, demand_drop_to = 0; ///< PLANT_DEMAND dropped in [from, to)

  void request(Bytes req) {
    if (req.size() <= 7) {
      Bytes f = {std::uint8_t(req.size())};
      f.insert(f.end(), req.begin(), req.end());
      inject(f);
      return;
    }
    Bytes ff = {std::uint8_t(0x10 | (req.size() >> 8)), std::uint8_t(req.size())};
    ff.insert(ff.end(), req.begin(), req.begin() + 6);
    inject(ff);
    pending_cfs_.assign(req.begin() + 6, req.end());
  }
  void inject(Bytes data, std::uint32_t id = hhv::can::uds_ids::kUdsPhysReq) {
    hhv::can::ReceivedFrame r{};
    r.frame.id = id;
    r.frame.dlc = std::uint8_t(data.size());
    for (std::size_t i = 0; i < data.size(); ++i) r.frame.data[i] = data[i];
    queue_.push_back(r);
  }

  bool send(const hhv::can::Frame& f) override {
    if (f.id == hhv::can::uds_ids::kUdsPhysRsp) {
      ++frames_this_step_;
      if (frames_this_step_ > max_frames_per_step) max_frames_per_step = frames_this_step_;
      on_response(f);
    }
    return inner_.send(f);
  }
  std::optional<hhv::can::ReceivedFrame> receive(std::chrono::microseconds timeout) override {
    if (!queue_.empty()) {
      auto r = queue_.front();
      queue_.pop_front();
      return r;
    }
    for (;;) {
      auto r = inner_.receive(timeout);
      if (!r || r->error_frame) return r;
      const std::uint32_t step = last_sync_ + 1;  // sensor frames precede their step's SYNC
      if (r->frame.id == hhv::can::ids::kPlantSync) {
        hhv::can::PlantSync<double> sync{};
        if (hhv::can::decode(r->frame, sync) == hhv::can::Status::ok) {
          last_sync_ = sync.sync_step;
          frames_this_step_ = 0;
          if (script) script(sync.sync_step, *this);
        }
      } else if (r->frame.id == hhv::can::ids::kPlantWheel && step >= wheel_crc_from &&
                 step < wheel_crc_to) {
        r->frame.data[0] ^= 0x5A;
      } else if (r->frame.id == hhv::can::ids::kPlantDemand && step >= demand_drop_from &&
                 step < demand_drop_to) {
        continue;
      }
      return r;
    }
  }
  void shutdown() override { inner_.shutdown(); }
  hhv::can::BusCounters counters() const override { return inner_.counters(); }
  std::string interface_name() const override { return inner_.interface_name(); }

 private:
  void on_response(const hhv::can::Frame& f) {
    const std::uint8_t type = f.data[0] >> 4;
    if (type == 0) {
      responses[last_sync_] = Bytes(f.data + 1, f.data + 1 + (f.data[0] & 0x0F));
    } else if (type == 1) {
      rx_length_ = ((f.data[0] & 0x0F) << 8) | f.data[1];
      rx_ = Bytes(f.data + 2, f.data + 8);
      inject({0x30, 0x00, 0x00});
    } else if (type == 2) {
      for (int i = 1; i < 8 && rx_.size() < rx_length_; ++i) rx_.push_back(f.data[i]);
      if (rx_.size() == rx_length_) responses[last_sync_] = rx_;
    } else if (type == 3 && !pending_cfs_.empty()) {
      std::uint8_t sn = 1;
      for (std::size_t at = 0; at < pending_cfs_.size(); at += 7, ++sn) {
        Bytes cf = {std::uint8_t(0x20 | (sn & 0x0F))};
        for (std::size_t i = at; i < at + 7 && i < pending_cfs_.size(); ++i) cf.push_back(pending_cfs_[i]);
        inject(cf);  // a burst: all CFs at once (our FC asks for 10 ms; the mailbox takes 8)
      }
      pending_cfs_.clear();
    }
  }

  hhv::can::Bus& inner_;
  std::deque<hhv::can::ReceivedFrame> queue_;
  std::uint32_t last_sync_ = 0;
  std::uint32_t frames_this_step_ = 0;
  Bytes rx_;
  std::size_t rx_length_ = 0;
  Bytes pending_cfs_;
};

/// The DTC numbers and statuses of a 0x59 0x02 response.
std::map<std::uint32_t, std::uint8_t> dtcs_of(const Bytes& r) {
  std::map<std::uint32_t, std::uint8_t> out;
  for (std::size_t i = 3; i + 3 < r.size(); i += 4) {
    out[(std::uint32_t{r[i]} << 16) | (std::uint32_t{r[i + 1]} << 8) | r[i + 2]] = r[i + 3];
  }
  return out;
}

/// The first response completed in steps [from, from + 10) (a multi-frame one takes a step per
/// frame), or an empty one.
Bytes answer(const std::map<std::uint32_t, Bytes>& r, std::uint32_t from) {
  const auto it = r.lower_bound(from);
  return it != r.end() && it->first < from + 10 ? it->second : Bytes{};
}

std::uint32_t be32(const Bytes& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
         (std::uint32_t{b[at + 2]} << 8) | b[at + 3];
}

}  // namespace

TEST(UdsLoop, FaultsGiveTheirDtcsAndFreezeFramesAcrossAClearAndAReset) {
  hhv::can::LoopbackHub hub(4096, hhv::can::LoopbackHub::Threading::single);
  std::uint64_t sim_clock_us = 0;
  hub.set_clock([&sim_clock_us] { return sim_clock_us; });
  auto plant_end = hub.connect();
  auto ecu_end = hub.connect();
  TesterBus tester(*ecu_end);
  tester.wheel_crc_from = 300;
  tester.wheel_crc_to = 310;
  tester.demand_drop_from = 700;
  tester.demand_drop_to = 760;
  tester.script = [](std::uint32_t step, TesterBus& t) {
    switch (step) {
      case 200: t.request({0x14, 0xFF, 0xFF, 0xFF}); break;
      case 400: t.request({0x19, 0x02, 0x08}); break;
      case 410: t.request({0x19, 0x04, 0xF0, 0x02, 0x83, 0x01}); break;
      case 500: t.request({0x22, 0xFD, 0x02, 0xFD, 0x04, 0xF1, 0x86, 0xFD, 0x00}); break;
      case 600: t.request({0x14, 0xFF, 0xFF, 0xFF}); break;
      case 610: t.request({0x19, 0x02, 0x09}); break;
      case 800: t.request({0x19, 0x02, 0x08}); break;
      case 900: t.request({0x11, 0x03}); break;
      case 901: t.request({0x22, 0xFD, 0x04}); break;
      case 910: t.request({0x19, 0x02, 0x08}); break;
      case 1000: t.request({0x27, 0x01}); break;
      case 1010: t.request({0x22, 0xFD}); break;
      case 1020: t.request({0x85, 0x02}); break;
      case 1030: t.inject({0x02, 0x27, 0x01}, hhv::can::uds_ids::kUdsFuncReq); break;
      case 1040: t.inject({0x02, 0x3E, 0x80}, hhv::can::uds_ids::kUdsFuncReq); break;
      case 1050: t.inject({0x10, 0x00, 1, 2, 3, 4, 5, 6}); break;  // FF with a 32-bit length
      case 1060: t.request({0x3E, 0x00}); break;
      default: break;
    }
  };
  hhv::sim::LoopOptions options{};
  options.run_baseline = false;
  const hhv::sim::Cycle cycle = hhv::sim::builtin_cycle("ECE15");
  const hhv::sim::LoopResult result =
      hhv::sim::run_closed_loop(cycle, options, {*plant_end, &tester, true, &sim_clock_us});
  auto& r = tester.responses;
  EXPECT_LE(tester.max_frames_per_step, 1U);
  ASSERT_TRUE(result.ecu.has_value());
  EXPECT_EQ(result.ecu->ecu_resets, 1U);
  // Clear at 200: answered in the step that took it.
  EXPECT_EQ(r.count(200), 1U);
  EXPECT_EQ(r[200], (Bytes{0x54}));
  // 10 steps (100 ms) of spoilt wheel CRCs: the wheel's CRC DTC, its timeout DTC (a frame with a
  // bad CRC is lost: 30 ms without a valid one is a timeout) and DEGRADED, confirmed; no other.
  const auto confirmed = dtcs_of(answer(r, 400));
  EXPECT_EQ(confirmed, (std::map<std::uint32_t, std::uint8_t>{
                           {0xF00283, 0x2E}, {0xF00287, 0x2E}, {0x1A0000, 0x2E}}));
  // The CRC DTC's freeze frame: the second failing step (the debounce), DEGRADED, standing.
  const Bytes snap = answer(r, 410);
  ASSERT_EQ(snap.size(), 10U + 34U);
  EXPECT_EQ(Bytes(snap.begin(), snap.begin() + 10),
            (Bytes{0x59, 0x04, 0xF0, 0x02, 0x83, 0x2E, 0x01, 0x01, 0xFD, 0x10}));
  EXPECT_EQ(be32(snap, 10), 301U);  // SyncStep
  EXPECT_EQ(snap[14], 3);           // DEGRADED
  // A multi-frame request (FF + a burst of CFs) answered by a multi-frame response.
  const Bytes rdbi = answer(r, 500);
  ASSERT_EQ(rdbi.size(), 1U + 4U + 10U + 3U + 6U);
  EXPECT_EQ(Bytes(rdbi.begin(), rdbi.begin() + 3), (Bytes{0x62, 0xFD, 0x02}));
  EXPECT_EQ(rdbi[15], 0xF1);
  EXPECT_EQ(rdbi[17], 0x01);  // default session
  // After the clear at 600: no failed or confirmed DTC.
  EXPECT_EQ(r[610], (Bytes{0x59, 0x02, 0x7F}));
  // 60 steps without PLANT_DEMAND: its timeout DTC and DEGRADED.
  EXPECT_EQ(dtcs_of(answer(r, 800)),
            (std::map<std::uint32_t, std::uint8_t>{{0xF00387, 0x2E}, {0x1A0000, 0x2E}}));
  // ECUReset: the answer, then the controller starts again (its step count from 0), and the
  // DTC memory is the same, in another operation cycle (testFailedThisOperationCycle gone).
  EXPECT_EQ(r[900], (Bytes{0x51, 0x03}));
  const Bytes steps = answer(r, 901);
  ASSERT_EQ(steps.size(), 11U);
  EXPECT_EQ(be32(steps, 3), 901U);  // SyncStep
  EXPECT_EQ(be32(steps, 7), 1U);    // steps since the reset
  EXPECT_EQ(dtcs_of(answer(r, 910)),
            (std::map<std::uint32_t, std::uint8_t>{{0xF00387, 0x2C}, {0x1A0000, 0x2C}}));
  // Hostile requests: the standard's NRCs; functional ones unanswered where it says so; an FF
  // with a 32-bit length gets FC overflow (not a response) and the server answers on.
  EXPECT_EQ(r[1000], (Bytes{0x7F, 0x27, 0x11}));
  EXPECT_EQ(r[1010], (Bytes{0x7F, 0x22, 0x13}));
  EXPECT_EQ(r[1020], (Bytes{0x7F, 0x85, 0x7F}));
  EXPECT_EQ(r.count(1030), 0U);
  EXPECT_EQ(r.count(1040), 0U);
  EXPECT_EQ(r.count(1050), 0U);
  EXPECT_EQ(r[1060], (Bytes{0x7E, 0x00}));
  EXPECT_EQ(r.size(), 14U);  // every response, and none more
  // The loop ran the whole cycle.
  EXPECT_GT(result.plant.steps, 19000U);
  EXPECT_EQ(result.plant.command_timeout_steps, 0U);  // the reset never starved the plant
}

namespace {

/// The controller's endpoint as the ECU sees it: records each send_all() batch (one hand-over of
/// frames to the bus) and forwards it. Each batch is the list of its IDs.
class BatchRecorder final : public hhv::can::Bus {
 public:
  explicit BatchRecorder(hhv::can::Bus& inner) : inner_(inner) {}
  std::vector<std::vector<std::uint32_t>> batches;

  bool send(const hhv::can::Frame& f) override {
    batches.push_back({f.id});
    return inner_.send(f);
  }
  std::size_t send_all(std::span<const hhv::can::Frame> frames, std::span<bool> taken) override {
    std::vector<std::uint32_t> ids;
    for (const auto& f : frames) ids.push_back(f.id);
    if (!ids.empty()) batches.push_back(ids);
    return inner_.send_all(frames, taken);
  }
  std::optional<hhv::can::ReceivedFrame> receive(std::chrono::microseconds timeout) override {
    return inner_.receive(timeout);
  }
  void shutdown() override { inner_.shutdown(); }
  hhv::can::BusCounters counters() const override { return inner_.counters(); }
  std::string interface_name() const override { return inner_.interface_name(); }

 private:
  hhv::can::Bus& inner_;
};

}  // namespace

// docs/uds.md: diagnostics never delay a control step. The step's control frames are handed to
// the bus on their own, before the server does any work of the step; the diagnostic frames follow
// in a later hand-over, at most one per step. The plant's endpoint hears every UDS frame of a
// busy tester (requests, flow control, multi-frame responses) and never misses a command.
TEST(UdsLoop, ControlFramesLeaveBeforeAnyDiagnosticWork) {
  hhv::can::LoopbackHub hub(4096, hhv::can::LoopbackHub::Threading::single);
  std::uint64_t sim_clock_us = 0;
  hub.set_clock([&sim_clock_us] { return sim_clock_us; });
  auto plant_end = hub.connect();
  auto ecu_end = hub.connect();
  TesterBus tester(*ecu_end);
  BatchRecorder ecu_side(tester);
  tester.script = [](std::uint32_t step, TesterBus& t) {
    if (step < 100 || step > 1900) return;
    switch (step % 40) {  // each answered before the next: 25 frames out of 40 steps
      case 0: t.request({0x19, 0x0A}); break;  // every DTC: FF + 18 CFs
      case 25: t.request({0x22, 0xFD, 0x02, 0xFD, 0x04, 0xF1, 0x86, 0xFD, 0x00}); break;  // FF+CF
      case 35: t.inject({0x02, 0x3E, 0x00}, hhv::can::uds_ids::kUdsFuncReq); break;
      default: break;
    }
  };
  hhv::sim::LoopOptions options{};
  options.run_baseline = false;
  const hhv::sim::Cycle cycle = hhv::sim::builtin_cycle("ECE15");
  const hhv::sim::LoopResult result =
      hhv::sim::run_closed_loop(cycle, options, {*plant_end, &ecu_side, true, &sim_clock_us});
  const auto is_control = [](std::uint32_t id) {
    return id == hhv::can::ids::kEcuCommand || id == hhv::can::ids::kEcuStatus ||
           id == hhv::can::ids::kEcuEnergy;
  };
  std::size_t control_batches = 0, uds_frames = 0;
  for (const auto& batch : ecu_side.batches) {
    const bool control = std::any_of(batch.begin(), batch.end(), is_control);
    const auto uds = std::count(batch.begin(), batch.end(), hhv::can::uds_ids::kUdsPhysRsp);
    uds_frames += static_cast<std::size_t>(uds);
    if (control) {
      ++control_batches;
      EXPECT_EQ(uds, 0) << "a control batch carries a diagnostic frame";
      EXPECT_EQ(batch.front(), hhv::can::ids::kEcuCommand);
    }
  }
  EXPECT_EQ(control_batches, result.plant.steps);
  // 45 rounds, each: the 127-byte 0x59 0x0A (FF + 18 CFs), the flow control for the tester's
  // FF, the 24-byte 0x62 (FF + 3 CFs), the 0x7E 0x00 single frame.
  EXPECT_EQ(uds_frames, 45U * (19U + 1U + 4U + 1U));
  EXPECT_LE(tester.max_frames_per_step, 1U);
  EXPECT_EQ(tester.responses.size(), 45U * 3U);
  EXPECT_EQ(result.plant.command_timeout_steps, 0U);
  EXPECT_EQ(result.plant.commands_late, 0U);
}
