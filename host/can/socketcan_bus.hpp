// A Linux SocketCAN transport: a raw CAN socket bound to one interface, kernel filters on the
// DBC's identifiers, receive timestamps, non-blocking I/O with poll, error frames counted.
#pragma once
#include <array>
#include <cstdint>
#include <string>

#include "can/bus.hpp"

namespace hhv::can {

/// How a SocketCanBus is opened.
struct SocketCanOptions {
  /// Receive only the DBC's identifiers (hhv::can::kMessages, the XCP and UDS IDs) — kernel
  /// CAN_RAW_FILTER.
  bool filter_dbc_ids = true;
  /// Receive error frames (CAN_RAW_ERR_FILTER = CAN_ERR_MASK); they are reported and counted.
  bool receive_error_frames = true;
  /// How long send() waits for room in a full transmit queue before it drops the frame.
  std::uint32_t send_timeout_us = 10000;
};

/// A raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) on `interface`, closed by the destructor.
/// Receive timestamps come from the kernel (SO_TIMESTAMP, wall clock, microseconds); frames
/// dropped by the kernel's receive queue are counted through SO_RXQ_OVFL. Frames are read up to
/// 16 at a time (recvmmsg) and handed out one per receive(), in order.
class SocketCanBus final : public Bus {
 public:
  /// Opens and binds the socket. Throws BusError with one line for: a name of IFNAMSIZ
  /// characters or more, an interface that does not exist (how to create vcan0; the VM runner
  /// tools/vcan-vm when this kernel lacks SocketCAN), a kernel without AF_CAN, an interface that
  /// is down (`ip link set up IFACE`), an interface that is not CAN, and any other socket failure.
  explicit SocketCanBus(const std::string& interface, const SocketCanOptions& options = {});
  ~SocketCanBus() override;

  bool send(const Frame& frame) override;
  /// One sendmmsg for the whole batch; frames it could not take go through send() (its bounded
  /// wait for room), so each frame is tried as send() would. Cost: one syscall per 16 frames.
  std::size_t send_all(std::span<const Frame> frames, std::span<bool> taken = {}) override;
  std::optional<ReceivedFrame> receive(std::chrono::microseconds timeout) override;
  void shutdown() override;
  BusCounters counters() const override { return counters_; }
  std::string interface_name() const override { return interface_; }

 private:
  /// Frames one recvmmsg reads at most (a control step brings 5 to 9).
  static constexpr std::size_t kInbox = 16;
  /// Reads what the socket has now (recvmmsg, MSG_DONTWAIT) into the inbox. Returns the number
  /// of messages read (0: none waiting), or −1 when the link is down (ENETDOWN). Throws BusError
  /// on a fatal socket error.
  int read_batch();

  std::string interface_;
  SocketCanOptions options_;
  int socket_fd_ = -1;
  int wake_fd_ = -1;  ///< eventfd written by shutdown() to end a blocked poll
  bool shut_down_ = false;
  std::uint32_t kernel_drops_ = 0;  ///< last SO_RXQ_OVFL value seen
  BusCounters counters_{};
  std::array<ReceivedFrame, kInbox> inbox_{};  ///< read by one recvmmsg, handed out in order
  std::size_t inbox_next_ = 0, inbox_size_ = 0;
};

/// True if this kernel can create CAN sockets (AF_CAN); false when it lacks SocketCAN.
bool kernel_has_socketcan();

}  // namespace hhv::can
