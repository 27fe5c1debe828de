#pragma once

// Decoding of 16-bit words and 32-bit floats in a C3D file's processor format. Internal to the
// C3D reader and writer; callers check bounds before calling (these do not).

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "protocol/c3d_file.hpp"

namespace legik::c3d {

[[nodiscard]] inline std::uint16_t load_u16(const std::byte* p, C3dProcessor proc) noexcept {
  const auto b0 = static_cast<std::uint16_t>(p[0]);
  const auto b1 = static_cast<std::uint16_t>(p[1]);
  if (proc == C3dProcessor::Mips) return static_cast<std::uint16_t>((b0 << 8) | b1);
  return static_cast<std::uint16_t>(b0 | (b1 << 8));
}

[[nodiscard]] inline std::int16_t load_i16(const std::byte* p, C3dProcessor proc) noexcept {
  return static_cast<std::int16_t>(load_u16(p, proc));
}

[[nodiscard]] inline std::uint32_t load_le32(const std::byte* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

//! VAX F-float bits (already word-swapped into IEEE bit positions) to an IEEE float: the VAX
//! exponent bias is 2 higher, so subtract 2 from the exponent (exactly) or divide by 4 when the
//! exponent is too small for that. VAX exponent 0 is zero.
[[nodiscard]] inline float vax_to_ieee(std::uint32_t bits) noexcept {
  const std::uint32_t exponent = (bits >> 23) & 0xFFU;
  if (exponent == 0) return 0.0F;
  if (exponent > 2) return std::bit_cast<float>(bits - (2U << 23));
  return std::bit_cast<float>(bits) / 4.0F;
}

[[nodiscard]] inline float load_float(const std::byte* p, C3dProcessor proc) noexcept {
  switch (proc) {
    case C3dProcessor::Intel:
      return std::bit_cast<float>(load_le32(p));
    case C3dProcessor::Mips: {
      const std::uint32_t le = load_le32(p);
      return std::bit_cast<float>(__builtin_bswap32(le));
    }
    case C3dProcessor::Dec: {
      const std::uint32_t le = load_le32(p);
      return vax_to_ieee((le >> 16) | (le << 16));
    }
  }
  return 0.0F;
}

inline void store_u16(std::byte* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::byte>(v & 0xFFU);
  p[1] = static_cast<std::byte>(v >> 8);
}

inline void store_float(std::byte* p, float v) noexcept {
  const auto bits = std::bit_cast<std::uint32_t>(v);
  p[0] = static_cast<std::byte>(bits & 0xFFU);
  p[1] = static_cast<std::byte>((bits >> 8) & 0xFFU);
  p[2] = static_cast<std::byte>((bits >> 16) & 0xFFU);
  p[3] = static_cast<std::byte>(bits >> 24);
}

//! One point sample as four Intel floats (16 bytes): x, y, z, residual.
inline void store_sample(std::byte* p, const C3dSample& s) noexcept {
  store_float(p, s.x);
  store_float(p + 4, s.y);
  store_float(p + 8, s.z);
  store_float(p + 12, s.residual);
}

}  // namespace legik::c3d
