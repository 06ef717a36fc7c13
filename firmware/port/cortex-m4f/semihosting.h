/* Arm semihosting calls (BKPT 0xAB on M-profile) used by the QEMU test image: console and file
 * I/O on the host running QEMU, the command line, and exit with a status. C and C++. */
#ifndef HHV_PORT_CORTEX_M4F_SEMIHOSTING_H
#define HHV_PORT_CORTEX_M4F_SEMIHOSTING_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Operation numbers of the Arm semihosting specification v2. */
enum {
  HHV_SYS_OPEN = 0x01,
  HHV_SYS_CLOSE = 0x02,
  HHV_SYS_WRITE0 = 0x04,
  HHV_SYS_WRITE = 0x05,
  HHV_SYS_READ = 0x06,
  HHV_SYS_GET_CMDLINE = 0x15,
  HHV_SYS_EXIT = 0x18,
  HHV_SYS_EXIT_EXTENDED = 0x20
};

/* SYS_OPEN modes: fopen's "r", "rb", "r+", "r+b", "w", "wb", ... in this order. */
enum { HHV_SEMIHOSTING_MODE_RB = 1, HHV_SEMIHOSTING_MODE_W = 4, HHV_SEMIHOSTING_MODE_A = 8 };

/* Reason code of SYS_EXIT for a normal application exit (ADP_Stopped_ApplicationExit). */
#define HHV_ADP_STOPPED_APPLICATION_EXIT 0x20026u
/* Reason code of SYS_EXIT for an error with no status (ADP_Stopped_RunTimeErrorUnknown). */
#define HHV_ADP_STOPPED_RUNTIME_ERROR_UNKNOWN 0x20023u

/* Performs semihosting operation `op` with argument `arg` (usually a pointer to a block of
 * words). Returns the host's r0. Costs one trap to the debugger/QEMU; on hardware without a
 * debugger attached this HardFaults, so the image is for QEMU and debug probes only. */
static inline uintptr_t hhv_semihosting_call(uintptr_t op, uintptr_t arg) {
  register uintptr_t r0 __asm__("r0") = op;
  register uintptr_t r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

/* Ends the program with `status` as QEMU's exit code: SYS_EXIT_EXTENDED with
 * ADP_Stopped_ApplicationExit and the status; if the host lacks it, SYS_EXIT (status 0 or 1).
 * The parameter block is static, not on the stack, so a fault handler can exit after a stack
 * overflow. Does not return. */
static inline void hhv_semihosting_exit(int status) __attribute__((noreturn));
static inline void hhv_semihosting_exit(int status) {
  if (status == 0) {
    hhv_semihosting_call(HHV_SYS_EXIT, HHV_ADP_STOPPED_APPLICATION_EXIT);
  } else {
    static uintptr_t block[2];
    block[0] = HHV_ADP_STOPPED_APPLICATION_EXIT;
    block[1] = (uintptr_t)(uint32_t)status;
    hhv_semihosting_call(HHV_SYS_EXIT_EXTENDED, (uintptr_t)block);
    hhv_semihosting_call(HHV_SYS_EXIT, HHV_ADP_STOPPED_RUNTIME_ERROR_UNKNOWN);
  }
  for (;;) {
  }
}

/* Writes the NUL-terminated `text` to the debug console (QEMU: its stderr). Costs one trap. */
static inline void hhv_semihosting_write0(const char* text) {
  hhv_semihosting_call(HHV_SYS_WRITE0, (uintptr_t)text);
}

#ifdef __cplusplus
}
#endif

#endif /* HHV_PORT_CORTEX_M4F_SEMIHOSTING_H */
