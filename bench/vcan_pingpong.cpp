// Minimal raw-socket CAN ping-pong on a SocketCAN interface: two processes bounce one frame N
// times; the baseline that bench/vcan_roundtrip.sh compares the plant⇄ecu exchange against.
//
// Usage: vcan_pingpong [--bus vcan0] [--count 20000] [--json]
// The parent sends 0x080 and waits for 0x090; the forked child answers every 0x080 with 0x090.
// Prints round trips, wall time and round trips per second. Exit 1 with one line on a bus error,
// 2 on a bad argument.
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

namespace {

constexpr canid_t kPingId = 0x080;
constexpr canid_t kPongId = 0x090;
constexpr int kReplyTimeoutMs = 2000;

/// A raw CAN socket bound to one interface, receiving only `listen_id`. Closes on destruction.
class RawCanSocket {
 public:
  RawCanSocket(const std::string& interface, canid_t listen_id) {
    fd_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd_ < 0) {
      error_ = "socket(PF_CAN, SOCK_RAW, CAN_RAW): " + std::string(std::strerror(errno)) +
               " (no SocketCAN here: run through tools/vcan-vm)";
      return;
    }
    can_filter filter{listen_id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
    ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof filter);
    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = static_cast<int>(::if_nametoindex(interface.c_str()));
    if (address.can_ifindex == 0) {
      error_ = "CAN interface '" + interface + "' does not exist (run through tools/vcan-vm)";
      return;
    }
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
      error_ = "bind to '" + interface + "': " + std::strerror(errno);
    }
  }
  RawCanSocket(const RawCanSocket&) = delete;
  RawCanSocket& operator=(const RawCanSocket&) = delete;
  ~RawCanSocket() {
    if (fd_ >= 0) ::close(fd_);
  }

  /// Empty when the socket is usable, else what went wrong.
  const std::string& error() const { return error_; }

  /// Sends one 8-byte frame. Returns false on failure.
  bool send(canid_t id, std::uint32_t sequence) const {
    can_frame frame{};
    frame.can_id = id;
    frame.len = 8;
    std::memcpy(frame.data, &sequence, sizeof sequence);
    return ::write(fd_, &frame, sizeof frame) == static_cast<ssize_t>(sizeof frame);
  }

  /// Waits up to timeout_ms for a frame. Returns false on timeout or error.
  bool receive(int timeout_ms) const {
    pollfd wait{fd_, POLLIN, 0};
    if (::poll(&wait, 1, timeout_ms) <= 0) return false;
    can_frame frame{};
    return ::read(fd_, &frame, sizeof frame) == static_cast<ssize_t>(sizeof frame);
  }

 private:
  int fd_ = -1;
  std::string error_;
};

int fail(const std::string& what, int code) {
  std::fprintf(stderr, "vcan_pingpong: error: %s\n", what.c_str());
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  std::string bus = "vcan0";
  long count = 20000;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--bus" && i + 1 < argc) {
      bus = argv[++i];
    } else if (arg == "--count" && i + 1 < argc) {
      char* end = nullptr;
      count = std::strtol(argv[++i], &end, 10);
      if (end == argv[i] || *end != '\0' || count < 1 || count > 100000000) {
        return fail("--count must be an integer in [1, 100000000], got '" + std::string(argv[i]) +
                    "'", 2);
      }
    } else if (arg == "--json") {
      json = true;
    } else {
      return fail("unknown argument '" + std::string(arg) +
                  "' (usage: vcan_pingpong [--bus vcan0] [--count N] [--json])", 2);
    }
  }
  // Both sockets exist before the fork, so no ping can be sent before the pong side listens.
  RawCanSocket ping(bus, kPongId);
  if (!ping.error().empty()) return fail(ping.error(), 1);
  RawCanSocket pong(bus, kPingId);
  if (!pong.error().empty()) return fail(pong.error(), 1);

  const pid_t child = ::fork();
  if (child < 0) return fail(std::string("fork: ") + std::strerror(errno), 1);
  if (child == 0) {  // the pong side: answer every ping, stop after `count` or a silent 2 s
    for (long i = 0; i < count; ++i) {
      if (!pong.receive(kReplyTimeoutMs) || !pong.send(kPongId, static_cast<std::uint32_t>(i))) {
        ::_exit(1);
      }
    }
    ::_exit(0);
  }
  const auto start = std::chrono::steady_clock::now();
  long done = 0;
  for (; done < count; ++done) {
    if (!ping.send(kPingId, static_cast<std::uint32_t>(done)) || !ping.receive(kReplyTimeoutMs)) {
      break;
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  int status = 0;
  ::waitpid(child, &status, 0);
  if (done < count) {
    return fail("no answer to ping " + std::to_string(done) + " of " + std::to_string(count) +
                " on '" + bus + "' within " + std::to_string(kReplyTimeoutMs) + " ms", 1);
  }
  const double rate = static_cast<double>(done) / wall_s;
  if (json) {
    std::printf("{\"bus\": \"%s\", \"round_trips\": %ld, \"wall_s\": %.6f, "
                "\"round_trips_per_s\": %.1f}\n", bus.c_str(), done, wall_s, rate);
  } else {
    std::printf("vcan_pingpong: %ld round trips on %s in %.3f s: %.0f round trips/s\n", done,
                bus.c_str(), wall_s, rate);
  }
  return 0;
}
