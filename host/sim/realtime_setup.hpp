// What a real-time Linux bench sets up before a paced run: a SCHED_FIFO priority, memory locked
// with the stack pre-faulted, and a CPU affinity. Each refused with one line when not permitted.
#pragma once
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace hhv::sim {

/// The real-time set-up of a process (`--rt-priority`, `--lock-memory`, `--cpu`).
struct RealtimeSetup {
  int rt_priority = 0;       ///< SCHED_FIFO priority 1..99; 0: the normal scheduler
  bool lock_memory = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) and a pre-faulted stack
  int cpu = -1;              ///< the one CPU to run on; -1: any
  /// True when anything is asked for. Cost: O(1).
  bool any() const { return rt_priority > 0 || lock_memory || cpu >= 0; }
};

/// The set-up could not be applied: what() is one line naming the option, the system's reason
/// and what to do.
class RealtimeSetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bytes of stack touched after mlockall, so the run's own page faults happen before it starts.
inline constexpr std::size_t kPrefaultStackBytes = 512 * 1024;

/// Applies `setup` to the calling process (affinity first, then memory, then the priority: the
/// order in which a refusal leaves the least behind). Throws RealtimeSetupError. Cost: three
/// system calls and kPrefaultStackBytes of stack writes.
void apply_realtime_setup(const RealtimeSetup& setup);

/// Puts the calling process under SCHED_BATCH, the normal scheduler without wake-up preemption:
/// a woken peer waits for the running process to block instead of preempting it mid-send. In
/// lockstep on one CPU (tools/vcan-vm's guest) that saves a process switch per batch of frames.
/// Needs no privilege. Returns false (errno set) if the kernel refuses. Cost: one system call.
bool apply_batch_scheduling();

/// The calling process' scheduling policy: "SCHED_OTHER", "SCHED_BATCH", "SCHED_FIFO", … .
/// Cost: one system call.
std::string current_scheduler();

/// The set-up as JSON: {rt_priority, scheduler, memory_locked, cpu}. Cost: O(1).
nlohmann::json to_json(const RealtimeSetup& setup);

}  // namespace hhv::sim
