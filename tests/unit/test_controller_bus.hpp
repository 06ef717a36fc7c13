// Test fixture of the controller unit tests: a scripted plant that encodes one lockstep step of
// sensor frames and PLANT_SYNC with the real codec, and a controller capturing what it transmits.
#pragma once
#include <cstdint>
#include <vector>

#include "hhv/can/messages.hpp"
#include "hhv/control/controller.hpp"

namespace hhv_test {

/// The plant's sensor values for one step (DBC units) and the alive counters of its messages.
template <typename Real>
struct ScriptedPlant {
  // PLANT_WHEEL: 10 m/s at r = 0.305 m
  Real wheel_speed_rad_s = Real(10.0 / 0.305);
  Real vehicle_speed_m_s = Real(10);
  // PLANT_DEMAND: Eq. 2.7 at 10 m/s, 1 m/s^2 (about 276 N·m per wheel): α̂m* = 1 there
  Real wheel_torque_demand_nm = Real(275.6);
  Real vehicle_accel_demand_m_s2 = Real(1);
  // PLANT_ENGINE
  std::uint8_t gear = 3;
  Real engine_speed_rpm = Real(2000);
  Real engine_torque_nm = Real(120);
  Real fuel_rate_g_s = Real(2);
  // PLANT_CVT
  Real motor_swash_ratio = Real(0);
  Real pump_swash_ratio = Real(0);
  Real cvt_pressure_bar = Real(206.8);
  std::uint32_t step = 0;
  std::uint8_t counter[5] = {};  ///< sync, wheel, demand, engine, cvt

  hhv::can::Frame sync() {
    hhv::can::PlantSync<Real> m{};
    m.sync_phase = hhv::can::SyncPhase::running;
    m.sync_step = step;
    m.sync_sim_time_ms = static_cast<std::uint16_t>((step * 10U) & 0xFFFFU);
    return encode_next(m, 0);
  }
  hhv::can::Frame wheel() {
    hhv::can::PlantWheel<Real> m{};
    m.rear_wheel_speed_rad_s = wheel_speed_rad_s;
    m.vehicle_speed_m_s = vehicle_speed_m_s;
    return encode_next(m, 1);
  }
  hhv::can::Frame demand() {
    hhv::can::PlantDemand<Real> m{};
    m.wheel_torque_demand_nm = wheel_torque_demand_nm;
    m.vehicle_accel_demand_m_s2 = vehicle_accel_demand_m_s2;
    return encode_next(m, 2);
  }
  hhv::can::Frame engine() {
    hhv::can::PlantEngine<Real> m{};
    m.engine_gear = gear;
    m.engine_speed_rpm = engine_speed_rpm;
    m.engine_torque_nm = engine_torque_nm;
    m.fuel_rate_g_s = fuel_rate_g_s;
    return encode_next(m, 3);
  }
  hhv::can::Frame cvt() {
    hhv::can::PlantCvt<Real> m{};
    m.motor_swash_ratio = motor_swash_ratio;
    m.pump_swash_ratio = pump_swash_ratio;
    m.cvt_pressure_bar = cvt_pressure_bar;
    return encode_next(m, 4);
  }
  /// One step's frames in the lockstep order: sensors, then PLANT_SYNC.
  std::vector<hhv::can::Frame> step_frames() {
    return {wheel(), demand(), engine(), cvt(), sync()};
  }

  template <typename Msg>
  hhv::can::Frame encode_next(Msg& m, int i) {
    m.alive_counter = counter[i];
    counter[i] = hhv::can::e2e::next_counter(counter[i]);
    hhv::can::Frame f{};
    last_status = hhv::can::encode(m, f);
    return f;
  }
  hhv::can::Status last_status = hhv::can::Status::ok;
};

/// A controller on a capturing transmit hook, stepped in lockstep at 10 ms.
template <typename Real>
struct Rig {
  explicit Rig(const hhv::control::ControllerCalibration<Real>& cal =
                   hhv::control::ControllerCalibration<Real>{})
      : ctl(cal, hhv::control::PlatformHooks{this, &Rig::capture}) {}

  static bool capture(void* user, const hhv::can::Frame& f) {
    static_cast<Rig*>(user)->sent.push_back(f);
    return true;
  }

  std::uint64_t now_us() const { return std::uint64_t{plant.step} * 10000U; }

  /// Delivers `frames` at the current step's time.
  void deliver(const std::vector<hhv::can::Frame>& frames) {
    for (const auto& f : frames) {
      ctl.on_frame(f, now_us());
    }
  }
  /// One full lockstep step: every sensor frame and PLANT_SYNC, then step().
  void run_step() {
    deliver(plant.step_frames());
    ctl.step(now_us());
    ++plant.step;
  }
  /// Steps the controller with only `frames` delivered this step.
  void run_step_with(const std::vector<hhv::can::Frame>& frames) {
    deliver(frames);
    ctl.step(now_us());
    ++plant.step;
  }
  /// The latest ECU_STATUS the controller sent, decoded.
  hhv::can::EcuStatus<Real> last_status() const {
    hhv::can::EcuStatus<Real> m{};
    m.ecu_state = hhv::can::EcuState::init;
    for (auto it = sent.rbegin(); it != sent.rend(); ++it) {
      if (it->id == hhv::can::ids::kEcuStatus) {
        static_cast<void>(hhv::can::decode(*it, m));
        break;
      }
    }
    return m;
  }
  /// The latest ECU_COMMAND the controller sent, decoded.
  hhv::can::EcuCommand<Real> last_command() const {
    hhv::can::EcuCommand<Real> m{};
    for (auto it = sent.rbegin(); it != sent.rend(); ++it) {
      if (it->id == hhv::can::ids::kEcuCommand) {
        static_cast<void>(hhv::can::decode(*it, m));
        break;
      }
    }
    return m;
  }

  Rig(const Rig&) = delete;
  Rig& operator=(const Rig&) = delete;

  ScriptedPlant<Real> plant{};
  std::vector<hhv::can::Frame> sent;
  hhv::control::Controller<Real> ctl;
};

/// ECU_STATUS's flag for one input and check, read field by field from the decoded message
/// (independently of the controller's own mapping).
template <typename Real>
bool status_flag(const hhv::can::EcuStatus<Real>& m, hhv::control::InputId id, std::uint8_t bit) {
  namespace f = hhv::control::fault;
  using hhv::control::InputId;
  const bool rows[5][5] = {
      {m.flt_sync_timeout, m.flt_sync_crc, m.flt_sync_counter, m.flt_sync_dlc, m.flt_sync_range},
      {m.flt_wheel_timeout, m.flt_wheel_crc, m.flt_wheel_counter, m.flt_wheel_dlc,
       m.flt_wheel_range},
      {m.flt_demand_timeout, m.flt_demand_crc, m.flt_demand_counter, m.flt_demand_dlc,
       m.flt_demand_range},
      {m.flt_engine_timeout, m.flt_engine_crc, m.flt_engine_counter, m.flt_engine_dlc,
       m.flt_engine_range},
      {m.flt_cvt_timeout, m.flt_cvt_crc, m.flt_cvt_counter, m.flt_cvt_dlc, m.flt_cvt_range}};
  int col = bit == f::kTimeout ? 0 : bit == f::kCrc ? 1 : bit == f::kCounter ? 2 : bit == f::kDlc ? 3 : 4;
  return rows[static_cast<int>(id)][col];
}

/// Number of ECU_STATUS fault flags set.
template <typename Real>
int status_flag_count(const hhv::can::EcuStatus<Real>& m) {
  namespace f = hhv::control::fault;
  int n = 0;
  for (int i = 0; i < 5; ++i) {
    for (std::uint8_t bit : {f::kTimeout, f::kCrc, f::kCounter, f::kDlc, f::kRange}) {
      n += status_flag(m, static_cast<hhv::control::InputId>(i), bit) ? 1 : 0;
    }
  }
  return n;
}

}  // namespace hhv_test
