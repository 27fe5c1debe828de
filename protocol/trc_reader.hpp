#pragma once

// TRC (Motive / OpenSim / Motion Analysis marker text export) → legik::Trial.
//
// Layout: line 1 `PathFileType ...`, line 2 the header names (DataRate CameraRate NumFrames
// NumMarkers Units OrigDataRate OrigDataStartFrame OrigNumFrames), line 3 their values, line 4
// `Frame# Time <label> <blank> <blank> ...`, line 5 `X1 Y1 Z1 ...`, then one row per frame.
// The reader survives what real exporters write: runs of tabs and spaces in the header rows,
// trailing tabs, NumMarkers that disagree with the labels (the labels win, with a warning),
// ragged rows and empty cells (missing markers). Every fault is a legik::FileError naming the
// file and "line N".

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "protocol/trial.hpp"

namespace legik {

//! Most markers / frames a TRC header may declare before it is rejected as absurd.
inline constexpr std::size_t kTrcMaxMarkers = 100'000;
inline constexpr std::size_t kTrcMaxFrames = 100'000'000;
//! Largest TRC file read_trc() accepts (bytes).
inline constexpr std::uintmax_t kTrcMaxFileBytes = std::uintmax_t{4} << 30;

//! Parses TRC text (the whole file). `source` names the file in messages and in Trial::source.
//! Positions are converted to metres from the header's Units. Throws legik::FileError.
[[nodiscard]] Trial parse_trc(std::string_view text, const std::string& source);

//! Reads and parses a TRC file. Throws legik::FileError (cannot open, not a TRC, bad content).
[[nodiscard]] Trial read_trc(const std::filesystem::path& path);

//! True when `head` (the first bytes of a file) starts like a TRC file ("PathFileType").
[[nodiscard]] bool looks_like_trc(std::string_view head) noexcept;

}  // namespace legik
