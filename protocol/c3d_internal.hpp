#pragma once

// Shared pieces of the C3D reader, writer and trial conversion (not part of the public API).

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/c3d_file.hpp"

namespace legik::c3d {

//! Where the parameter section lies and how it is encoded.
struct ParameterSection {
  std::size_t start = 0;       //!< byte offset of the 4-byte section header
  std::size_t end = 0;         //!< one past the last byte walked (declared blocks, clamped)
  std::size_t blocks = 0;      //!< declared block count (section header byte 2)
  C3dProcessor processor = C3dProcessor::Intel;
};

//! Walks the parameter items of `section` into file.groups (data converted to Intel layout),
//! adding warnings for everything survived. Never reads outside [section.start, section.end).
void read_parameters(std::span<const std::byte> bytes, const ParameterSection& section,
                     C3dFile& file);

//! LABELS, LABELS2, ... of POINT concatenated, exactly `count` entries ("" where absent).
[[nodiscard]] std::vector<std::string> continued_strings(const C3dFile& file,
                                                         std::string_view base,
                                                         std::size_t count);

//! Replaces POINT:<base>, <base>2, ... with `values` in chunks of 255 (removes stale extra ones).
void set_continued_strings(C3dFile& file, std::string_view base,
                           std::span<const std::string> values);

//! The header block and the parameter section of `file` (layout parameters made consistent with
//! its counts, as encode_c3d writes them): the bytes before the data, which starts right after.
//! Only the groups, events and counts are used (not points/analog). The parameter section is
//! padded to at least `min_parameter_blocks` blocks (room to rewrite it in place later).
[[nodiscard]] std::vector<std::byte> encode_head(const C3dFile& file,
                                                 std::size_t min_parameter_blocks = 0);

//! Reads the events of the header event block and the EVENT group into file.events.
void read_events(std::span<const std::byte> header, C3dFile& file);

}  // namespace legik::c3d
