// libFuzzer target: the plant's receiving side (hhv::plant::CommandLink). Any frames (any ID,
// DLC, payload, good or bad E2E) at any control steps must give a finite α̂m in [0, 1] per step.
//
// Input script (FuzzInput reads zeros past the end), one record after another:
//   op byte: bit 0 = 1 → next control step (bit 1: jump by the next 2 bytes instead of 1);
//            else a frame: selector byte (even: ECU_COMMAND, odd: ECU_STATUS; ≥ 0xF0: next
//            2 bytes & 0x7FF as the ID), DLC byte, 8 payload bytes; bit 1 → the next alive
//            counter, bit 2 → a good CRC, bit 3 → CmdStepEcho = the current step (low 16 bits).
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz_input.hpp"
#include "hhv/can/e2e.hpp"
#include "hhv/can/messages.hpp"
#include "plant/command_link.hpp"

using hhv_fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hhv_fuzz::FuzzInput in(data, size);
  hhv::plant::CommandLink link(3);
  std::uint64_t step = 0;
  std::uint8_t counters[2] = {};
  hhv::plant::CommandLinkCounters before{};
  while (in.more()) {
    const std::uint8_t op = in.u8();
    if ((op & 1U) != 0U) {
      step += ((op & 2U) != 0U) ? in.le(2) : 1U;
      const hhv::plant::CommandDecision d = link.decide(step);
      require(std::isfinite(d.alpha_m) && d.alpha_m >= 0.0 && d.alpha_m <= 1.0);
      require(!(d.timed_out && d.fresh));
      if (d.timed_out) require(d.alpha_m == 0.0);
      continue;
    }
    const std::uint8_t selector = in.u8();
    hhv::can::Frame f{};
    const bool command = (selector & 1U) == 0U;
    f.id = selector >= 0xF0U ? static_cast<std::uint32_t>(in.le(2) & 0x7FFU)
                             : (command ? hhv::can::ids::kEcuCommand : hhv::can::ids::kEcuStatus);
    f.dlc = in.u8();
    for (auto& b : f.data) b = in.u8();
    if (f.dlc == 8U && selector < 0xF0U) {
      const std::uint16_t data_id =
          command ? hhv::can::data_ids::kEcuCommand : hhv::can::data_ids::kEcuStatus;
      if (command && (op & 8U) != 0U) {  // CmdStepEcho: bits 32..47
        f.data[4] = static_cast<std::uint8_t>(step & 0xFFU);
        f.data[5] = static_cast<std::uint8_t>((step >> 8U) & 0xFFU);
      }
      std::uint8_t& c = counters[command ? 0 : 1];
      if ((op & 2U) != 0U) {
        f.data[hhv::can::kE2eCounterByte] =
            static_cast<std::uint8_t>((f.data[hhv::can::kE2eCounterByte] & 0xF0U) | c);
        c = hhv::can::e2e::next_counter(c);
      }
      if ((op & 4U) != 0U) f.data[hhv::can::kE2eCrcByte] = hhv::can::e2e::crc_of(f, data_id);
    }
    link.on_frame(f, step);
    const hhv::plant::CommandLinkCounters& now = link.counters();
    require(now.commands_accepted >= before.commands_accepted &&
            now.crc_errors >= before.crc_errors && now.dlc_errors >= before.dlc_errors &&
            now.range_errors >= before.range_errors && now.ignored_frames >= before.ignored_frames);
    before = now;
  }
  return 0;
}
