// A Bus decorator that writes every frame it sends or receives to a candump log, so a trace of
// one node shows the whole bus as that node sees it. Same interface as the bus it wraps.
#pragma once
#include <functional>

#include "can/bus.hpp"
#include "can/candump_log.hpp"

namespace hhv::can {

/// Wraps `inner` (not owned; must outlive this). Sent frames are stamped with `clock()`,
/// received ones with their receive timestamp.
class TracingBus final : public Bus {
 public:
  TracingBus(Bus& inner, CandumpLogWriter& log, std::function<std::uint64_t()> clock)
      : inner_(inner), log_(log), clock_(std::move(clock)) {}

  bool send(const Frame& frame) override {
    const bool ok = inner_.send(frame);
    if (ok) log_.write(clock_(), frame);
    return ok;
  }
  std::optional<ReceivedFrame> receive(std::chrono::microseconds timeout) override {
    auto received = inner_.receive(timeout);
    if (received) log_.write(received->timestamp_us, received->frame, received->error_frame);
    return received;
  }
  void shutdown() override { inner_.shutdown(); }
  BusCounters counters() const override { return inner_.counters(); }
  std::string interface_name() const override { return inner_.interface_name(); }

 private:
  Bus& inner_;
  CandumpLogWriter& log_;
  std::function<std::uint64_t()> clock_;
};

}  // namespace hhv::can
