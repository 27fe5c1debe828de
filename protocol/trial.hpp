#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/marker.hpp"

namespace legik {

//! A subject the file declares: C3D SUBJECTS:NAMES with SUBJECTS:LABEL_PREFIXES, as Vicon Nexus
//! writes them. `prefix` is what its point labels start with ("Name:"), "" when the file says its
//! labels carry none (SUBJECTS:USES_PREFIXES 0). Subjects are found in protocol/subjects.hpp.
struct DeclaredSubject {
  std::string name;
  std::string prefix;
  bool operator==(const DeclaredSubject&) const = default;
};

//! A marker recording in a format-neutral form: what the solver and the CLI consume.
//! Positions are in metres (converted once, at load), frame-major: markers[frame * labels.size() + p].
//! An invalid sample (negative residual, NaN, empty TRC cell) is stored as Marker::missing().
struct Trial {
  std::string source;                 //!< file name it was read from (for messages)
  std::string format;                 //!< "c3d" or "trc"
  std::vector<std::string> labels;    //!< point labels, in file order (duplicates kept)
  double rate = 0.0;                  //!< frames per second
  std::int64_t first_frame = 1;       //!< the file's own number for frame 0 (C3D header word 4)
  std::size_t frame_count = 0;        //!< number of frames in `markers`
  std::string units;                  //!< the file's own length unit ("mm", "m", ...)
  double metres_per_unit = 1.0;       //!< factor that converted the file's units to metres
  std::vector<Marker> markers;        //!< frame_count * labels.size() positions in metres
  std::vector<std::string> warnings;  //!< everything odd the reader noticed and survived
  std::vector<DeclaredSubject> declared_subjects;  //!< SUBJECTS group (C3D); empty when absent

  [[nodiscard]] std::size_t point_count() const noexcept { return labels.size(); }
  //! The markers of frame k (0-based); k must be < frame_count.
  [[nodiscard]] std::span<const Marker> frame(std::size_t k) const noexcept {
    return {markers.data() + k * labels.size(), labels.size()};
  }
  [[nodiscard]] std::span<Marker> frame(std::size_t k) noexcept {
    return {markers.data() + k * labels.size(), labels.size()};
  }
  //! Index of the first point with this label (exact match), if any. Deterministic with duplicates.
  [[nodiscard]] std::optional<std::size_t> find(std::string_view label) const noexcept;
};

//! Metres per unit for a POINT:UNITS / TRC Units string ("mm", "cm", "m", "in", ...);
//! nullopt for an unknown unit.
[[nodiscard]] std::optional<double> metres_per_unit(std::string_view units) noexcept;

//! Reads a C3D or TRC file (chosen by content, not by extension). Throws legik::FileError
//! (see protocol/file_error.hpp) naming the file and what is wrong.
[[nodiscard]] Trial load_trial(const std::filesystem::path& path);

}  // namespace legik
