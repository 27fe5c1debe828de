#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstring>
#include <span>
#include <string_view>
#include <type_traits>
#include <vector>

namespace legik {

//! Appends little-endian values to a caller-owned byte vector (its capacity is reused).
class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::byte>& out) noexcept : out_(out) {}

  [[nodiscard]] std::size_t size() const noexcept { return out_.size(); }

  template <class T>
  void write(T value) {
    static_assert(std::is_arithmetic_v<T>);
    std::array<std::byte, sizeof(T)> raw{};
    std::memcpy(raw.data(), &value, sizeof(T));
    if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
    // resize + memcpy rather than insert: g++ 12 reports a false stringop-overflow on insert.
    const std::size_t at = out_.size();
    out_.resize(at + sizeof(T));
    std::memcpy(out_.data() + at, raw.data(), sizeof(T));
  }

  //! Overwrites a value written earlier at `offset` (used to patch length fields).
  template <class T>
  void patch(std::size_t offset, T value) {
    static_assert(std::is_arithmetic_v<T>);
    std::array<std::byte, sizeof(T)> raw{};
    std::memcpy(raw.data(), &value, sizeof(T));
    if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
    std::copy(raw.begin(), raw.end(), out_.begin() + static_cast<std::ptrdiff_t>(offset));
  }

  //! Writes the text and a terminating NUL.
  void write_cstr(std::string_view text) {
    write_bytes(std::as_bytes(std::span(text.data(), text.size())));
    out_.push_back(std::byte{0});
  }

  //! Writes the text NUL-padded to exactly `field_bytes` (text must be shorter than the field).
  void write_fixed_cstr(std::string_view text, std::size_t field_bytes) {
    const std::size_t n = std::min(text.size(), field_bytes);
    write_bytes(std::as_bytes(std::span(text.data(), n)));
    out_.resize(out_.size() + field_bytes - n, std::byte{0});
  }

  void write_bytes(std::span<const std::byte> bytes) {
    if (bytes.empty()) return;
    const std::size_t at = out_.size();
    out_.resize(at + bytes.size());
    std::memcpy(out_.data() + at, bytes.data(), bytes.size());
  }

 private:
  std::vector<std::byte>& out_;
};

}  // namespace legik
