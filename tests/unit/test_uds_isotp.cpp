// ISO-TP (hhv/uds/isotp.hpp): single frames, first/consecutive frames with our flow control,
// the tester's flow control (block size, STmin, wait, overflow), timeouts, bad sequence numbers.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "hhv/uds/isotp.hpp"

namespace {

namespace isotp = hhv::uds::isotp;
using Bytes = std::vector<std::uint8_t>;
constexpr std::uint32_t kRsp = 0x7E8;

struct Sink {
  std::vector<hhv::can::Frame> frames;
  bool refuse = false;
};

bool capture(void* user, const hhv::can::Frame& f) {
  auto* s = static_cast<Sink*>(user);
  if (s->refuse) return false;
  s->frames.push_back(f);
  return true;
}

bool rx(isotp::Link& l, const isotp::Timing& t, Bytes b, std::uint64_t now,
        isotp::Addressing a = isotp::Addressing::physical) {
  return isotp::rx_frame(l, t, b.data(), static_cast<std::uint8_t>(b.size()), a, now);
}

Bytes taken(isotp::Link& l) {
  std::uint8_t out[isotp::kMaxRxMessage] = {};
  isotp::Addressing a{};
  const std::uint16_t n = isotp::take_message(l, out, a);
  return Bytes(out, out + n);
}

Bytes bytes_of(const hhv::can::Frame& f) { return Bytes(f.data, f.data + f.dlc); }

}  // namespace

TEST(IsoTp, SingleFrameIsAMessageAtOnce) {
  isotp::Link l{};
  const isotp::Timing t{};
  EXPECT_TRUE(rx(l, t, {0x02, 0x3E, 0x00}, 0));
  EXPECT_EQ(taken(l), (Bytes{0x3E, 0x00}));
  // Padded frames work the same; SF_DL 0, SF_DL beyond the DLC and empty frames are ignored.
  EXPECT_TRUE(rx(l, t, {0x02, 0x10, 0x03, 0xCC, 0xCC, 0xCC, 0xCC, 0xCC}, 0));
  EXPECT_EQ(taken(l), (Bytes{0x10, 0x03}));
  EXPECT_FALSE(rx(l, t, {0x00, 0x3E}, 0));
  EXPECT_FALSE(rx(l, t, {0x05, 0x22, 0xF1}, 0));
  EXPECT_FALSE(rx(l, t, {}, 0));
  EXPECT_EQ(l.counters.rx_ignored, 3U);
  EXPECT_EQ(l.counters.rx_messages, 2U);
}

TEST(IsoTp, FirstFrameGetsFlowControlAndConsecutiveFramesComplete) {
  isotp::Link l{};
  const isotp::Timing t{};
  Sink s;
  // 9 bytes: FF with 6, CF with 3.
  EXPECT_FALSE(rx(l, t, {0x10, 0x09, 0x22, 0xF1, 0x95, 0xFD, 0x00, 0xFD}, 0));
  ASSERT_TRUE(isotp::poll(l, t, kRsp, 0, &capture, &s));
  ASSERT_EQ(s.frames.size(), 1U);
  EXPECT_EQ(s.frames[0].id, kRsp);
  EXPECT_EQ(bytes_of(s.frames[0]), (Bytes{0x30, 0x00, 0x0A, 0xCC, 0xCC, 0xCC, 0xCC, 0xCC}));
  EXPECT_TRUE(rx(l, t, {0x21, 0x01, 0xFD, 0x02}, 10000));
  EXPECT_EQ(taken(l), (Bytes{0x22, 0xF1, 0x95, 0xFD, 0x00, 0xFD, 0x01, 0xFD, 0x02}));
}

TEST(IsoTp, OurBlockSizeAsksForFlowControlEveryBlock) {
  isotp::Link l{};
  isotp::Timing t{};
  t.block_size = 2;
  Sink s;
  Bytes ff = {0x10, 40};
  for (int i = 0; i < 6; ++i) ff.push_back(std::uint8_t(i));
  rx(l, t, ff, 0);
  isotp::poll(l, t, kRsp, 0, &capture, &s);
  std::uint8_t next = 6;
  for (std::uint8_t sn = 1; sn <= 5; ++sn) {
    Bytes cf = {std::uint8_t(0x20 | sn)};
    for (int i = 0; i < 7; ++i) cf.push_back(next++);
    const bool done = rx(l, t, cf, sn * 10000U);
    if (sn % 2 == 0 && sn < 5) {
      EXPECT_TRUE(l.fc_pending) << int(sn);
      // A CF before our FC went out is ignored (the tester must wait for it).
      EXPECT_FALSE(rx(l, t, {std::uint8_t(0x20 | (sn + 1)), 0, 0, 0, 0, 0, 0, 0}, 0));
      isotp::poll(l, t, kRsp, sn * 10000U, &capture, &s);
    }
    EXPECT_EQ(done, sn == 5);
  }
  EXPECT_EQ(s.frames.size(), 3U);  // after the FF and after CFs 2 and 4
  const Bytes m = taken(l);
  ASSERT_EQ(m.size(), 40U);
  for (std::size_t i = 0; i < m.size(); ++i) EXPECT_EQ(m[i], i);
}

TEST(IsoTp, WrongSequenceNumberAbortsTheReception) {
  isotp::Link l{};
  const isotp::Timing t{};
  Sink s;
  rx(l, t, {0x10, 0x0A, 1, 2, 3, 4, 5, 6}, 0);
  isotp::poll(l, t, kRsp, 0, &capture, &s);
  EXPECT_FALSE(rx(l, t, {0x22, 7, 8, 9, 10}, 0));  // SN 2, 1 expected
  EXPECT_EQ(l.counters.rx_wrong_sn, 1U);
  EXPECT_FALSE(l.receiving);
  EXPECT_FALSE(rx(l, t, {0x21, 7, 8, 9, 10}, 0));  // no reception any more: ignored
  EXPECT_EQ(l.counters.rx_ignored, 1U);
  EXPECT_FALSE(l.message_ready);
}

TEST(IsoTp, TooLongAFirstFrameGetsOverflow) {
  isotp::Link l{};
  const isotp::Timing t{};
  Sink s;
  rx(l, t, {0x10 | ((isotp::kMaxRxMessage + 1) >> 8), (isotp::kMaxRxMessage + 1) & 0xFF, 0, 0, 0, 0, 0, 0}, 0);
  ASSERT_TRUE(isotp::poll(l, t, kRsp, 0, &capture, &s));
  EXPECT_EQ(s.frames.at(0).data[0], 0x32);  // FC overflow
  EXPECT_EQ(l.counters.rx_overflows, 1U);
  EXPECT_FALSE(l.receiving);
  // The 32-bit FF_DL escape (CAN FD sizes) too; an FF that does not fill its frame is ignored.
  rx(l, t, {0x10, 0x00, 0x00, 0x01, 0x00, 0x00, 0, 0}, 0);
  EXPECT_EQ(l.counters.rx_overflows, 2U);
  isotp::poll(l, t, kRsp, 0, &capture, &s);
  rx(l, t, {0x10, 0x09, 1, 2}, 0);
  rx(l, t, {0x10, 0x05, 1, 2, 3, 4, 5, 6}, 0);  // FF_DL < 8 fits a single frame
  EXPECT_EQ(l.counters.rx_ignored, 2U);
}

TEST(IsoTp, ConsecutiveFrameTimeoutEndsTheReception) {
  isotp::Link l{};
  const isotp::Timing t{};
  Sink s;
  rx(l, t, {0x10, 0x0A, 1, 2, 3, 4, 5, 6}, 0);
  isotp::poll(l, t, kRsp, 0, &capture, &s);
  isotp::poll(l, t, kRsp, t.n_cr_us, &capture, &s);
  EXPECT_TRUE(l.receiving);  // exactly N_Cr: still waiting
  isotp::poll(l, t, kRsp, t.n_cr_us + 10000, &capture, &s);
  EXPECT_FALSE(l.receiving);
  EXPECT_EQ(l.counters.rx_timeouts, 1U);
}

TEST(IsoTp, FunctionalAddressingTakesSingleFramesOnly) {
  isotp::Link l{};
  const isotp::Timing t{};
  EXPECT_FALSE(rx(l, t, {0x10, 0x09, 1, 2, 3, 4, 5, 6}, 0, isotp::Addressing::functional));
  EXPECT_FALSE(l.receiving);
  EXPECT_FALSE(l.fc_pending);
  EXPECT_TRUE(rx(l, t, {0x02, 0x3E, 0x80}, 0, isotp::Addressing::functional));
  EXPECT_EQ(l.message_addressing, isotp::Addressing::functional);
}

TEST(IsoTp, ANewFirstFrameReplacesTheReceptionAndBusySlotsDrop) {
  isotp::Link l{};
  const isotp::Timing t{};
  rx(l, t, {0x10, 0x09, 1, 2, 3, 4, 5, 6}, 0);
  rx(l, t, {0x02, 0x3E, 0x00}, 0);
  EXPECT_EQ(l.counters.rx_interrupted, 1U);
  EXPECT_FALSE(rx(l, t, {0x02, 0x3E, 0x00}, 0));  // the first not taken yet
  EXPECT_EQ(l.counters.rx_busy_drops, 1U);
}

TEST(IsoTp, SendsASingleFramePadded) {
  isotp::Link l{};
  const isotp::Timing t{};
  Sink s;
  const std::uint8_t m[] = {0x7E, 0x00};
  ASSERT_TRUE(isotp::start_tx(l, m, 2));
  EXPECT_FALSE(isotp::start_tx(l, m, 2));  // one at a time
  ASSERT_TRUE(isotp::poll(l, t, kRsp, 0, &capture, &s));
  EXPECT_EQ(bytes_of(s.frames.at(0)), (Bytes{0x02, 0x7E, 0x00, 0xCC, 0xCC, 0xCC, 0xCC, 0xCC}));
  EXPECT_TRUE(isotp::tx_idle(l));
  EXPECT_FALSE(isotp::start_tx(l, m, 0));
  EXPECT_FALSE(isotp::start_tx(l, m, isotp::kMaxTxMessage + 1));
}

TEST(IsoTp, MultiFrameResponseFollowsTheTestersBlockSizeAndStMin) {
  isotp::Link l{};
  const isotp::Timing t{};
  Sink s;
  std::uint8_t m[30];
  for (int i = 0; i < 30; ++i) m[i] = std::uint8_t(100 + i);
  ASSERT_TRUE(isotp::start_tx(l, m, 30));  // FF 6 + CF 7 + 7 + 7 + 3
  std::uint64_t now = 0;
  ASSERT_TRUE(isotp::poll(l, t, kRsp, now, &capture, &s));
  EXPECT_EQ(bytes_of(s.frames[0]), (Bytes{0x10, 30, 100, 101, 102, 103, 104, 105}));
  EXPECT_FALSE(isotp::poll(l, t, kRsp, now += 10000, &capture, &s));  // waits for FC
  rx(l, t, {0x30, 0x02, 20}, now);  // BS 2, STmin 20 ms
  EXPECT_TRUE(isotp::poll(l, t, kRsp, now, &capture, &s));            // CF 1 at once
  EXPECT_FALSE(isotp::poll(l, t, kRsp, now += 10000, &capture, &s));  // 10 ms < STmin
  EXPECT_TRUE(isotp::poll(l, t, kRsp, now += 10000, &capture, &s));   // CF 2, end of block
  EXPECT_FALSE(isotp::poll(l, t, kRsp, now += 30000, &capture, &s));  // waits for FC
  rx(l, t, {0x31, 0x00, 0x00}, now);  // WAIT
  EXPECT_EQ(l.counters.tx_waits, 1U);
  rx(l, t, {0x30, 0x00, 0xF5}, now);  // BS 0, STmin 500 µs
  EXPECT_TRUE(isotp::poll(l, t, kRsp, now += 10000, &capture, &s));
  EXPECT_TRUE(isotp::poll(l, t, kRsp, now += 10000, &capture, &s));
  EXPECT_TRUE(isotp::tx_idle(l));
  ASSERT_EQ(s.frames.size(), 5U);
  EXPECT_EQ(bytes_of(s.frames[1]), (Bytes{0x21, 106, 107, 108, 109, 110, 111, 112}));
  EXPECT_EQ(bytes_of(s.frames[2]), (Bytes{0x22, 113, 114, 115, 116, 117, 118, 119}));
  EXPECT_EQ(bytes_of(s.frames[3]), (Bytes{0x23, 120, 121, 122, 123, 124, 125, 126}));
  EXPECT_EQ(bytes_of(s.frames[4]), (Bytes{0x24, 127, 128, 129, 0xCC, 0xCC, 0xCC, 0xCC}));
  EXPECT_EQ(l.counters.tx_messages, 1U);
}

TEST(IsoTp, NoFlowControlEndsTheTransmissionAfterNBs) {
  isotp::Link l{};
  const isotp::Timing t{};
  Sink s;
  std::uint8_t m[20] = {};
  isotp::start_tx(l, m, 20);
  isotp::poll(l, t, kRsp, 0, &capture, &s);
  isotp::poll(l, t, kRsp, t.n_bs_us + 1, &capture, &s);
  EXPECT_TRUE(isotp::tx_idle(l));
  EXPECT_EQ(l.counters.tx_timeouts, 1U);
  // FC overflow from the tester, or a reserved flow status, ends it too.
  isotp::start_tx(l, m, 20);
  isotp::poll(l, t, kRsp, 0, &capture, &s);
  rx(l, t, {0x32, 0, 0}, 0);
  EXPECT_TRUE(isotp::tx_idle(l));
  isotp::start_tx(l, m, 20);
  isotp::poll(l, t, kRsp, 0, &capture, &s);
  rx(l, t, {0x37, 0, 0}, 0);
  EXPECT_TRUE(isotp::tx_idle(l));
  EXPECT_EQ(l.counters.tx_aborted, 2U);
  // A flow control nobody waits for is ignored.
  rx(l, t, {0x30, 0, 0}, 0);
  EXPECT_EQ(l.counters.rx_ignored, 1U);
}

TEST(IsoTp, AFrameTheBusRefusesIsRetriedUntilNAs) {
  isotp::Link l{};
  const isotp::Timing t{};
  Sink s;
  s.refuse = true;
  const std::uint8_t m[] = {0x50, 0x01};
  isotp::start_tx(l, m, 2);
  EXPECT_FALSE(isotp::poll(l, t, kRsp, 0, &capture, &s));
  EXPECT_FALSE(isotp::poll(l, t, kRsp, t.n_as_us, &capture, &s));
  EXPECT_FALSE(isotp::tx_idle(l));  // still retrying
  s.refuse = false;
  EXPECT_TRUE(isotp::poll(l, t, kRsp, t.n_as_us, &capture, &s));  // it got out in time
  s.refuse = true;
  isotp::start_tx(l, m, 2);
  isotp::poll(l, t, kRsp, 0, &capture, &s);
  isotp::poll(l, t, kRsp, t.n_as_us + 1, &capture, &s);
  EXPECT_TRUE(isotp::tx_idle(l));
  EXPECT_EQ(l.counters.tx_timeouts, 1U);
}

TEST(IsoTp, StMinEncoding) {
  EXPECT_EQ(isotp::st_min_us(0x00), 0U);
  EXPECT_EQ(isotp::st_min_us(0x7F), 127000U);
  EXPECT_EQ(isotp::st_min_us(0xF1), 100U);
  EXPECT_EQ(isotp::st_min_us(0xF9), 900U);
  EXPECT_EQ(isotp::st_min_us(0x80), 127000U);  // reserved
  EXPECT_EQ(isotp::st_min_us(0xFA), 127000U);
}
