#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstring>
#include <span>
#include <string_view>
#include <type_traits>

namespace legik {

//! Bounds-checked little-endian cursor over a byte span. Every read checks the bytes left first;
//! a failed read consumes nothing and returns false. The span is borrowed, not owned.
class ByteReader {
 public:
  explicit ByteReader(std::span<const std::byte> bytes) noexcept : bytes_(bytes) {}

  [[nodiscard]] std::size_t offset() const noexcept { return offset_; }
  [[nodiscard]] std::size_t remaining() const noexcept { return bytes_.size() - offset_; }
  [[nodiscard]] std::size_t size() const noexcept { return bytes_.size(); }

  //! Reads one little-endian integer or IEEE float (T arithmetic).
  template <class T>
  [[nodiscard]] bool read(T& out) noexcept {
    static_assert(std::is_arithmetic_v<T>);
    if (remaining() < sizeof(T)) return false;
    std::array<std::byte, sizeof(T)> raw{};
    std::memcpy(raw.data(), bytes_.data() + offset_, sizeof(T));
    if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
    std::memcpy(&out, raw.data(), sizeof(T));
    offset_ += sizeof(T);
    return true;
  }

  //! Reads a NUL-terminated string of at most `max_bytes` bytes including the NUL; the NUL is
  //! consumed, `out` excludes it. False if no NUL lies within min(max_bytes, remaining()).
  [[nodiscard]] bool read_cstr(std::string_view& out, std::size_t max_bytes) noexcept {
    const std::size_t limit = std::min(max_bytes, remaining());
    for (std::size_t i = 0; i < limit; ++i) {
      if (bytes_[offset_ + i] == std::byte{0}) {
        out = std::string_view(reinterpret_cast<const char*>(bytes_.data() + offset_), i);
        offset_ += i + 1;
        return true;
      }
    }
    return false;
  }

  //! Reads a fixed-size text field of `field_bytes`; `out` stops at the first NUL (bytes after it
  //! are skipped, whatever they hold). False if the field is short or holds no NUL.
  [[nodiscard]] bool read_fixed_cstr(std::string_view& out, std::size_t field_bytes) noexcept {
    if (remaining() < field_bytes) return false;
    const std::size_t start = offset_;
    if (!read_cstr(out, field_bytes)) return false;
    offset_ = start + field_bytes;
    return true;
  }

  //! Borrows the next n bytes.
  [[nodiscard]] bool read_bytes(std::span<const std::byte>& out, std::size_t n) noexcept {
    if (remaining() < n) return false;
    out = bytes_.subspan(offset_, n);
    offset_ += n;
    return true;
  }

  [[nodiscard]] bool skip(std::size_t n) noexcept {
    if (remaining() < n) return false;
    offset_ += n;
    return true;
  }

  //! Moves the cursor to an absolute offset (must be <= size()).
  [[nodiscard]] bool seek(std::size_t offset) noexcept {
    if (offset > bytes_.size()) return false;
    offset_ = offset;
    return true;
  }

 private:
  std::span<const std::byte> bytes_;
  std::size_t offset_ = 0;
};

}  // namespace legik
