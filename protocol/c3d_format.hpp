#pragma once

// Layout constants of the C3D format (c3d.org "The C3D File Format User Guide").
// Header words are 1-based in the guide; the byte offsets below are 0-based.

#include <cstddef>
#include <cstdint>

namespace legik::c3d {

inline constexpr std::size_t kBlockSize = 512;
inline constexpr std::uint8_t kMagic = 0x50;  //!< header byte 1

//! Parameter section header byte 3.
inline constexpr std::uint8_t kProcessorIntel = 84;
inline constexpr std::uint8_t kProcessorDec = 85;
inline constexpr std::uint8_t kProcessorMips = 86;

//! Header byte offsets (16-bit words unless noted).
inline constexpr std::size_t kHeaderPointCount = 2;
inline constexpr std::size_t kHeaderAnalogWords = 4;
inline constexpr std::size_t kHeaderFirstFrame = 6;
inline constexpr std::size_t kHeaderLastFrame = 8;
inline constexpr std::size_t kHeaderMaxGap = 10;
inline constexpr std::size_t kHeaderScale = 12;  //!< float
inline constexpr std::size_t kHeaderDataStart = 16;
inline constexpr std::size_t kHeaderAnalogSamples = 18;
inline constexpr std::size_t kHeaderRate = 20;  //!< float

//! Header event block: key word, count word, 18 float times, 18 display bytes, 18 4-char labels.
inline constexpr std::size_t kHeaderEventKey = 298;
inline constexpr std::size_t kHeaderEventCount = 300;
inline constexpr std::size_t kHeaderEventTimes = 304;
inline constexpr std::size_t kHeaderEventFlags = 376;
inline constexpr std::size_t kHeaderEventLabels = 396;
inline constexpr std::uint16_t kEventKey = 12345;
inline constexpr std::size_t kMaxHeaderEvents = 18;
inline constexpr std::size_t kEventLabelSize = 4;

//! Header frame words are 16-bit; longer trials store the count in TRIAL:ACTUAL_END_FIELD.
inline constexpr std::uint32_t kMaxHeaderFrame = 65535;
//! Labels per POINT:LABELS parameter before continuing in LABELS2, LABELS3, ...
inline constexpr std::size_t kLabelsPerParameter = 255;
inline constexpr std::size_t kMaxNameLength = 127;
inline constexpr std::size_t kMaxDescriptionLength = 255;

}  // namespace legik::c3d
