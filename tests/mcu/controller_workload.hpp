// The vector runner's workload for `frame` and `step` records: the ECU controller
// (hhv::control::Controller, default calibration) fed recorded frames, stepped at recorded times.
#pragma once
#include <cstdint>

#include "hhv/control/controller.hpp"
#include "line_writer.hpp"
#include "vector_record.hpp"

namespace hhv::mcu {

/// What one controller step did: the frames it sent and its outputs.
template <typename Real>
struct ControllerStep {
  static constexpr int kMaxFrames = 4;  ///< the controller sends 2 per step; room for more
  hhv::can::Frame sent[kMaxFrames];
  int sent_count;
  hhv::control::Outputs<Real> outputs;
};

/// Owns one controller. `frame` records go to on_frame() and print
/// `t_us rx ID#DATA result=<FrameResult>`; `step` records run step() (timed) and print each sent
/// frame as `t_us tx ID#DATA`, then `t_us step state=… reason=… valid=0|1 command=… optimum=…
/// predicted_overall_efficiency=… evaluations=N`. State: the controller (a few hundred bytes
/// plus the model calibration) and a 4-frame transmit buffer; no heap.
template <typename Real>
class ControllerWorkload {
 public:
  /// Builds the controller with the default calibration and this workload's transmit hook.
  ControllerWorkload() noexcept
      : controller_(hhv::control::ControllerCalibration<Real>{},
                    hhv::control::PlatformHooks{this, &ControllerWorkload::transmit}) {}

  /// Whether the controller accepted its construction arguments. Costs O(1).
  hhv::control::ControllerStatus status() const noexcept { return controller_.status(); }

  /// Hands a received frame to the controller and prints the result line. Costs one
  /// on_frame() (CRC and decode) plus one write.
  void on_frame(const Record<Real>& record, LineWriter& out) noexcept {
    const hhv::control::FrameResult result = controller_.on_frame(record.frame, record.t_us);
    out.integer(record.t_us).text(" rx ").frame(record.frame).text(" result=")
        .text(hhv::control::to_string(result));
    out.flush_out();
  }

  /// One controller step at the record's time; what it sent and its outputs. Costs one step()
  /// (≈ 27 model evaluations when the CVT may engage). Out of line for the disassembly.
  [[gnu::noinline]] ControllerStep<Real> evaluate(const Record<Real>& record) noexcept {
    step_.sent_count = 0;
    controller_.step(record.t_us);
    step_.outputs = controller_.outputs();
    return step_;
  }

  /// Prints the sent frames (whole lines) and starts the step's line on `out` (without its
  /// end). Costs O(frames sent).
  void print(const Record<Real>& record, const ControllerStep<Real>& s,
             LineWriter& out) const noexcept {
    for (int i = 0; i < s.sent_count; ++i) {
      out.integer(record.t_us).text(" tx ").frame(s.sent[i]);
      out.flush_out();
    }
    const hhv::control::Outputs<Real>& o = s.outputs;
    out.integer(record.t_us)
        .text(" step state=").text(hhv::control::to_string(o.state))
        .text(" reason=").text(hhv::control::to_string(o.inactive_reason))
        .text(" valid=").text(o.command_valid ? "1" : "0")
        .text(" command=").real(o.motor_displacement_command)
        .text(" optimum=").real(o.optimum_motor_displacement)
        .text(" predicted_overall_efficiency=").real(o.predicted_overall_efficiency)
        .text(" evaluations=").integer(static_cast<unsigned>(o.model_evaluations));
  }

  /// Frames the transmit hook could not buffer (only grows).
  std::uint32_t dropped_frames() const noexcept { return dropped_frames_; }

 private:
  static bool transmit(void* user, const hhv::can::Frame& frame) noexcept {
    auto* self = static_cast<ControllerWorkload*>(user);
    if (self->step_.sent_count >= ControllerStep<Real>::kMaxFrames) {
      ++self->dropped_frames_;
      return false;
    }
    self->step_.sent[self->step_.sent_count++] = frame;
    return true;
  }

  ControllerStep<Real> step_{};
  hhv::control::Controller<Real> controller_;
  std::uint32_t dropped_frames_ = 0;
};

}  // namespace hhv::mcu
