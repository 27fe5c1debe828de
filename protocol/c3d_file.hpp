#pragma once

// The C3D file model: everything a C3D file holds, decoded into host types, plus the reader,
// the writer (Intel float) and the conversions to and from the format-neutral Trial.
//
// Reading never trusts the file: every count and offset is checked against the bytes left and
// every fault throws legik::FileError (protocol/file_error.hpp) naming the file and byte offset.
// Oddities that can be survived (see shared/docs/c3d-notes.md) become entries in `warnings`.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/marker.hpp"
#include "protocol/trial.hpp"

namespace legik {

//! Byte order and float format of a file (parameter section byte 3: 84, 85, 86).
enum class C3dProcessor { Intel, Dec, Mips };
//! Point/analog storage: 16-bit integers times |scale|, or 32-bit floats (negative scale).
enum class C3dStorage { Int, Float };
//! Parameter element type, numerically the C3D type code.
enum class C3dType : std::int8_t { Char = -1, Byte = 1, Int16 = 2, Float = 4 };

//! One parameter. `data` holds the elements in Intel layout (little-endian int16, IEEE floats),
//! whatever the file's processor was, so the writer copies it as is. Dimensions are in file
//! order (first index fastest); no dimensions = a scalar (one element).
struct C3dParameter {
  std::string name;
  std::string description;
  C3dType type = C3dType::Char;
  std::vector<std::uint8_t> dimensions;
  std::vector<std::byte> data;
  bool locked = false;  //!< negative name length in the file

  //! Number of elements (product of the dimensions; 1 for a scalar).
  [[nodiscard]] std::size_t element_count() const noexcept;
  //! Char parameter as one string (all bytes, trailing spaces and NULs trimmed).
  [[nodiscard]] std::string string() const;
  //! Char parameter as strings of dimensions[0] characters each, trimmed (a scalar/1-D char
  //! parameter gives one string).
  [[nodiscard]] std::vector<std::string> strings() const;
  //! Element i of any numeric type as a double (Byte unsigned, Int16 signed); nullopt if i is out
  //! of range or the type is Char.
  [[nodiscard]] std::optional<double> number(std::size_t i = 0) const;
  //! All elements of a numeric parameter as doubles (empty for Char).
  [[nodiscard]] std::vector<double> numbers() const;

  [[nodiscard]] static C3dParameter make_string(std::string name, std::string_view value,
                                                std::string description = {});
  //! A 2-D char parameter: `width` characters (0 = longest value) times values.size().
  [[nodiscard]] static C3dParameter make_strings(std::string name,
                                                 std::span<const std::string> values,
                                                 std::size_t width = 0,
                                                 std::string description = {});
  [[nodiscard]] static C3dParameter make_int16(std::string name,
                                               std::span<const std::int16_t> values,
                                               bool scalar = true, std::string description = {});
  [[nodiscard]] static C3dParameter make_float(std::string name, std::span<const float> values,
                                               bool scalar = true, std::string description = {});
};

//! A parameter group (POINT, ANALOG, TRIAL, ...). Parameters keep file order; duplicates are kept.
struct C3dGroup {
  int id = 0;  //!< positive group number (stored negated in the file)
  std::string name;
  std::string description;
  bool locked = false;
  std::vector<C3dParameter> parameters;

  //! First parameter with this name (case-insensitive), or nullptr.
  [[nodiscard]] const C3dParameter* find(std::string_view param) const noexcept;
  [[nodiscard]] C3dParameter* find(std::string_view param) noexcept;
  //! Replaces the first parameter with p's name, or appends p.
  void set(C3dParameter p);
};

//! One point sample in the file's own units. For integer files x, y, z are already multiplied
//! by |scale|; `residual` is the raw fourth word (int16 value or float). residual < 0 = invalid.
struct C3dSample {
  float x = 0.0F;
  float y = 0.0F;
  float z = 0.0F;
  float residual = -1.0F;

  [[nodiscard]] bool valid() const noexcept { return residual >= 0.0F; }
};

//! An event from the header event block or the EVENT group.
struct C3dEvent {
  std::string label;
  std::string context;  //!< EVENT:CONTEXTS entry (empty for header events)
  double time = 0.0;    //!< seconds
  bool displayed = true;
  bool from_header = false;  //!< true: header event block; false: EVENT group
};

struct C3dFile {
  std::string source;  //!< file name used in messages
  C3dProcessor processor = C3dProcessor::Intel;
  C3dStorage storage = C3dStorage::Float;
  float scale = -1.0F;        //!< header scale (negative = float storage)
  std::int64_t first_frame = 1;  //!< header word 4 (Motive writes 0)
  double rate = 0.0;          //!< point frames per second (header)
  std::size_t point_count = 0;   //!< points per frame (header word 2: decides the layout)
  std::size_t frame_count = 0;   //!< frames in `points` (whole frames actually read)
  std::size_t analog_words_per_frame = 0;  //!< header word 3: analog samples per point frame
  std::size_t analog_samples_per_frame = 0;  //!< header word 10: samples per channel per frame
  std::uint16_t max_interpolation_gap = 0;
  std::vector<C3dGroup> groups;        //!< file order
  std::vector<C3dSample> points;       //!< frame_count * point_count, frame-major
  std::vector<float> analog;           //!< frame_count * analog_words_per_frame, raw values as read
  std::vector<C3dEvent> events;
  std::vector<std::string> warnings;

  [[nodiscard]] const C3dGroup* find_group(std::string_view name) const noexcept;
  [[nodiscard]] C3dGroup* find_group(std::string_view name) noexcept;
  //! Creates the group (next free id) if it does not exist.
  C3dGroup& group(std::string_view name);
  [[nodiscard]] const C3dParameter* find(std::string_view group,
                                         std::string_view param) const noexcept;
  //! POINT:LABELS + LABELS2.. as point_count labels (missing ones become "" ).
  [[nodiscard]] std::vector<std::string> point_labels() const;
  //! POINT:DESCRIPTIONS + DESCRIPTIONS2.. as point_count strings (missing ones "").
  [[nodiscard]] std::vector<std::string> point_descriptions() const;
  //! POINT:UNITS trimmed ("" when absent).
  [[nodiscard]] std::string point_units() const;
  //! Analog channels per frame = analog_words_per_frame / analog_samples_per_frame (0 if none).
  [[nodiscard]] std::size_t analog_channels() const noexcept;
  //! The sample of point p in frame k (both 0-based, in range).
  [[nodiscard]] const C3dSample& sample(std::size_t k, std::size_t p) const noexcept {
    return points[k * point_count + p];
  }
};

//! What to decode. Skipping analog (e.g. for `legik inspect`) leaves C3dFile::analog empty while
//! analog_words_per_frame still describes the file; encode_c3d then refuses such a C3dFile.
struct C3dReadOptions {
  bool analog = true;
};

//! Reads and decodes a whole C3D file. Throws FileError (file + byte offset) on any fault.
[[nodiscard]] C3dFile read_c3d(const std::filesystem::path& path, C3dReadOptions options = {});
//! Decodes C3D bytes; `name` is used in messages and as C3dFile::source.
[[nodiscard]] C3dFile parse_c3d(std::span<const std::byte> bytes, std::string_view name,
                                C3dReadOptions options = {});

//! Encodes as Intel float: every group and parameter kept (POINT/ANALOG counts, DATA_START,
//! FRAMES, SCALE and the header rewritten consistently), points and analog as float.
[[nodiscard]] std::vector<std::byte> encode_c3d(const C3dFile& file);
//! Writes encode_c3d(file) to a temporary file in the same directory, then renames it over
//! `path`: a reader never sees a partial file under the final name. Throws FileError.
void write_c3d(const C3dFile& file, const std::filesystem::path& path);

//! SUBJECTS:NAMES with SUBJECTS:LABEL_PREFIXES (Vicon Nexus): a prefix list shorter than the
//! names, or USES_PREFIXES 0, leaves the prefix empty; empty when the file has no SUBJECTS group.
[[nodiscard]] std::vector<DeclaredSubject> declared_subjects(const C3dFile& file);
//! Converts to metres. A sample is missing (Marker::missing()) when its residual is negative (or
//! an integer in [32768, 65535]: the signed 16-bit residual word stored as unsigned),
//! when it is exactly (0,0,0) with residual 0, or when a coordinate is not finite. Unknown or
//! absent POINT:UNITS: millimetres are assumed and a warning is added. Warnings are carried over.
[[nodiscard]] Trial to_trial(const C3dFile& file);
//! A fresh, valid Intel-float C3D holding the trial (in trial.units if known, else mm):
//! POINT (USED, LABELS.., DESCRIPTIONS.., UNITS, RATE, SCALE, DATA_START, FRAMES), ANALOG
//! (USED 0, RATE), TRIAL (ACTUAL_START_FIELD, ACTUAL_END_FIELD), and SUBJECTS (USED, NAMES,
//! USES_PREFIXES, LABEL_PREFIXES) when the trial declares subjects. Missing markers → residual -1.
[[nodiscard]] C3dFile c3d_from_trial(const Trial& trial);
//! Appends points (e.g. "LKNE_fabrik") to every frame: `metres_frame_major` holds
//! frame_count * labels.size() markers in metres, converted to the file's units; missing markers
//! are written invalid (residual -1). Updates point_count, POINT:USED, LABELS(2..),
//! DESCRIPTIONS(2..). `descriptions` may be empty. Throws std::invalid_argument on size mismatch.
void add_points(C3dFile& file, std::span<const std::string> labels,
                std::span<const std::string> descriptions,
                std::span<const Marker> metres_frame_major);

//! "intel" | "dec" | "mips"  and  "int" | "float".
[[nodiscard]] std::string_view to_string(C3dProcessor p) noexcept;
[[nodiscard]] std::string_view to_string(C3dStorage s) noexcept;

}  // namespace legik
