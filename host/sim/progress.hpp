// Progress of a long run on a terminal: one self-overwriting stderr line, drawn only when
// stderr is a TTY and at most five times a second, erased when the run ends.
#pragma once
#include <cstdint>
#include <string>

namespace hhv::sim {

/// Shows "label: 42% (t = 321.0 s of 765.0 s)" on stderr while a run goes on.
class Progress {
 public:
  /// `enabled` false (or stderr not a TTY) makes every call a no-op.
  Progress(std::string label, double total_s, bool enabled = true);
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress();

  /// Reports simulation time `t_s`; redraws if 0.2 s of wall time passed since the last draw.
  void update(double t_s);

 private:
  std::string label_;
  double total_s_;
  bool active_;
  std::int64_t last_draw_ns_ = 0;
  bool drawn_ = false;
};

}  // namespace hhv::sim
