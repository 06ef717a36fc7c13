// The vector runner's platform on Linux: the vector is a std::FILE, results go to stdout,
// diagnostics to stderr, and the "cycle counter" is std::chrono::steady_clock in ns.
#include <chrono>
#include <cstdio>

#include "runner_platform.hpp"

namespace hhv::mcu::platform {
namespace {
std::FILE* g_vector = nullptr;
std::chrono::steady_clock::time_point g_epoch{};
}  // namespace

bool open_vector(const char* path) noexcept {
  close_vector();
  g_vector = std::fopen(path, "rb");
  return g_vector != nullptr;
}

long read_vector(char* buffer, std::size_t capacity) noexcept {
  if (g_vector == nullptr) return -1;
  const std::size_t got = std::fread(buffer, 1, capacity, g_vector);
  if (got == 0 && std::ferror(g_vector) != 0) return -1;
  return static_cast<long>(got);
}

void close_vector() noexcept {
  if (g_vector != nullptr) std::fclose(g_vector);
  g_vector = nullptr;
}

bool write_out(const char* text, std::size_t length) noexcept {
  return std::fwrite(text, 1, length, stdout) == length;
}

bool write_err(const char* text, std::size_t length) noexcept {
  std::fflush(stdout);
  return std::fwrite(text, 1, length, stderr) == length;
}

bool start_cycle_counter() noexcept {
  g_epoch = std::chrono::steady_clock::now();
  return true;
}

std::uint64_t read_cycle_counter() noexcept {
  const auto since = std::chrono::steady_clock::now() - g_epoch;
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(since).count());
}

std::uint64_t cycle_counter_modulus() noexcept { return 0; }

const char* cycle_counter_unit() noexcept { return "ns"; }

bool stack_usage(std::uint32_t& used_bytes, std::uint32_t& size_bytes) noexcept {
  used_bytes = size_bytes = 0;
  return false;
}

}  // namespace hhv::mcu::platform
