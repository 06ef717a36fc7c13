// A cursor over a libFuzzer input: reads bytes and little-endian integers, giving zeros once the
// input is used up, so every byte string is a valid (if short) script for the targets.
#pragma once
#include <cstddef>
#include <cstdint>

namespace hhv_fuzz {

/// Reads the fuzzer's bytes front to back. Never reads past the end; never allocates.
class FuzzInput {
 public:
  /// A cursor at the start of `size` bytes at `data`. Cost: O(1).
  FuzzInput(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}

  /// True while unread bytes remain. Cost: O(1).
  bool more() const noexcept { return pos_ < size_; }

  /// The next byte, or 0 at the end. Cost: O(1).
  std::uint8_t u8() noexcept { return pos_ < size_ ? data_[pos_++] : 0U; }

  /// The next `n` ≤ 8 bytes as a little-endian integer (missing bytes read as 0). Cost: O(n).
  std::uint64_t le(unsigned n) noexcept {
    std::uint64_t v = 0;
    for (unsigned i = 0; i < n && i < 8U; ++i) v |= static_cast<std::uint64_t>(u8()) << (8U * i);
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// Stops the process the way libFuzzer records a crash, when a property of a target fails.
inline void require(bool property) noexcept {
  if (!property) __builtin_trap();
}

}  // namespace hhv_fuzz
