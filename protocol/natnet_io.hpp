#pragma once

// Internal to the NatNet parser and encoder: the two "Io" sides that protocol/natnet_layout_*.hpp
// walk. ReadIo fills values from bytes, WriteIo appends values as bytes; both are sticky (after
// the first error every operation is a no-op), so the layout code needs no error plumbing.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/byte_reader.hpp"
#include "protocol/byte_writer.hpp"
#include "protocol/natnet_error.hpp"
#include "protocol/natnet_frame.hpp"

namespace legik::natnet {

enum class ParseMode {
  Strict,   //!< any deviation is an error: the payload must be consumed exactly, eod == 0
  Lenient,  //!< trailing bytes, eod != 0, 4.1 block size mismatches are tolerated and reported
};

namespace detail {

inline constexpr std::size_t kMaxNameBytes = 256;  //!< including the NUL

//! Where a 4.1+ byte-counted block starts and how long it says it is.
struct BlockMark {
  bool active = false;
  std::size_t start = 0;
  std::size_t declared = 0;
};

class ReadIo {
 public:
  static constexpr bool kReading = true;

  ReadIo(std::span<const std::byte> payload, ParseMode mode) noexcept
      : reader_(payload), mode_(mode) {}

  [[nodiscard]] bool ok() const noexcept { return error_ == NatNetError{}; }
  [[nodiscard]] NatNetError error() const noexcept { return error_; }
  [[nodiscard]] NatNetError warning() const noexcept { return warning_; }
  [[nodiscard]] std::size_t offset() const noexcept { return reader_.offset(); }
  [[nodiscard]] std::size_t remaining() const noexcept { return reader_.remaining(); }
  [[nodiscard]] ByteReader& reader() noexcept { return reader_; }

  void fail(NatNetError e) noexcept {
    if (ok()) error_ = e;
  }
  //! A deviation that strict mode rejects and lenient mode records and survives.
  void soft(NatNetError e) noexcept {
    if (mode_ == ParseMode::Strict) {
      fail(e);
    } else if (warning_ == NatNetError{}) {
      warning_ = e;
    }
  }

  template <class T>
  void value(T& v) noexcept {
    if (!ok() || !reader_.read(v)) {
      v = T{};
      fail(NatNetError::Truncated);
    }
  }
  void vec3(Vec3f& v) noexcept {
    value(v.x);
    value(v.y);
    value(v.z);
  }
  void quat(Quatf& q) noexcept {
    value(q.x);
    value(q.y);
    value(q.z);
    value(q.w);
  }

  //! A NUL-terminated name (≤ 256 bytes with the NUL); assign() reuses the string's capacity.
  void cstr(std::string& s) {
    std::string_view view;
    if (!ok()) return;
    if (!reader_.read_cstr(view, kMaxNameBytes)) {
      fail(reader_.remaining() < kMaxNameBytes ? NatNetError::Truncated : NatNetError::BadString);
      s.clear();
      return;
    }
    s.assign(view);
  }
  //! A fixed-size text field (sSender name), text up to the first NUL.
  void fixed_cstr(std::string& s, std::size_t field_bytes) {
    std::string_view view;
    if (!ok()) return;
    if (!reader_.read_fixed_cstr(view, field_bytes)) {
      fail(reader_.remaining() < field_bytes ? NatNetError::Truncated : NatNetError::BadString);
      return;
    }
    s.assign(view);
  }

  //! Reads an i32 element count, checks it against `cap` and the bytes left (each element takes
  //! at least `min_bytes`), and resizes `vec` to it. Returns the count (0 on error).
  template <class V>
  std::size_t count(V& vec, std::size_t min_bytes, std::size_t cap) {
    std::int32_t n = 0;
    value(n);
    if (ok() && (n < 0 || static_cast<std::size_t>(n) > cap ||
                 static_cast<std::size_t>(n) * min_bytes > reader_.remaining())) {
      fail(NatNetError::BadCount);
    }
    if (!ok()) n = 0;
    vec.resize(static_cast<std::size_t>(n));
    return static_cast<std::size_t>(n);
  }
  //! A parallel array that shares an earlier count.
  template <class V>
  void same_count(V& vec, std::size_t n) {
    vec.resize(n);
  }
  //! After an element loop stopped on error: keep only the elements that parsed completely.
  template <class V>
  void trim(V& vec, std::size_t done) {
    if (!ok() && done < vec.size()) vec.resize(done);
  }

  [[nodiscard]] BlockMark begin_block(bool has_byte_count) noexcept {
    BlockMark mark;
    if (!has_byte_count) return mark;
    std::int32_t declared = 0;
    value(declared);
    if (ok() && (declared < 0 || static_cast<std::size_t>(declared) > reader_.remaining())) {
      fail(NatNetError::BadCount);
    }
    if (!ok()) return mark;
    return {true, reader_.offset(), static_cast<std::size_t>(declared)};
  }
  void end_block(const BlockMark& mark) noexcept {
    if (!mark.active || !ok()) return;
    if (reader_.offset() - mark.start != mark.declared) {
      soft(NatNetError::BlockSizeMismatch);
      // Lenient: trust the byte count and carry on after the block.
      if (ok()) (void)reader_.seek(mark.start + mark.declared);
    }
  }
  void skip_block(const BlockMark& mark) noexcept {
    if (mark.active && ok()) (void)reader_.seek(mark.start + mark.declared);
  }

 private:
  ByteReader reader_;
  ParseMode mode_;
  NatNetError error_{};
  NatNetError warning_{};
};

class WriteIo {
 public:
  static constexpr bool kReading = false;

  explicit WriteIo(std::vector<std::byte>& out) noexcept : writer_(out) {}

  [[nodiscard]] bool ok() const noexcept { return error_ == NatNetError{}; }
  [[nodiscard]] NatNetError error() const noexcept { return error_; }
  [[nodiscard]] ByteWriter& writer() noexcept { return writer_; }
  [[nodiscard]] std::size_t offset() const noexcept { return writer_.size(); }

  void fail(NatNetError e) noexcept {
    if (ok()) error_ = e;
  }

  template <class T>
  void value(const T& v) {
    if (ok()) writer_.write(v);
  }
  void vec3(const Vec3f& v) {
    value(v.x);
    value(v.y);
    value(v.z);
  }
  void quat(const Quatf& q) {
    value(q.x);
    value(q.y);
    value(q.z);
    value(q.w);
  }
  void cstr(const std::string& s) {
    if (s.find('\0') != std::string::npos || s.size() + 1 > kMaxNameBytes) {
      fail(NatNetError::InconsistentData);
    }
    if (ok()) writer_.write_cstr(s);
  }
  void fixed_cstr(const std::string& s, std::size_t field_bytes) {
    if (s.find('\0') != std::string::npos || s.size() + 1 > field_bytes) {
      fail(NatNetError::InconsistentData);
    }
    if (ok()) writer_.write_fixed_cstr(s, field_bytes);
  }
  template <class V>
  std::size_t count(const V& vec, std::size_t /*min_bytes*/, std::size_t cap) {
    if (vec.size() > cap) fail(NatNetError::BadCount);
    value(static_cast<std::int32_t>(vec.size()));
    return vec.size();
  }
  template <class V>
  void same_count(const V& vec, std::size_t n) {
    if (vec.size() != n) fail(NatNetError::InconsistentData);
  }
  template <class V>
  void trim(const V& /*vec*/, std::size_t /*done*/) noexcept {}

  [[nodiscard]] BlockMark begin_block(bool has_byte_count) {
    if (!has_byte_count || !ok()) return {};
    value(std::int32_t{0});  // patched by end_block
    return {true, writer_.size(), 0};
  }
  void end_block(const BlockMark& mark) {
    if (!mark.active || !ok()) return;
    const auto bytes = static_cast<std::int32_t>(writer_.size() - mark.start);
    writer_.patch(mark.start - sizeof(std::int32_t), bytes);
  }

 private:
  ByteWriter writer_;
  NatNetError error_{};
};

}  // namespace detail
}  // namespace legik::natnet
