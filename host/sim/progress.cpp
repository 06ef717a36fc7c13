// The terminal progress line: isatty(stderr) decides, a monotonic clock rate-limits redraws.
#include "sim/progress.hpp"

#include <unistd.h>

#include <cstdio>

#include "sim/realtime.hpp"

namespace hhv::sim {

Progress::Progress(std::string label, double total_s, bool enabled)
    : label_(std::move(label)), total_s_(total_s), active_(enabled && ::isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() {
  if (active_ && drawn_) std::fprintf(stderr, "\r\033[K");
}

void Progress::update(double t_s) {
  if (!active_) return;
  const std::int64_t now = monotonic_ns();
  if (drawn_ && now - last_draw_ns_ < 200000000) return;
  last_draw_ns_ = now;
  drawn_ = true;
  const double pct = total_s_ > 0.0 ? 100.0 * t_s / total_s_ : 100.0;
  std::fprintf(stderr, "\r\033[K%s: %3.0f%% (t = %.1f s of %.1f s)", label_.c_str(), pct, t_s,
               total_s_);
  std::fflush(stderr);
}

}  // namespace hhv::sim
