// Applies the real-time set-up of a paced run: sched_setaffinity, mlockall with a pre-faulted
// stack, sched_setscheduler(SCHED_FIFO); each failure becomes one line saying what to do.
#include "sim/realtime_setup.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hhv::sim {
namespace {

std::string reason(int err) { return std::strerror(err); }

// Writes every page of a stack frame of kPrefaultStackBytes, so the pages exist (and, after
// mlockall, stay resident) before the run. noinline: the frame must really be that big.
[[gnu::noinline]] void prefault_stack() {
  volatile unsigned char frame[kPrefaultStackBytes];
  const long page = sysconf(_SC_PAGESIZE) > 0 ? sysconf(_SC_PAGESIZE) : 4096;
  for (std::size_t i = 0; i < sizeof frame; i += static_cast<std::size_t>(page)) frame[i] = 0;
}

void set_cpu(int cpu) {
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  if (cpu >= cpus || cpu >= CPU_SETSIZE) {
    throw RealtimeSetupError("--cpu " + std::to_string(cpu) + ": this machine has CPUs 0.." +
                             std::to_string(cpus - 1) + " online; pick one of them");
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0) {
    throw RealtimeSetupError("--cpu " + std::to_string(cpu) + ": sched_setaffinity failed (" +
                             reason(errno) + "); is the CPU in this process' cpuset?");
  }
}

void lock_memory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int err = errno;
    throw RealtimeSetupError(
        "--lock-memory: mlockall failed (" + reason(err) + "); " +
        (err == EPERM || err == ENOMEM
             ? "run as root, or grant CAP_IPC_LOCK or a 'memlock unlimited' limit in "
               "/etc/security/limits.conf (ulimit -l)"
             : "see mlockall(2)"));
  }
  prefault_stack();
}

void set_priority(int priority) {
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
    const int err = errno;
    throw RealtimeSetupError(
        "--rt-priority " + std::to_string(priority) + ": sched_setscheduler(SCHED_FIFO) failed (" +
        reason(err) + "); " +
        (err == EPERM ? "run as root, or grant CAP_SYS_NICE or an 'rtprio' limit in "
                        "/etc/security/limits.conf (ulimit -r)"
                      : "the priority must be 1..99"));
  }
}

}  // namespace

void apply_realtime_setup(const RealtimeSetup& setup) {
  if (setup.cpu >= 0) set_cpu(setup.cpu);
  if (setup.lock_memory) lock_memory();
  if (setup.rt_priority > 0) set_priority(setup.rt_priority);
}

bool apply_batch_scheduling() {
  sched_param param{};
  param.sched_priority = 0;
  return sched_setscheduler(0, SCHED_BATCH, &param) == 0;
}

std::string current_scheduler() {
  switch (sched_getscheduler(0)) {
    case SCHED_OTHER: return "SCHED_OTHER";
    case SCHED_BATCH: return "SCHED_BATCH";
    case SCHED_IDLE: return "SCHED_IDLE";
    case SCHED_FIFO: return "SCHED_FIFO";
    case SCHED_RR: return "SCHED_RR";
    default: return "unknown";
  }
}

nlohmann::json to_json(const RealtimeSetup& setup) {
  return {{"rt_priority", setup.rt_priority},
          {"scheduler", setup.rt_priority > 0 ? "SCHED_FIFO" : "SCHED_OTHER"},
          {"memory_locked", setup.lock_memory},
          {"cpu", setup.cpu}};
}

}  // namespace hhv::sim
