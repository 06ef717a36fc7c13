// The engine: wide-open-throttle torque limit (Eqs. 2.45–2.50), the BSFC map with the thesis'
// input scaling (Eqs. 2.58, 3.1–3.2) and engine efficiency (Eq. 2.57). Pure functions, O(1).
#pragma once

#include "calibration.hpp"

namespace hhv::model {

/// Maximum available brake power at an engine speed (Eq. 2.48, a1 = a2 = a3 = 1 in Eq. 2.47).
/// Returns W.
template <typename Real>
Real wot_power_W(const Calibration<Real>& cal, Real engine_speed_rad_s) {
  const Real w_hat = engine_speed_rad_s / cal.engine_speed_at_max_power_rad_s;  // Eq. 2.45
  return cal.engine_max_power_W * (w_hat + w_hat * w_hat - w_hat * w_hat * w_hat);  // Eq. 2.48
}

/// Maximum available engine torque, the WOT line (Eq. 2.49):
/// T'e = Πmax/ωo + Πmax ωe/ωo² − Πmax ωe²/ωo³. Returns N·m.
template <typename Real>
Real wot_torque_Nm(const Calibration<Real>& cal, Real engine_speed_rad_s) {
  const Real p = cal.engine_max_power_W;
  const Real wo = cal.engine_speed_at_max_power_rad_s;
  const Real w = engine_speed_rad_s;
  return p / wo + p * w / (wo * wo) - p * w * w / (wo * wo * wo);  // Eq. 2.49
}

/// The six coefficients of the BSFC polynomial in the unscaled inputs (ωe in rad/s, Te in N·m)
/// after substituting Eq. 3.2 into Eq. 3.1 — the expansion Appendix A writes out as K_1…K_6.
template <typename Real>
struct BsfcPolynomial {
  Real k[6];
};

/// Expands Eq. 3.1 with ω* = ω/s and T* = G (T − T0) (Eq. 3.2) into a polynomial in ω and T.
/// With s = 10, G = 3, T0 = 100 this reproduces Appendix A's K_1…K_6 exactly.
template <typename Real>
BsfcPolynomial<Real> scaled_bsfc_polynomial(const Calibration<Real>& cal) {
  const Real s = cal.bsfc_speed_divisor, G = cal.bsfc_torque_gain, T0 = cal.bsfc_torque_offset_Nm;
  BsfcPolynomial<Real> p{};
  p.k[0] = cal.bsfc_k1 - G * T0 * cal.bsfc_k3 + G * G * T0 * T0 * cal.bsfc_k6;
  p.k[1] = cal.bsfc_k2 / s - G * T0 * cal.bsfc_k5 / s;
  p.k[2] = G * cal.bsfc_k3 - Real(2) * G * G * T0 * cal.bsfc_k6;
  p.k[3] = cal.bsfc_k4 / (s * s);
  p.k[4] = cal.bsfc_k5 * G / s;
  p.k[5] = cal.bsfc_k6 * G * G;
  return p;
}

/// Brake specific fuel consumption ge(ωe, Te) (Eqs. 2.58, 3.1–3.2). Returns g/kWh.
template <typename Real>
Real bsfc_g_per_kWh(const BsfcPolynomial<Real>& p, Real engine_speed_rad_s, Real engine_torque_Nm) {
  const Real w = engine_speed_rad_s, t = engine_torque_Nm;
  return p.k[0] + p.k[1] * w + p.k[2] * t + p.k[3] * w * w + p.k[4] * w * t + p.k[5] * t * t;
}

/// Engine efficiency ηe = 1 / (ge ΔHc) (Eq. 2.57), with ge in g/kWh and ΔHc in kWh/g.
template <typename Real>
Real engine_efficiency(const Calibration<Real>& cal, Real bsfc_g_per_kWh_value) {
  return Real(1) / (bsfc_g_per_kWh_value * cal.fuel_lhv_kWh_per_g);  // Eq. 2.57
}

/// Fuel mass flow ṁf = ge Πe (Eq. 2.56). Returns g/s for a brake power in W.
template <typename Real>
Real fuel_rate_g_s(Real bsfc_g_per_kWh_value, Real engine_power_W) {
  return bsfc_g_per_kWh_value * engine_power_W / Real(3.6e6);  // Eq. 2.56, 1 kWh = 3.6e6 J
}

}  // namespace hhv::model
