#pragma once

// OSC 1.0 encoding (opensoundcontrol.org spec 1.0): big-endian int32/float32, strings NUL-
// terminated and padded to 4 bytes, a message is address, type tags (",sf..."), arguments; a
// bundle is "#bundle", an 8-byte time tag (1 = immediately) and elements each prefixed by its
// int32 size. Writes into a caller-owned fixed buffer: never allocates; a packet that does not
// fit sets overflowed() and stops writing.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace legik {

//! The OSC time tag meaning "immediately".
inline constexpr std::uint64_t kOscImmediately = 1;

class OscWriter {
 public:
  explicit OscWriter(std::span<std::byte> buffer) noexcept : buf_(buffer) {}

  //! Starts an empty packet.
  void clear() noexcept;
  //! Starts a bundle: the packet becomes "#bundle" + `time_tag`; messages become its elements.
  void begin_bundle(std::uint64_t time_tag = kOscImmediately) noexcept;
  //! Starts a message with its address and type tags (without the leading ',').
  void begin_message(std::string_view address, std::string_view types) noexcept;
  void add_int(std::int32_t v) noexcept;
  void add_float(float v) noexcept;
  void add_string(std::string_view s) noexcept;
  //! Ends the message (in a bundle: writes its element size).
  void end_message() noexcept;

  [[nodiscard]] bool overflowed() const noexcept { return overflow_; }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  //! The packet written so far (empty after an overflow).
  [[nodiscard]] std::span<const std::byte> bytes() const noexcept;

 private:
  void put_u32(std::uint32_t v) noexcept;
  void put_padded(std::string_view s) noexcept;
  bool room(std::size_t n) noexcept;

  std::span<std::byte> buf_;
  std::size_t size_ = 0;
  std::size_t element_start_ = 0;  //!< where the current bundle element's size field is
  bool in_bundle_ = false;
  bool overflow_ = false;
};

}  // namespace legik
