// The power-split drivetrain between engine and rear wheels: gearbox, planetary split, hydraulic
// CVT, spur gear and differential, through the model library's relations (Eqs. 2.39–2.42, 2.59).
#pragma once
#include <algorithm>
#include <cstdint>

#include "hhv/model/calibration.hpp"
#include "hhv/model/drivetrain.hpp"
#include "hhv/model/engine.hpp"
#include "hhv/model/objective.hpp"

namespace hhv::plant {

/// Powertrain parameters.
struct PowertrainParams {
  /// The CVT unit efficiencies (Eq. 2.60: four exp/sqrt pairs) are recomputed by the full model
  /// after this many internal steps (10 = once per 10 ms control period at 1 ms steps) and
  /// whenever the CVT starts carrying power; everything else is evaluated every internal step.
  std::uint32_t efficiency_refresh_steps = 10;
};

/// The drivetrain's operating point in one internal step; engine-side fields as
/// hhv::model::Evaluation names them.
struct PowertrainPoint {
  double wheel_speed_rad_s = 0.0;
  double wheel_torque_Nm = 0.0;       ///< drive torque per wheel, ≥ 0
  double gearbox_ratio = 1.0;         ///< Ξt
  double alpha_m = 0.0;               ///< α̂m that carries power (0 when unloaded)
  double psi = 0.0;                   ///< ψ (Eq. 2.39), 0 when unloaded
  double drivetrain_efficiency = 1.0; ///< ηeff (Eq. 2.59)
  double engine_power_W = 0.0;        ///< Πe = 2Πw/ηeff (Eq. 2.42)
  double engine_torque_Nm = 0.0;      ///< Te (Eq. 2.40)
  double engine_speed_rad_s = 0.0;    ///< Πe/Te clamped at ωe,min (Appendix A)
  double bsfc_g_per_kWh = 0.0;        ///< ge (Eqs. 3.1–3.2), 0 when unloaded
  double fuel_map_g_s = 0.0;          ///< ge Πe (Eq. 2.56), 0 when unloaded
  bool loaded = false;                ///< positive drive torque
};

/// The drivetrain. For a wheel speed, a delivered drive torque, a gear and the ACTUAL motor ratio
/// it gives the engine's operating point exactly as hhv::model::evaluate_at_wheel does; the only
/// difference is that the four unit efficiencies are cached between refreshes. With α̂m = 0
/// (or ωw = 0) they are 1 in the model too, so the result equals the model's bit for bit.
/// With no positive drive torque the drivetrain is unloaded (no power through the CVT, whatever
/// α̂m is: the thesis' drivetrain cannot regenerate) and the engine idles or turns with the
/// gearbox.
class Powertrain {
 public:
  /// Expands the BSFC polynomial once. Costs ~10 flops.
  Powertrain(const PowertrainParams& params, const hhv::model::Calibration<double>& model)
      : params_(params), model_(model), bsfc_(hhv::model::scaled_bsfc_polynomial(model)) {}

  /// Engine speed the gearbox imposes, ωw Ξt ξd, or ωe,min when that is lower (the clutch slips
  /// below the launch speed). Returns rad/s. Costs 3 flops.
  double coupled_engine_speed_rad_s(double wheel_speed_rad_s, double gearbox_ratio) const {
    return std::max(wheel_speed_rad_s * gearbox_ratio * model_.differential_ratio,
                    model_.engine_min_speed_rad_s);
  }

  /// Largest drive torque per wheel for an engine torque limit `engine_torque_max_Nm`, inverting
  /// Eq. 2.40 with Eq. 2.39: Te = 2Tw/(Ξt ξd) + ξ2 P Vmmax ηtm α̂m / Ξt. Uses the cached ηtm.
  /// Returns N·m (≥ 0). Costs ~8 flops.
  double max_wheel_torque_Nm(double engine_torque_max_Nm, double gearbox_ratio,
                             double alpha_m) const {
    const double hydraulic_Nm = alpha_m > 0.0
                                    ? model_.cvt_to_spur_ratio * model_.working_pressure_Pa *
                                          model_.motor_max_displacement_m3_rad *
                                          motor_torque_eff_ * alpha_m / gearbox_ratio
                                    : 0.0;
    const double tw = (engine_torque_max_Nm - hydraulic_Nm) * gearbox_ratio *
                      model_.differential_ratio / 2.0;  // Eq. 2.40 inverted
    return std::max(0.0, tw);
  }

  /// The operating point. Refreshes the cached unit efficiencies with the full model when they
  /// are due. Cost: ~40 flops and 3 divides; one evaluate_at_wheel (4 exp, 4 sqrt) on refresh.
  PowertrainPoint operating_point(double wheel_speed_rad_s, double wheel_torque_Nm,
                                  double gearbox_ratio, double alpha_m) {
    PowertrainPoint p;
    p.wheel_speed_rad_s = wheel_speed_rad_s;
    p.gearbox_ratio = gearbox_ratio;
    if (!(wheel_torque_Nm > 0.0)) {
      p.engine_speed_rad_s = coupled_engine_speed_rad_s(wheel_speed_rad_s, gearbox_ratio);
      return p;
    }
    p.loaded = true;
    p.wheel_torque_Nm = wheel_torque_Nm;
    p.alpha_m = alpha_m;
    const bool cvt_idle = wheel_speed_rad_s == 0.0 || alpha_m == 0.0;  // Appendix A
    double eta_tp = 1.0, eta_tm = 1.0, eta_vp = 1.0, eta_vm = 1.0;
    if (!cvt_idle) {
      if (!cache_valid_ || steps_since_refresh_ >= params_.efficiency_refresh_steps) {
        refresh(wheel_speed_rad_s, wheel_torque_Nm, gearbox_ratio, alpha_m);
      }
      ++steps_since_refresh_;
      eta_tp = pump_torque_eff_;
      eta_tm = motor_torque_eff_;
      eta_vp = pump_volumetric_eff_;
      eta_vm = motor_volumetric_eff_;
    } else {
      cache_valid_ = false;  // the next loaded step with α̂m > 0 refreshes at once
      motor_torque_eff_ = 1.0;
    }
    // The same expressions, in the same order, as hhv::model::evaluate_at_wheel.
    const double wheel_power_W = wheel_speed_rad_s * wheel_torque_Nm;  // Eq. 2.43
    p.psi = hhv::model::cvt_torque_ratio(model_, wheel_torque_Nm);     // Eq. 2.39
    const double eta_s = eta_vp * eta_vm;                              // Eq. 2.25
    const double eta_f = eta_tp * eta_tm;                              // Eq. 2.25
    p.drivetrain_efficiency = hhv::model::drivetrain_efficiency(eta_s, eta_f, p.psi, alpha_m);  // Eq. 2.59
    p.engine_power_W = 2.0 * wheel_power_W / p.drivetrain_efficiency;  // Eq. 2.42
    if (p.engine_power_W < 0.0) p.engine_power_W = 0.0;
    p.engine_torque_Nm = hhv::model::engine_torque_from_wheel(model_, wheel_torque_Nm, gearbox_ratio,
                                                              p.psi, eta_tm, alpha_m);  // Eq. 2.40
    if (p.engine_torque_Nm < 0.0) p.engine_torque_Nm = 0.0;
    if (p.engine_torque_Nm == 0.0) {
      p.engine_speed_rad_s = model_.engine_min_speed_rad_s;
    } else {
      p.engine_speed_rad_s = p.engine_power_W / p.engine_torque_Nm;
      if (p.engine_speed_rad_s < model_.engine_min_speed_rad_s) {
        p.engine_speed_rad_s = model_.engine_min_speed_rad_s;
      }
    }
    p.bsfc_g_per_kWh =
        hhv::model::bsfc_g_per_kWh(bsfc_, p.engine_speed_rad_s, p.engine_torque_Nm);  // Eq. 3.1
    p.fuel_map_g_s = hhv::model::fuel_rate_g_s(p.bsfc_g_per_kWh, p.engine_power_W);  // Eq. 2.56
    return p;
  }

  /// Recomputes the cached unit efficiencies with the full model at this point.
  /// Cost: one evaluate_at_wheel (4 exp, 4 sqrt, ~80 flops).
  void refresh(double wheel_speed_rad_s, double wheel_torque_Nm, double gearbox_ratio,
               double alpha_m) {
    const auto e = hhv::model::evaluate_at_wheel(model_, bsfc_, wheel_speed_rad_s,
                                                 wheel_torque_Nm, gearbox_ratio, alpha_m);
    pump_torque_eff_ = e.pump_torque_efficiency;
    motor_torque_eff_ = e.motor_torque_efficiency;
    pump_volumetric_eff_ = e.pump_volumetric_efficiency;
    motor_volumetric_eff_ = e.motor_volumetric_efficiency;
    cache_valid_ = true;
    steps_since_refresh_ = 0;
    ++refreshes_;
  }

  /// How many times the full model was evaluated. Costs O(1).
  std::uint64_t refreshes() const { return refreshes_; }
  /// The BSFC polynomial in use. Costs O(1).
  const hhv::model::BsfcPolynomial<double>& bsfc() const { return bsfc_; }

 private:
  PowertrainParams params_;
  const hhv::model::Calibration<double>& model_;
  hhv::model::BsfcPolynomial<double> bsfc_;
  double pump_torque_eff_ = 1.0, motor_torque_eff_ = 1.0;
  double pump_volumetric_eff_ = 1.0, motor_volumetric_eff_ = 1.0;
  bool cache_valid_ = false;
  std::uint32_t steps_since_refresh_ = 0;
  std::uint64_t refreshes_ = 0;
};

}  // namespace hhv::plant
