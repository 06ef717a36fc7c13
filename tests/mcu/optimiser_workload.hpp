// The vector runner's workload for `optimise` records: the ECU's per-instant decision, the
// bounded search hhv::model::optimise (best feasible α̂m at v, dv/dt), default calibration.
#pragma once

#include "hhv/model/model.hpp"
#include "line_writer.hpp"
#include "vector_record.hpp"

namespace hhv::mcu {

/// Runs the optimiser for each `optimise` record and prints
/// `t_us optimise motor_displacement_ratio=… overall_efficiency=… conventional_efficiency=…
/// fuel_economy_mpg=… engine_speed_rad_s=… engine_torque_Nm=… evaluations=N`.
/// State: the calibration and its BSFC polynomial, built once.
template <typename Real>
class OptimiserWorkload {
 public:
  /// Builds the default calibration and its BSFC polynomial. Costs ~10 flops.
  OptimiserWorkload() noexcept : bsfc_(hhv::model::scaled_bsfc_polynomial(calibration_)) {}

  /// The optimiser's choice at the record's point. Costs 1 + coarse_points + golden_iterations
  /// + 2 model evaluations (27 with the default settings); out of line for the disassembly.
  [[gnu::noinline]] hhv::model::Choice<Real> evaluate(const Record<Real>& record) const noexcept {
    return hhv::model::optimise(calibration_, bsfc_, record.vehicle_speed_m_s,
                                record.vehicle_accel_m_s2);
  }

  /// Appends the record's output line (without its end) to `out`. Costs O(1).
  void print(const Record<Real>& record, const hhv::model::Choice<Real>& c,
             LineWriter& out) const noexcept {
    out.integer(record.t_us)
        .text(" optimise motor_displacement_ratio=").real(c.motor_displacement_ratio)
        .text(" overall_efficiency=").real(c.at_choice.overall_efficiency)
        .text(" conventional_efficiency=").real(c.conventional.overall_efficiency)
        .text(" fuel_economy_mpg=").real(c.at_choice.fuel_economy_mpg)
        .text(" engine_speed_rad_s=").real(c.at_choice.engine_speed_rad_s)
        .text(" engine_torque_Nm=").real(c.at_choice.engine_torque_Nm)
        .text(" evaluations=").integer(static_cast<unsigned>(c.evaluations));
  }

 private:
  hhv::model::Calibration<Real> calibration_{};
  hhv::model::BsfcPolynomial<Real> bsfc_;
};

}  // namespace hhv::mcu
