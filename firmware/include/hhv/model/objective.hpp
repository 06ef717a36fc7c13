// The thesis' objective: overall vehicle efficiency, fuel economy and constraints g1–g5, h at one
// operating point for one motor control input α̂m — a line-by-line port of Appendix A (objFun).
#pragma once
#include <cmath>

#include "calibration.hpp"
#include "drivetrain.hpp"
#include "engine.hpp"
#include "gear_schedule.hpp"
#include "hydraulic_units.hpp"
#include "road_load.hpp"

namespace hhv::model {

/// Everything objFun computes at one point. Plain data; every field in SI units unless named.
template <typename Real>
struct Evaluation {
  Real wheel_speed_rad_s;
  Real wheel_torque_Nm;        ///< one driven wheel (Eq. 2.7)
  Real wheel_power_W;          ///< Πw = ωw Tw, one wheel (Eq. 2.43)
  Real gearbox_ratio;          ///< Ξt
  Real psi;                    ///< CVT torque ratio ψ (Eq. 2.39, present wheel torque)
  Real pump_control_input;     ///< α̂p (Eq. 2.61)
  Real pump_torque_efficiency, pump_volumetric_efficiency;    ///< ηtp, ηvp (Eq. 2.60)
  Real motor_torque_efficiency, motor_volumetric_efficiency;  ///< ηtm, ηvm (Eq. 2.60)
  Real drivetrain_efficiency;  ///< ηeff (Eq. 2.59)
  Real engine_power_W;         ///< Πe = 2Πw/ηeff, ≥ 0 (Eq. 2.42)
  Real engine_torque_Nm;       ///< Te, ≥ 0 (Eq. 2.40)
  Real engine_speed_rad_s;     ///< ωe = Πe/Te, at least ωe,min (Appendix A)
  Real bsfc_g_per_kWh;         ///< ge (Eqs. 3.1–3.2)
  Real engine_efficiency;      ///< ηe (Eq. 2.57)
  Real overall_efficiency;     ///< Η = ηe ηeff (Eq. 2.54)
  Real fuel_economy_mpg;       ///< instantaneous dx/dV in mile/gallon (Eq. 2.53)
  Real fuel_rate_g_s;          ///< ṁf = ge Πe (Eq. 2.56)
  Real constraint_g[5];        ///< g1 WOT (3.7), g2/g3 engine speed (3.8), g4/g5 α̂m bounds (3.9)
  Real constraint_h;           ///< equality constraint h as Appendix A codes it (see notes)
  bool complex_in_matlab;      ///< MATLAB would carry a complex value here (see UnitEfficiency)

  /// g1, g2, g3 ≤ 0: the engine stays under its WOT line and inside its speed range.
  bool engine_feasible() const {
    return constraint_g[0] <= Real(0) && constraint_g[1] <= Real(0) && constraint_g[2] <= Real(0);
  }
};

/// objFun at a wheel operating point: wheel speed and torque of one driven wheel, the gearbox
/// ratio in use, and the motor control input α̂m. Costs 4 exp/sqrt pairs and ~80 flops; O(1).
template <typename Real>
Evaluation<Real> evaluate_at_wheel(const Calibration<Real>& cal, const BsfcPolynomial<Real>& bsfc,
                                   Real wheel_speed, Real wheel_torque, Real gearbox_ratio,
                                   Real alpha_m) {
  Evaluation<Real> e{};
  e.wheel_speed_rad_s = wheel_speed;
  e.wheel_torque_Nm = wheel_torque;
  e.gearbox_ratio = gearbox_ratio;
  e.wheel_power_W = wheel_speed * wheel_torque;         // Eq. 2.43
  e.psi = cvt_torque_ratio(cal, wheel_torque);          // Eq. 2.39 (Appendix A form)
  const Real xi_d = cal.differential_ratio;
  const Real xi_rh = cal.ring_ratio * cal.hydraulic_path_ratio;
  const Real omega_2 = cal.cvt_to_spur_ratio * xi_d * wheel_speed;          // Eq. 2.61
  const Real omega_h = alpha_m * (xi_d * e.psi * wheel_speed) / xi_rh;     // Eq. 2.61
  e.pump_control_input = (e.psi * alpha_m + Real(1)) *
                         (Real(2) * std::fabs(wheel_torque) * xi_rh) /
                         (cal.pump_max_displacement_m3_rad * cal.working_pressure_Pa * xi_d);
  const Real P = cal.working_pressure_Pa, mu = cal.fluid_viscosity_Pa_s;
  const Real floor = cal.unit_efficiency_floor;
  if (wheel_speed == Real(0) || alpha_m == Real(0)) {
    // Appendix A: with the CVT idle the unit efficiencies are taken as one.
    e.pump_torque_efficiency = e.motor_torque_efficiency = Real(1);
    e.pump_volumetric_efficiency = e.motor_volumetric_efficiency = Real(1);
  } else {
    const UnitEfficiency<Real> tp =
        torque_efficiency(cal.pump_torque, mu, omega_h, P, cal.pump_max_swashplate_deg,
                          e.pump_control_input, floor);
    const UnitEfficiency<Real> tm = torque_efficiency(
        cal.motor_torque, mu, omega_2, P, cal.motor_max_swashplate_deg, alpha_m, floor);
    e.pump_torque_efficiency = tp.value;
    e.motor_torque_efficiency = tm.value;
    e.complex_in_matlab = tp.complex_in_matlab || tm.complex_in_matlab;
    e.pump_volumetric_efficiency = volumetric_efficiency(
        cal.pump_volumetric, mu, omega_h, P, cal.pump_max_swashplate_deg, e.pump_control_input,
        floor);
    e.motor_volumetric_efficiency = volumetric_efficiency(
        cal.motor_volumetric, mu, omega_2, P, cal.motor_max_swashplate_deg, alpha_m, floor);
  }
  const Real eta_s = e.pump_volumetric_efficiency * e.motor_volumetric_efficiency;  // Eq. 2.25
  const Real eta_f = e.pump_torque_efficiency * e.motor_torque_efficiency;          // Eq. 2.25
  e.drivetrain_efficiency = drivetrain_efficiency(eta_s, eta_f, e.psi, alpha_m);   // Eq. 2.59

  e.engine_power_W = Real(2) * e.wheel_power_W / e.drivetrain_efficiency;  // Eq. 2.42
  if (e.engine_power_W < Real(0)) e.engine_power_W = Real(0);
  e.engine_torque_Nm = engine_torque_from_wheel(cal, wheel_torque, gearbox_ratio, e.psi,
                                                e.motor_torque_efficiency, alpha_m);  // Eq. 2.40
  if (e.engine_torque_Nm < Real(0)) e.engine_torque_Nm = Real(0);
  // Appendix A takes the engine speed from power and torque, not from the kinematics.
  if (e.engine_torque_Nm == Real(0)) {
    e.engine_speed_rad_s = cal.engine_min_speed_rad_s;
  } else {
    e.engine_speed_rad_s = e.engine_power_W / e.engine_torque_Nm;
    if (e.engine_speed_rad_s < cal.engine_min_speed_rad_s) {
      e.engine_speed_rad_s = cal.engine_min_speed_rad_s;
    }
  }
  e.bsfc_g_per_kWh = bsfc_g_per_kWh(bsfc, e.engine_speed_rad_s, e.engine_torque_Nm);
  e.engine_efficiency = engine_efficiency(cal, e.bsfc_g_per_kWh);         // Eq. 2.57
  e.overall_efficiency = e.engine_efficiency * e.drivetrain_efficiency;  // Eq. 2.54
  e.fuel_economy_mpg = cal.fuel_economy_unit_factor * e.overall_efficiency * cal.wheel_radius_m *
                       cal.fuel_density_kg_m3 * cal.fuel_lhv_kWh_per_g /
                       (Real(2) * wheel_torque);  // Eq. 2.53
  e.fuel_rate_g_s = fuel_rate_g_s(e.bsfc_g_per_kWh, e.engine_power_W);  // Eq. 2.56

  e.constraint_g[0] = e.engine_torque_Nm - wot_torque_Nm(cal, e.engine_speed_rad_s);  // Eq. 3.7
  e.constraint_g[1] = cal.engine_min_speed_rad_s - e.engine_speed_rad_s;             // Eq. 3.8
  e.constraint_g[2] = e.engine_speed_rad_s - cal.engine_max_speed_rad_s;             // Eq. 3.8
  e.constraint_g[3] = -alpha_m;                                                       // Eq. 3.9
  e.constraint_g[4] = alpha_m - Real(1);                                              // Eq. 3.9
  // Eq. 3.10 as Appendix A codes it (not Πe(α̂m) − Πe(α̂m*); see docs/thesis-notes.md).
  const Real psi = e.psi, c = Real(1) - eta_s * eta_f, d = alpha_m - c;
  e.constraint_h = -(psi * psi) * (d * d) + psi * d + psi * psi * c * c + psi * c;
  return e;
}

/// objFun(v_x, v̇_x, α̂m): the same from vehicle speed and acceleration, with the wheel torque
/// of Eq. 2.7 and the gear of Table 3-7.
template <typename Real>
Evaluation<Real> evaluate(const Calibration<Real>& cal, const BsfcPolynomial<Real>& bsfc,
                          Real vehicle_speed_m_s, Real vehicle_accel_m_s2, Real alpha_m) {
  return evaluate_at_wheel(cal, bsfc, wheel_speed_rad_s(cal, vehicle_speed_m_s),
                           wheel_torque_Nm(cal, vehicle_speed_m_s, vehicle_accel_m_s2),
                           gear_ratio(cal, gear_for_speed(cal, vehicle_speed_m_s)), alpha_m);
}

/// Convenience overload that expands the BSFC polynomial on each call (~10 flops more).
template <typename Real>
Evaluation<Real> evaluate(const Calibration<Real>& cal, Real vehicle_speed_m_s,
                          Real vehicle_accel_m_s2, Real alpha_m) {
  return evaluate(cal, scaled_bsfc_polynomial(cal), vehicle_speed_m_s, vehicle_accel_m_s2,
                  alpha_m);
}

}  // namespace hhv::model
