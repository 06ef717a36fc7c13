// The vector runner's workload for `eval` records: the thesis' objective (hhv::model::evaluate,
// Appendix A objFun) at (v, dv/dt, α̂m) with the default Ranger 1997 calibration.
#pragma once

#include "hhv/model/model.hpp"
#include "line_writer.hpp"
#include "vector_record.hpp"

namespace hhv::mcu {

/// Evaluates the model for each `eval` record and prints
/// `t_us eval overall_efficiency=… fuel_economy_mpg=… engine_speed_rad_s=… engine_torque_Nm=…
/// drivetrain_efficiency=… engine_efficiency=… g=g1,g2,g3,g4,g5 h=… complex=0|1`.
/// State: the calibration and its expanded BSFC polynomial, built once (a few hundred bytes).
template <typename Real>
class ModelWorkload {
 public:
  /// Builds the default calibration and its BSFC polynomial. Costs ~10 flops.
  ModelWorkload() noexcept : bsfc_(hhv::model::scaled_bsfc_polynomial(calibration_)) {}

  /// objFun at the record's point. Costs one model evaluation (4 exp/sqrt pairs, ~80 flops).
  /// Kept out of line so the image's disassembly shows the model's own code (the tests check
  /// it uses the FPU and no double-precision helpers).
  [[gnu::noinline]] hhv::model::Evaluation<Real> evaluate(const Record<Real>& record) const noexcept {
    return hhv::model::evaluate(calibration_, bsfc_, record.vehicle_speed_m_s,
                                record.vehicle_accel_m_s2, record.motor_displacement_ratio);
  }

  /// Appends the record's output line (without its end) to `out`. Costs O(1).
  void print(const Record<Real>& record, const hhv::model::Evaluation<Real>& e,
             LineWriter& out) const noexcept {
    out.integer(record.t_us)
        .text(" eval overall_efficiency=").real(e.overall_efficiency)
        .text(" fuel_economy_mpg=").real(e.fuel_economy_mpg)
        .text(" engine_speed_rad_s=").real(e.engine_speed_rad_s)
        .text(" engine_torque_Nm=").real(e.engine_torque_Nm)
        .text(" drivetrain_efficiency=").real(e.drivetrain_efficiency)
        .text(" engine_efficiency=").real(e.engine_efficiency)
        .text(" g=");
    for (int i = 0; i < 5; ++i) {
      if (i != 0) out.text(",");
      out.real(e.constraint_g[i]);
    }
    out.text(" h=").real(e.constraint_h).text(" complex=").text(e.complex_in_matlab ? "1" : "0");
  }

 private:
  hhv::model::Calibration<Real> calibration_{};
  hhv::model::BsfcPolynomial<Real> bsfc_;
};

}  // namespace hhv::mcu
