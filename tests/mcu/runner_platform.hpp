// What the vector runner needs from the machine it runs on: the vector file, two text outputs
// and a cycle counter. Implemented by runner_platform_host.cpp and, for the MCU, by
// firmware/port/cortex-m4f/runner_platform_semihosting.cpp (link-time choice, no virtuals).
#pragma once
#include <cstddef>
#include <cstdint>

namespace hhv::mcu::platform {

/// Opens the vector file at `path` for reading (host: the file system; MCU: semihosting
/// SYS_OPEN on the host running QEMU). Returns true on success. Only one file is open at a
/// time; opening again closes the previous one. Costs one system/semihosting call.
bool open_vector(const char* path) noexcept;

/// Reads up to `capacity` bytes of the vector into `buffer`. Returns the number of bytes
/// read (0 at the end of the file) or -1 on a read error. Costs one system call.
long read_vector(char* buffer, std::size_t capacity) noexcept;

/// Closes the vector file (no-op when none is open). Costs one system call.
void close_vector() noexcept;

/// Writes `length` bytes of result text to standard output. Returns false when the host did
/// not take all of them (QEMU drops semihosting output to a non-blocking stdout, see
/// docs/mcu.md). Costs one system call.
bool write_out(const char* text, std::size_t length) noexcept;

/// Writes `length` bytes of diagnostic text to standard error. Returns false as write_out.
bool write_err(const char* text, std::size_t length) noexcept;

/// Starts the cycle counter (MCU: SysTick on the core clock, host: steady_clock). Returns
/// false when the machine has none. Costs a few register writes.
bool start_cycle_counter() noexcept;

/// Reads the cycle counter: a count that grows (MCU: SysTick ticks, 24-bit, wrapping; host:
/// nanoseconds). Differences of two reads, taken modulo cycle_counter_modulus(), measure
/// elapsed time. Costs a register read.
std::uint64_t read_cycle_counter() noexcept;

/// Modulus of read_cycle_counter()'s wrap-around (MCU: 2^24; host: 0 meaning "never wraps").
std::uint64_t cycle_counter_modulus() noexcept;

/// Unit of the cycle counter, for the output header ("systick" or "ns").
const char* cycle_counter_unit() noexcept;

/// The stack's high-water mark and size in bytes (MCU: from the painted stack). Returns false
/// when the platform cannot tell (host). Costs one scan of the unused stack on the MCU.
bool stack_usage(std::uint32_t& used_bytes, std::uint32_t& size_bytes) noexcept;

}  // namespace hhv::mcu::platform
