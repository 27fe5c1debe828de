#include "protocol/osc_writer.hpp"

#include <bit>
#include <cstring>

namespace legik {

void OscWriter::clear() noexcept {
  size_ = 0;
  element_start_ = 0;
  in_bundle_ = false;
  overflow_ = false;
}

bool OscWriter::room(std::size_t n) noexcept {
  if (overflow_ || size_ + n > buf_.size()) overflow_ = true;
  return !overflow_;
}

void OscWriter::put_u32(std::uint32_t v) noexcept {
  if (!room(4)) return;
  for (int shift = 24; shift >= 0; shift -= 8) {
    buf_[size_++] = static_cast<std::byte>((v >> shift) & 0xffu);
  }
}

void OscWriter::put_padded(std::string_view s) noexcept {
  const std::size_t padded = (s.size() / 4 + 1) * 4;  // at least one NUL
  if (!room(padded)) return;
  std::memcpy(buf_.data() + size_, s.data(), s.size());
  std::memset(buf_.data() + size_ + s.size(), 0, padded - s.size());
  size_ += padded;
}

void OscWriter::begin_bundle(std::uint64_t time_tag) noexcept {
  clear();
  put_padded("#bundle");
  put_u32(static_cast<std::uint32_t>(time_tag >> 32));
  put_u32(static_cast<std::uint32_t>(time_tag & 0xffffffffu));
  in_bundle_ = true;
}

void OscWriter::begin_message(std::string_view address, std::string_view types) noexcept {
  if (in_bundle_) {
    element_start_ = size_;
    put_u32(0);  // patched by end_message()
  }
  put_padded(address);
  // The type tag string is ',' + tags, NUL-padded like any string.
  const std::size_t padded = ((types.size() + 1) / 4 + 1) * 4;
  if (!room(padded)) return;
  buf_[size_] = std::byte{','};
  std::memcpy(buf_.data() + size_ + 1, types.data(), types.size());
  std::memset(buf_.data() + size_ + 1 + types.size(), 0, padded - 1 - types.size());
  size_ += padded;
}

void OscWriter::add_int(std::int32_t v) noexcept { put_u32(static_cast<std::uint32_t>(v)); }

void OscWriter::add_float(float v) noexcept { put_u32(std::bit_cast<std::uint32_t>(v)); }

void OscWriter::add_string(std::string_view s) noexcept { put_padded(s); }

void OscWriter::end_message() noexcept {
  if (!in_bundle_ || overflow_) return;
  const auto n = static_cast<std::uint32_t>(size_ - element_start_ - 4);
  for (int i = 0; i < 4; ++i) {
    buf_[element_start_ + static_cast<std::size_t>(i)] = static_cast<std::byte>((n >> (24 - 8 * i)) & 0xffu);
  }
}

std::span<const std::byte> OscWriter::bytes() const noexcept {
  if (overflow_) return {};
  return buf_.first(size_);
}

}  // namespace legik
