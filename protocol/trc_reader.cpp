#include "protocol/trc_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <system_error>
#include <utility>
#include <vector>

#include "protocol/file_error.hpp"

namespace legik {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

//! Non-empty fields separated by runs of tabs and spaces (the header rows).
std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

//! Cells separated by single tabs, each trimmed of spaces; empty cells are kept (missing values).
std::vector<std::string_view> split_cells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t tab = line.find('\t', start);
    cells.push_back(trim(line.substr(start, tab == std::string_view::npos ? tab : tab - start)));
    if (tab == std::string_view::npos) break;
    start = tab + 1;
  }
  return cells;
}

//! A whole cell as a number ("1.5", "+2", "-3e-2", "nan"); nullopt if anything else is in it.
std::optional<double> parse_number(std::string_view s) {
  s = trim(s);
  if (s.starts_with('+')) s.remove_prefix(1);
  if (s.empty()) return std::nullopt;
  double value = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc{} || end != s.data() + s.size()) return std::nullopt;
  return value;
}

//! Walks the text line by line (\n, \r\n or a lone \r), counting lines from 1.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}

  //! The next line without its terminator, or nullopt at the end of the text.
  std::optional<std::string_view> next() {
    if (pos_ >= text_.size()) return std::nullopt;
    const std::size_t end = text_.find_first_of("\r\n", pos_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    const std::string_view line = text_.substr(pos_, stop - pos_);
    pos_ = stop;
    if (pos_ < text_.size() && text_[pos_] == '\r') ++pos_;
    if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
    ++line_;
    return line;
  }
  //! 1-based number of the line last returned by next().
  [[nodiscard]] std::size_t line() const noexcept { return line_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
};

struct Reader {
  const std::string& source;
  Trial& trial;

  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw FileError(source, "line " + std::to_string(line) + ": " + what);
  }
  void warn(std::string what) const { trial.warnings.push_back(std::move(what)); }
};

//! The header values of lines 2 and 3, by name ("DataRate" → "100.00").
class HeaderValues {
 public:
  HeaderValues(const Reader& r, std::string_view names_line, std::string_view values_line) {
    names_ = split_words(names_line);
    values_ = split_words(values_line);
    if (names_.size() != values_.size()) {
      r.warn("header line 3 has " + std::to_string(values_.size()) + " values for " +
             std::to_string(names_.size()) + " names on line 2; matched by position");
    }
  }
  [[nodiscard]] std::optional<std::string_view> get(std::string_view name) const {
    for (std::size_t i = 0; i < names_.size() && i < values_.size(); ++i) {
      if (names_[i] == name) return values_[i];
    }
    return std::nullopt;
  }

 private:
  std::vector<std::string_view> names_;
  std::vector<std::string_view> values_;
};

//! A header count ("487", "41", also "238.0"): nullopt when absent; an error when absurd.
std::optional<std::size_t> header_count(const Reader& r, const HeaderValues& h,
                                        std::string_view name, std::size_t max) {
  const auto text = h.get(name);
  if (!text) return std::nullopt;
  const auto value = parse_number(*text);
  if (!value || *value < 0 || *value != std::floor(*value) || *value > static_cast<double>(max)) {
    r.fail(3, std::string(name) + " '" + std::string(*text) + "' is not a count in 0.." +
                  std::to_string(max));
  }
  return static_cast<std::size_t>(*value);
}

bool valid_rate(std::optional<double> rate) {
  return rate && std::isfinite(*rate) && *rate > 0.0 && *rate <= 1e6;
}

void read_rate_and_units(const Reader& r, const HeaderValues& h) {
  const auto data_rate = h.get("DataRate");
  const auto rate = data_rate ? parse_number(*data_rate) : std::nullopt;
  if (valid_rate(rate)) {
    r.trial.rate = *rate;
  } else {
    const auto camera = h.get("CameraRate");
    const auto camera_rate = camera ? parse_number(*camera) : std::nullopt;
    if (!valid_rate(camera_rate)) {
      r.fail(3, data_rate ? "DataRate '" + std::string(*data_rate) + "' is not a positive rate"
                          : "no DataRate in the header");
    }
    r.trial.rate = *camera_rate;
    r.warn("DataRate missing or invalid; using CameraRate " + std::string(*camera));
  }
  const auto units = h.get("Units");
  if (!units) {
    r.warn("no Units in the header; assuming mm");
    r.trial.units = "mm";
  } else {
    r.trial.units = std::string(*units);
  }
  const auto factor = metres_per_unit(r.trial.units);
  if (!factor) r.fail(3, "unknown Units '" + r.trial.units + "'");
  r.trial.metres_per_unit = *factor;
}

//! Line 4: "Frame#  Time  L1 <tab><tab> L2 ..." → the non-empty names after the first two cells.
void read_labels(const Reader& r, std::string_view line, std::optional<std::size_t> declared) {
  const auto cells = line.find('\t') != std::string_view::npos ? split_cells(line) : split_words(line);
  if (cells.empty() || !trim(cells[0]).starts_with("Frame")) {
    r.fail(4, "expected the label row starting with 'Frame#'");
  }
  for (std::size_t i = 2; i < cells.size(); ++i) {
    if (!cells[i].empty()) r.trial.labels.emplace_back(cells[i]);
  }
  if (r.trial.labels.empty()) r.fail(4, "no marker labels");
  if (r.trial.labels.size() > kTrcMaxMarkers) {
    r.fail(4, std::to_string(r.trial.labels.size()) + " labels is more than " +
                  std::to_string(kTrcMaxMarkers));
  }
  if (declared && *declared != r.trial.labels.size()) {
    r.warn("NumMarkers says " + std::to_string(*declared) + " but line 4 has " +
           std::to_string(r.trial.labels.size()) + " labels; using the labels");
  }
}

//! True for the "X1 Y1 Z1 ..." row (its first non-empty cell starts with a letter).
bool is_coordinate_row(std::string_view line) {
  const auto words = split_words(line);
  return !words.empty() && !parse_number(words[0]).has_value();
}

//! Counters of the survivable oddities in the data rows, reported once each.
struct RowStats {
  std::size_t rows_with_extra_cells = 0;
  std::size_t frame_gaps = 0;
  std::size_t partial_markers = 0;
  std::optional<std::int64_t> previous_frame;
};

void read_row(const Reader& r, std::size_t line_no, std::string_view line, RowStats& stats) {
  const auto cells = line.find('\t') != std::string_view::npos ? split_cells(line) : split_words(line);
  const std::size_t n = r.trial.labels.size();
  // Frame# column: its first value is the trial's first frame; gaps are counted, not fatal.
  if (!cells.empty() && !cells[0].empty()) {
    const auto frame = parse_number(cells[0]);
    if (!frame || *frame != std::floor(*frame) || std::fabs(*frame) > 1e15) {
      r.fail(line_no, "Frame# '" + std::string(cells[0]) + "' is not a frame number");
    }
    const auto k = static_cast<std::int64_t>(*frame);
    if (!stats.previous_frame) {
      r.trial.first_frame = k;
    } else if (k != *stats.previous_frame + 1) {
      ++stats.frame_gaps;
    }
    stats.previous_frame = k;
  }
  for (std::size_t p = 0; p < n; ++p) {
    double xyz[3];
    int present = 0;
    for (std::size_t c = 0; c < 3; ++c) {
      const std::size_t col = 2 + 3 * p + c;
      if (col >= cells.size() || cells[col].empty()) continue;
      const auto v = parse_number(cells[col]);
      if (!v) {
        r.fail(line_no, "column " + std::to_string(col + 1) + " ('" + r.trial.labels[p] +
                            "'): '" + std::string(cells[col]) + "' is not a number");
      }
      xyz[c] = *v * r.trial.metres_per_unit;
      ++present;
    }
    const bool finite = present == 3 && std::isfinite(xyz[0]) && std::isfinite(xyz[1]) &&
                        std::isfinite(xyz[2]);
    if (present > 0 && present < 3) ++stats.partial_markers;
    r.trial.markers.push_back(finite ? Marker{xyz[0], xyz[1], xyz[2]} : Marker::missing());
  }
  const bool extra = std::any_of(cells.begin() + static_cast<std::ptrdiff_t>(std::min(cells.size(), 2 + 3 * n)),
                                 cells.end(), [](std::string_view c) { return !c.empty(); });
  if (extra) ++stats.rows_with_extra_cells;
  ++r.trial.frame_count;
}

void report_row_stats(const Reader& r, const RowStats& stats) {
  const std::string n = std::to_string(r.trial.labels.size());
  if (stats.rows_with_extra_cells > 0) {
    r.warn(std::to_string(stats.rows_with_extra_cells) + " rows have values beyond the " + n +
           " labelled markers; those columns are ignored");
  }
  if (stats.frame_gaps > 0) {
    r.warn("Frame# is not consecutive in " + std::to_string(stats.frame_gaps) + " rows");
  }
  if (stats.partial_markers > 0) {
    r.warn(std::to_string(stats.partial_markers) +
           " samples have only some of X/Y/Z; stored as missing");
  }
}

std::string_view expect_line(const Reader& r, LineCursor& lines, const char* what) {
  const auto line = lines.next();
  if (!line) r.fail(lines.line() + 1, std::string("file ends before ") + what + " (truncated?)");
  return *line;
}

}  // namespace

bool looks_like_trc(std::string_view head) noexcept {
  // A UTF-8 byte order mark is harmless; the magic word is not case-sensitive in practice.
  if (head.starts_with("\xEF\xBB\xBF")) head.remove_prefix(3);
  constexpr std::string_view kMagic = "pathfiletype";
  if (head.size() < kMagic.size()) return false;
  for (std::size_t i = 0; i < kMagic.size(); ++i) {
    const auto c = static_cast<unsigned char>(head[i]);
    if (static_cast<char>(c | 0x20) != kMagic[i]) return false;
  }
  return true;
}

Trial parse_trc(std::string_view text, const std::string& source) {
  Trial trial;
  trial.source = source;
  trial.format = "trc";
  const Reader r{source, trial};
  if (text.find('\0') != std::string_view::npos) {
    throw FileError(source, "not a TRC file (binary data)");
  }
  LineCursor lines(text);
  const auto first = lines.next();
  if (!first || !looks_like_trc(*first)) {
    r.fail(1, "not a TRC file (the first line does not start with PathFileType)");
  }
  const auto names = expect_line(r, lines, "the header names (line 2)");
  const auto values = expect_line(r, lines, "the header values (line 3)");
  const HeaderValues header(r, names, values);
  read_rate_and_units(r, header);
  const auto declared_markers = header_count(r, header, "NumMarkers", kTrcMaxMarkers);
  const auto declared_frames = header_count(r, header, "NumFrames", kTrcMaxFrames);
  if (const auto start = header_count(r, header, "OrigDataStartFrame", kTrcMaxFrames)) {
    trial.first_frame = static_cast<std::int64_t>(*start);
  }
  read_labels(r, expect_line(r, lines, "the marker labels (line 4)"), declared_markers);

  RowStats stats;
  const auto coords = expect_line(r, lines, "the X1 Y1 Z1 row (line 5)");
  if (!is_coordinate_row(coords)) {
    r.warn("line 5 is not the X1 Y1 Z1 row; read as data");
    read_row(r, lines.line(), coords, stats);
  }
  while (const auto line = lines.next()) {
    if (split_words(*line).empty()) continue;  // blank line 6, trailing blank lines
    read_row(r, lines.line(), *line, stats);
  }
  if (trial.frame_count == 0) r.fail(lines.line(), "no data rows (truncated?)");
  report_row_stats(r, stats);
  if (declared_frames && *declared_frames != trial.frame_count) {
    r.warn("NumFrames says " + std::to_string(*declared_frames) + " but the file has " +
           std::to_string(trial.frame_count) + " data rows; using the rows");
  }
  return trial;
}

Trial read_trc(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw FileError(source, "cannot read: " + ec.message());
  if (size > kTrcMaxFileBytes) {
    throw FileError(source, "file of " + std::to_string(size) + " bytes is too large for a TRC");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(source, "cannot open");
  std::string text(static_cast<std::size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) throw FileError(source, "read failed");
  return parse_trc(text, source);
}

}  // namespace legik
