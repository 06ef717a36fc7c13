// Unit tests of the model library at hand-computed points: road load, gears, WOT, BSFC
// scaling, unit efficiencies and their floor, drivetrain relations, objFun and fzero.
#include <gtest/gtest.h>

#include <cmath>

#include "hhv/model/model.hpp"

using namespace hhv::model;

namespace {
const Calibration<double> cal{};
const BsfcPolynomial<double> bsfc = scaled_bsfc_polynomial(cal);
}  // namespace

TEST(RoadLoad, WheelTorqueEq27AtHandComputedPoints) {
  // Standstill: only rolling resistance, ½ m g r Cr = 0.5·1347.1·9.81·0.305·0.01.
  EXPECT_NEAR(wheel_torque_Nm(cal, 0.0, 0.0), 0.5 * 1347.1 * 9.81 * 0.305 * 0.01, 1e-12);
  EXPECT_NEAR(wheel_torque_Nm(cal, 0.0, 0.0), 20.15295, 1e-5);
  // v = 10 m/s, a = 1 m/s²: (½ m r² + J) a/r + ¼ ρ Cd Ad r³ (v/r)² + ½ m g r Cr = 275.55366…
  EXPECT_NEAR(wheel_torque_Nm(cal, 10.0, 1.0), 275.5536635947, 1e-9);
  EXPECT_NEAR(wheel_speed_rad_s(cal, 6.1), 20.0, 1e-12);
  // Eq. 2.7 is Eq. 2.1 per wheel: 2 Tw / r = m a + Fd + Fr (+ the wheels' J a / r²).
  const double v = 20, a = 0.5;
  EXPECT_NEAR(2 * wheel_torque_Nm(cal, v, a) / cal.wheel_radius_m,
              cal.vehicle_mass_kg * a + aerodynamic_drag_N(cal, v) + rolling_resistance_N(cal) +
                  2 * cal.wheel_inertia_kg_m2 * a / (cal.wheel_radius_m * cal.wheel_radius_m),
              1e-9);
}

TEST(GearSchedule, Table37Boundaries) {
  EXPECT_EQ(gear_for_speed(cal, 0.0), 1);
  EXPECT_EQ(gear_for_speed(cal, 4.47), 1);
  EXPECT_EQ(gear_for_speed(cal, 4.4700001), 2);
  EXPECT_EQ(gear_for_speed(cal, 8.49), 2);
  EXPECT_EQ(gear_for_speed(cal, 12.5), 3);
  EXPECT_EQ(gear_for_speed(cal, 17.5), 4);
  EXPECT_EQ(gear_for_speed(cal, 17.5000001), 5);
  EXPECT_EQ(gear_for_speed(cal, std::nan("")), 5);
  EXPECT_DOUBLE_EQ(gear_ratio(cal, 1), 2.47);
  EXPECT_DOUBLE_EQ(gear_ratio(cal, 5), 0.75);
  EXPECT_DOUBLE_EQ(gear_ratio(cal, 9), 0.75);
}

TEST(Engine, WotLineEq249) {
  const double wo = cal.engine_speed_at_max_power_rad_s;
  // At ωo the torque is Πmax/ωo and the power Πmax (conditions 1–2 of Eq. 2.47).
  EXPECT_NEAR(wot_torque_Nm(cal, wo), 271.3239641606, 1e-9);
  EXPECT_NEAR(wot_power_W(cal, wo), cal.engine_max_power_W, 1e-9);
  // Peak torque at ωo/2: 1.25 Πmax/ωo.
  EXPECT_NEAR(wot_torque_Nm(cal, wo / 2), 339.1549552008, 1e-9);
  // dΠ/dω = 0 at ωo.
  const double h = 1e-3;
  EXPECT_NEAR((wot_power_W(cal, wo + h) - wot_power_W(cal, wo - h)) / (2 * h), 0.0, 1e-3);
}

TEST(Engine, BsfcScalingReproducesAppendixACoefficients) {
  // Appendix A writes the expansion of Eqs. 3.1–3.2 out by hand.
  EXPECT_DOUBLE_EQ(bsfc.k[0], 437.0 - 300 * -0.46711 + 9 * 0.00053406 * 10000);
  EXPECT_DOUBLE_EQ(bsfc.k[1], -6.2646 / 10 - 30 * -0.0028646);
  EXPECT_DOUBLE_EQ(bsfc.k[2], 3 * -0.46711 - 9 * 200 * 0.00053406);
  EXPECT_DOUBLE_EQ(bsfc.k[3], 0.15043 / 100);
  EXPECT_DOUBLE_EQ(bsfc.k[4], -0.0028646 * 3 / 10);
  EXPECT_DOUBLE_EQ(bsfc.k[5], 0.00053406 * 9);
  // And equals Eq. 3.1 evaluated at the scaled inputs ω* = ω/10, T* = 3(T − 100).
  const double w = 250, t = 150, ws = w / 10, ts = 3 * (t - 100);
  const double eq31 = 437.0 - 6.2646 * ws - 0.46711 * ts + 0.15043 * ws * ws -
                      0.0028646 * ws * ts + 0.00053406 * ts * ts;
  EXPECT_NEAR(bsfc_g_per_kWh(bsfc, w, t), eq31, 1e-9);
  EXPECT_NEAR(engine_efficiency(cal, 300.0), 1.0 / (300.0 * 0.0122), 1e-15);
  EXPECT_NEAR(fuel_rate_g_s(250.0, 36000.0), 2.5, 1e-12);  // 250 g/kWh at 36 kW
}

TEST(HydraulicUnits, EfficienciesEq260AndFloor) {
  const double P = cal.working_pressure_Pa, mu = cal.fluid_viscosity_Pa_s;
  // Motor at ω2 = 500 rad/s, α̂m = 0.8, by hand.
  const double x = mu * 500 / (P * 18 * 0.8);
  const double expect_t = 1 - 0.17 * std::exp(-4.7755e8 * x) - 154.5243 * std::sqrt(x) -
                          1.27e7 / (P * 18 * 0.8);
  const auto t = torque_efficiency(cal.motor_torque, mu, 500.0, P, 18.0, 0.8, 0.65);
  EXPECT_NEAR(t.value, expect_t, 1e-12);
  EXPECT_FALSE(t.complex_in_matlab);
  const double expect_v = 1 - 1.047e-7 * P / (mu * 18 * 0.8 * 500) - 0.0066 * std::sqrt(P) / (18 * 0.8 * 500);
  EXPECT_NEAR(volumetric_efficiency(cal.motor_volumetric, mu, 500.0, P, 18.0, 0.8, 0.65), expect_v,
              1e-12);
  // The pump's extra −P/K3 term.
  const double pump_v = volumetric_efficiency(cal.pump_volumetric, mu, 500.0, P, 18.0, 0.8, 0.0);
  EXPECT_NEAR(pump_v, 1 - P / 1e9 - 1.047e-7 * P / (mu * 18 * 0.8 * 500) -
                          0.0033 * std::sqrt(P) / (18 * 0.8 * 500), 1e-12);
  // Tiny swashplate: the formulas go to −∞, the floor holds them at 0.65.
  EXPECT_DOUBLE_EQ(torque_efficiency(cal.motor_torque, mu, 500.0, P, 18.0, 1e-4, 0.65).value, 0.65);
  EXPECT_DOUBLE_EQ(volumetric_efficiency(cal.motor_volumetric, mu, 500.0, P, 18.0, 1e-4, 0.65), 0.65);
  // Negative argument of √: MATLAB would be complex unless the real part is floored.
  const auto neg = torque_efficiency(cal.pump_torque, mu, -1.0, P, 18.0, 0.5, 0.65);
  EXPECT_TRUE(neg.complex_in_matlab || neg.value == 0.65);
}

TEST(Drivetrain, RelationsAtAlphaZeroAreTheConventionalVehicle) {
  const double tw = 200, xi_t = 1.47;
  const double psi = cvt_torque_ratio(cal, tw);
  EXPECT_NEAR(psi, 2.31 * 3.55 * cal.working_pressure_Pa * cal.motor_max_displacement_m3_rad / 400.0,
              1e-12);
  // Eq. 2.40 with α̂m = 0 and ξa ξm ξ1 = 1 (Eq. 2.38): Te = 2 Tw / (Ξt ξd).
  EXPECT_NEAR(engine_torque_from_wheel(cal, tw, xi_t, psi, 0.9, 0.0), 2 * tw / (xi_t * 3.55), 1e-12);
  EXPECT_DOUBLE_EQ(drivetrain_efficiency(0.8, 0.7, psi, 0.0), 1.0);
  // Eq. 2.59 by hand.
  EXPECT_NEAR(drivetrain_efficiency(0.8, 0.7, 0.5, 0.6), 0.56 / (0.56 + 0.44 * 0.3), 1e-12);
  // Gear meshes and the gearbox conserve power (no losses in the mechanical path); the thesis'
  // sign conventions differ: Eq. 2.8 keeps the sign of T·ω, a mesh (Eq. 2.18) flips it.
  const Shaft<double> e{150.0, 300.0};
  const Shaft<double> s = gearbox_output(e, xi_t);
  EXPECT_NEAR(s.torque_Nm * s.speed_rad_s, e.torque_Nm * e.speed_rad_s, 1e-9);
  const Shaft<double> m = gear_mesh(s, 1.7);
  EXPECT_NEAR(m.torque_Nm * m.speed_rad_s, -s.torque_Nm * s.speed_rad_s, 1e-9);
  // Planetary power balance Ts ωs + Ta ωa + Tr ωr = 0 (Eq. 2.16) with Eqs. 2.14 and 2.17.
  double ta = 0, tr = 0;
  const double xa = 2.0, xr = 1.5, wa = 40, wr = 25;
  planetary_torques(s.torque_Nm, xa, xr, ta, tr);
  const double ws = planetary_sun_speed(wa, wr, xa, xr);
  EXPECT_NEAR(s.torque_Nm * ws + ta * wa + tr * wr, 0.0, 1e-9);
  // Eq. 2.30: the pump input that holds the pressure.
  EXPECT_NEAR(pump_control_input(cal, 10.0, 0.9),
              9.0 / (cal.pump_max_displacement_m3_rad * cal.working_pressure_Pa), 1e-12);
}

TEST(Objective, ConventionalVehicleByHand) {
  // v = 10 m/s, a = 0.5 m/s², α̂m = 0: 2nd gear … by the formulas of Appendix A.
  const double v = 10, a = 0.5;
  const auto e = evaluate(cal, bsfc, v, a, 0.0);
  const double tw = wheel_torque_Nm(cal, v, a), ww = v / 0.305, xi = 1.47;
  const double te = 2 * tw / (xi * 3.55), pe = 2 * ww * tw, we = pe / te;
  EXPECT_NEAR(e.engine_torque_Nm, te, 1e-9);
  EXPECT_NEAR(e.engine_speed_rad_s, we, 1e-9);  // = Ξt ξd ωw: kinematics agree at α̂m = 0
  EXPECT_NEAR(we, xi * 3.55 * ww, 1e-9);
  const double ge = bsfc_g_per_kWh(bsfc, we, te);
  EXPECT_NEAR(e.overall_efficiency, 1 / (ge * 0.0122), 1e-12);
  EXPECT_NEAR(e.fuel_economy_mpg, 8.4677e3 * e.overall_efficiency * 0.305 * 718.95 * 0.0122 / (2 * tw),
              1e-9);
  EXPECT_NEAR(e.constraint_g[0], te - wot_torque_Nm(cal, we), 1e-9);
  EXPECT_DOUBLE_EQ(e.constraint_h, 0.0);  // h(0) = 0 always
  EXPECT_TRUE(e.engine_feasible());
  // The unit factor is mile/gallon × kWh/g in SI, as derived.
  EXPECT_NEAR(cal.fuel_economy_unit_factor, 3.6e9 * 0.003785411784 / 1609.344, 0.05);
}

TEST(Objective, EngineSpeedClampsAtIdleAndDecelerationHasNoPower) {
  const auto stop = evaluate(cal, bsfc, 0.0, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(stop.engine_speed_rad_s, cal.engine_min_speed_rad_s);
  EXPECT_DOUBLE_EQ(stop.engine_power_W, 0.0);
  const auto brake = evaluate(cal, bsfc, 10.0, -2.0, 0.0);
  EXPECT_LT(brake.wheel_torque_Nm, 0.0);
  EXPECT_DOUBLE_EQ(brake.engine_torque_Nm, 0.0);
  EXPECT_DOUBLE_EQ(brake.engine_speed_rad_s, cal.engine_min_speed_rad_s);
  EXPECT_LT(brake.fuel_economy_mpg, 0.0);  // Appendix A's dmpg goes negative; the means keep it
}

TEST(Objective, EqualityConstraintIsTheExpandedPolynomial) {
  // Appendix A's h = −ψ²(α−c)² + ψ(α−c) + ψ²c² + ψc equals ψα(1 + 2ψc − ψα), c = 1 − ηsηf.
  for (double alpha : {0.1, 0.4, 0.77, 1.0}) {
    const auto e = evaluate(cal, bsfc, 15.0, 0.3, alpha);
    const double c = 1 - e.pump_volumetric_efficiency * e.motor_volumetric_efficiency *
                             e.pump_torque_efficiency * e.motor_torque_efficiency;
    const double psi = e.psi;
    EXPECT_NEAR(e.constraint_h, psi * alpha * (1 + 2 * psi * c - psi * alpha),
                1e-9 * (1 + std::fabs(e.constraint_h)));
  }
}

TEST(Fzero, FindsRootsLikeMatlab) {
  auto sq = [](double x) { return FzeroSample<double>{x * x - 2, true}; };
  const auto r = fzero(sq, 1.0);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.root, std::sqrt(2.0), 4e-16 * 4);
  auto lin = [](double x) { return FzeroSample<double>{x, true}; };
  EXPECT_EQ(fzero(lin, 0.0).root, 0.0);  // f(x0) == 0 returns x0 at once
  EXPECT_EQ(fzero(lin, 0.0).evaluations, 1);
  // The bracket search grows dx = x0/50 by √2 and probes x0 − dx first.
  const auto r2 = fzero(lin, 0.5);
  EXPECT_TRUE(r2.found);
  EXPECT_NEAR(r2.root, 0.0, 1e-15);
  // A NaN met while searching for a bracket aborts (MATLAB exitflag −3 → NaN root).
  auto holey = [](double x) { return FzeroSample<double>{x < 0.4 ? std::nan("") : 1.0, true}; };
  const auto r3 = fzero(holey, 0.5);
  EXPECT_FALSE(r3.found);
  EXPECT_TRUE(std::isnan(r3.root));
  auto complex_below = [](double x) { return FzeroSample<double>{x - 0.2, x >= 0.45}; };
  EXPECT_FALSE(fzero(complex_below, 0.5).found);
  // A function without a sign change stops after the evaluation budget, never hangs.
  auto positive = [](double x) { return FzeroSample<double>{1 + x * x, true}; };
  const auto r4 = fzero(positive, 0.5, 200);
  EXPECT_FALSE(r4.found);
  EXPECT_LE(r4.evaluations, 201);
}

TEST(Optimiser, NeverWorseThanConventionalAndFeasible) {
  for (double v : {2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0}) {
    for (double a : {0.0, 0.2, 0.5, 1.0, 2.0}) {
      const auto c = optimise(cal, bsfc, v, a);
      EXPECT_GE(c.motor_displacement_ratio, 0.0);
      EXPECT_LE(c.motor_displacement_ratio, 1.0);
      if (c.motor_displacement_ratio > 0) {
        EXPECT_TRUE(c.at_choice.engine_feasible()) << v << "," << a;
        if (c.conventional.engine_feasible()) {
          EXPECT_GT(c.at_choice.overall_efficiency, c.conventional.overall_efficiency);
        }
      }
    }
  }
}

TEST(Optimiser, MatchesDenseGridOverOperatingPoints) {
  // Over a sweep of (v, a), the bounded search's efficiency is never more than 1e-4 (relative)
  // below the best feasible point of a 20 001-point grid, and its α̂m is feasible.
  int worse = 0, points = 0;
  for (double v = 1.0; v <= 32.0; v += 1.5) {
    for (double a = 0.0; a <= 2.5; a += 0.25) {
      const auto c = optimise(cal, bsfc, v, a);
      double best = evaluate(cal, bsfc, v, a, 0.0).engine_feasible()
                        ? evaluate(cal, bsfc, v, a, 0.0).overall_efficiency
                        : -1.0;
      for (int i = 1; i <= 20000; ++i) {
        const auto e = evaluate(cal, bsfc, v, a, i / 20000.0);
        if (e.engine_feasible() && e.overall_efficiency > best) best = e.overall_efficiency;
      }
      ++points;
      if (best > 0 && c.at_choice.overall_efficiency < best * (1 - 1e-4)) {
        ++worse;
        ADD_FAILURE() << "v=" << v << " a=" << a << " search " << c.at_choice.overall_efficiency
                      << " grid " << best;
      }
    }
  }
  EXPECT_EQ(worse, 0) << "of " << points;
}
