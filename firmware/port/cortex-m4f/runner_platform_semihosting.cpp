// The vector runner's platform on the Cortex-M4F image: the vector file and the console go
// through raw semihosting calls (no newlib stdio, so no heap); the cycle counter is SysTick.
#include <cstring>

#include "runner_platform.hpp"
#include "semihosting.h"
#include "stack_usage.h"

namespace hhv::mcu::platform {
namespace {

constexpr std::uintptr_t kNoHandle = ~std::uintptr_t{0};
std::uintptr_t g_vector = kNoHandle;
std::uintptr_t g_stdout = kNoHandle;
std::uintptr_t g_stderr = kNoHandle;

/// SYS_OPEN of `path` in `mode`; returns the handle or kNoHandle.
std::uintptr_t open_file(const char* path, std::uintptr_t mode) noexcept {
  std::uintptr_t block[3] = {reinterpret_cast<std::uintptr_t>(path), mode, std::strlen(path)};
  const std::uintptr_t handle =
      hhv_semihosting_call(HHV_SYS_OPEN, reinterpret_cast<std::uintptr_t>(block));
  return handle == ~std::uintptr_t{0} ? kNoHandle : handle;
}

/// SYS_WRITE of `length` bytes to `*handle`, opening ":tt" in `mode` the first time.
/// Returns true when the host took every byte (SYS_WRITE returns the count not written).
bool write_console(std::uintptr_t* handle, std::uintptr_t mode, const char* text,
                   std::size_t length) noexcept {
  if (*handle == kNoHandle) *handle = open_file(":tt", mode);
  if (*handle == kNoHandle) return false;
  std::uintptr_t block[3] = {*handle, reinterpret_cast<std::uintptr_t>(text), length};
  return hhv_semihosting_call(HHV_SYS_WRITE, reinterpret_cast<std::uintptr_t>(block)) == 0U;
}

// SysTick registers (Armv7-M ARM, B3.3).
volatile std::uint32_t& syst_csr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E010u); }
volatile std::uint32_t& syst_rvr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E014u); }
volatile std::uint32_t& syst_cvr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E018u); }
constexpr std::uint32_t kSysTickMax = 0x00FFFFFFu;

}  // namespace

bool open_vector(const char* path) noexcept {
  close_vector();
  g_vector = open_file(path, HHV_SEMIHOSTING_MODE_RB);
  return g_vector != kNoHandle;
}

long read_vector(char* buffer, std::size_t capacity) noexcept {
  if (g_vector == kNoHandle) return -1;
  std::uintptr_t block[3] = {g_vector, reinterpret_cast<std::uintptr_t>(buffer), capacity};
  const std::uintptr_t not_read =
      hhv_semihosting_call(HHV_SYS_READ, reinterpret_cast<std::uintptr_t>(block));
  if (not_read > capacity) return -1;
  return static_cast<long>(capacity - not_read);
}

void close_vector() noexcept {
  if (g_vector == kNoHandle) return;
  std::uintptr_t block[1] = {g_vector};
  hhv_semihosting_call(HHV_SYS_CLOSE, reinterpret_cast<std::uintptr_t>(block));
  g_vector = kNoHandle;
}

bool write_out(const char* text, std::size_t length) noexcept {
  return write_console(&g_stdout, HHV_SEMIHOSTING_MODE_W, text, length);
}

bool write_err(const char* text, std::size_t length) noexcept {
  return write_console(&g_stderr, HHV_SEMIHOSTING_MODE_A, text, length);
}

bool start_cycle_counter() noexcept {
  syst_csr() = 0;
  syst_rvr() = kSysTickMax;
  syst_cvr() = 0;               // any write clears the counter; it reloads on the next tick
  syst_csr() = (1u << 2) | 1u;  // CLKSOURCE = processor clock, ENABLE, no interrupt
  return true;
}

std::uint64_t read_cycle_counter() noexcept { return kSysTickMax - syst_cvr(); }

std::uint64_t cycle_counter_modulus() noexcept { return std::uint64_t{kSysTickMax} + 1U; }

const char* cycle_counter_unit() noexcept { return "systick"; }

bool stack_usage(std::uint32_t& used_bytes, std::uint32_t& size_bytes) noexcept {
  used_bytes = hhv_stack_used_bytes();
  size_bytes = hhv_stack_size_bytes();
  return true;
}

}  // namespace hhv::mcu::platform
