// C3dFile <-> Trial: unit conversion to metres at the edge, validity rules, appended points.
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "protocol/c3d_file.hpp"
#include "protocol/c3d_internal.hpp"

namespace legik {
namespace {

constexpr double kDefaultMetresPerUnit = 1e-3;  // mm: what C3D writers use when they say nothing

bool is_missing(const C3dSample& s) noexcept {
  if (!(s.residual >= 0.0F)) return true;  // negative or NaN residual
  // The residual word is a signed 16-bit value (camera mask byte, residual byte; negative =
  // invalid). Some float-format writers store it as its unsigned value (-1 as 65535.0F, e.g. the
  // Motion Lab Systems EMG Analysis output c3d.org sample23): an integer in [32768, 65535] is
  // that word with its sign bit set.
  if (s.residual >= 32768.0F && s.residual <= 65535.0F && s.residual == std::floor(s.residual)) return true;
  if (!std::isfinite(s.x) || !std::isfinite(s.y) || !std::isfinite(s.z)) return true;
  return s.x == 0.0F && s.y == 0.0F && s.z == 0.0F && s.residual == 0.0F;
}

//! Metres per unit of the file, with a warning when POINT:UNITS is absent or unknown.
double file_metres_per_unit(const C3dFile& file, std::vector<std::string>* warnings) {
  const std::string units = file.point_units();
  if (const auto f = metres_per_unit(units)) return *f;
  if (warnings != nullptr) {
    warnings->push_back(units.empty() ? "POINT:UNITS is missing; assuming mm"
                                      : "POINT:UNITS \"" + units + "\" is unknown; assuming mm");
  }
  return kDefaultMetresPerUnit;
}

}  // namespace

std::vector<DeclaredSubject> declared_subjects(const C3dFile& file) {
  std::vector<DeclaredSubject> out;
  const C3dParameter* names = file.find("SUBJECTS", "NAMES");
  if (names == nullptr || names->type != C3dType::Char) return out;
  std::vector<std::string> prefixes;
  const C3dParameter* uses = file.find("SUBJECTS", "USES_PREFIXES");
  const bool use_prefixes = uses == nullptr || uses->number().value_or(1.0) != 0.0;
  if (const C3dParameter* p = file.find("SUBJECTS", "LABEL_PREFIXES"); use_prefixes && p != nullptr &&
                                                                      p->type == C3dType::Char) {
    prefixes = p->strings();
  }
  const std::vector<std::string> list = names->strings();
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (list[i].empty()) continue;
    out.push_back(DeclaredSubject{list[i], i < prefixes.size() ? prefixes[i] : std::string{}});
  }
  return out;
}

Trial to_trial(const C3dFile& file) {
  Trial t;
  t.source = file.source;
  t.format = "c3d";
  t.labels = file.point_labels();
  t.rate = file.rate;
  t.first_frame = file.first_frame;
  t.frame_count = file.frame_count;
  t.warnings = file.warnings;
  t.units = file.point_units();
  t.metres_per_unit = file_metres_per_unit(file, &t.warnings);
  if (t.units.empty() || !metres_per_unit(t.units)) t.units = "mm";
  t.declared_subjects = declared_subjects(file);
  const double k = t.metres_per_unit;
  t.markers.resize(file.points.size());
  for (std::size_t i = 0; i < file.points.size(); ++i) {
    const C3dSample& s = file.points[i];
    if (is_missing(s)) continue;  // stays Marker::missing()
    t.markers[i] = Marker{s.x * k, s.y * k, s.z * k};
  }
  return t;
}

C3dFile c3d_from_trial(const Trial& trial) {
  if (trial.markers.size() != trial.frame_count * trial.labels.size()) {
    throw std::invalid_argument("trial holds " + std::to_string(trial.markers.size()) +
                                " markers, expected frame_count x labels");
  }
  C3dFile f;
  f.source = trial.source;
  f.processor = C3dProcessor::Intel;
  f.storage = C3dStorage::Float;
  f.scale = -1.0F;
  f.rate = trial.rate;
  f.first_frame = trial.first_frame;
  f.frame_count = trial.frame_count;
  f.groups.push_back(C3dGroup{1, "POINT", "3-D point parameters", false, {}});
  f.groups.push_back(C3dGroup{2, "ANALOG", "Analog data parameters", false, {}});
  f.groups.push_back(C3dGroup{3, "TRIAL", "Trial information", false, {}});
  const bool known = metres_per_unit(trial.units).has_value();
  f.group("POINT").set(C3dParameter::make_string("UNITS", known ? trial.units : "mm"));
  f.group("ANALOG").set(C3dParameter::make_int16("USED", std::array<std::int16_t, 1>{0}));
  f.group("ANALOG").set(C3dParameter::make_float("RATE", std::array{static_cast<float>(trial.rate)}));
  f.point_count = 0;
  f.points.clear();
  c3d::set_continued_strings(f, "LABELS", {});
  c3d::set_continued_strings(f, "DESCRIPTIONS", {});
  add_points(f, trial.labels, {}, trial.markers);
  if (!trial.declared_subjects.empty()) {
    std::vector<std::string> names;
    std::vector<std::string> prefixes;
    bool any_prefix = false;
    for (const DeclaredSubject& d : trial.declared_subjects) {
      names.push_back(d.name);
      prefixes.push_back(d.prefix);
      any_prefix = any_prefix || !d.prefix.empty();
    }
    C3dGroup& g = f.group("SUBJECTS");
    g.description = "Subjects (people) in the trial";
    g.set(C3dParameter::make_int16("USED", std::array{static_cast<std::int16_t>(names.size())}));
    g.set(C3dParameter::make_strings("NAMES", names));
    g.set(C3dParameter::make_int16("USES_PREFIXES", std::array<std::int16_t, 1>{any_prefix ? std::int16_t{1} : std::int16_t{0}}));
    g.set(C3dParameter::make_strings("LABEL_PREFIXES", prefixes));
  }
  return f;
}

void add_points(C3dFile& file, std::span<const std::string> labels,
                std::span<const std::string> descriptions,
                std::span<const Marker> metres_frame_major) {
  const std::size_t added = labels.size();
  if (metres_frame_major.size() != file.frame_count * added) {
    throw std::invalid_argument("add_points: " + std::to_string(metres_frame_major.size()) +
                                " markers for " + std::to_string(added) + " labels x " +
                                std::to_string(file.frame_count) + " frames");
  }
  if (!descriptions.empty() && descriptions.size() != added) {
    throw std::invalid_argument("add_points: descriptions must be empty or one per label");
  }
  const double per_unit = 1.0 / file_metres_per_unit(file, nullptr);
  const std::size_t old_count = file.point_count;
  const std::size_t new_count = old_count + added;
  std::vector<C3dSample> points(file.frame_count * new_count);
  for (std::size_t k = 0; k < file.frame_count; ++k) {
    for (std::size_t i = 0; i < old_count; ++i) points[k * new_count + i] = file.sample(k, i);
    for (std::size_t i = 0; i < added; ++i) {
      const Marker& m = metres_frame_major[k * added + i];
      C3dSample& s = points[k * new_count + old_count + i];
      if (m.valid()) {
        s = {static_cast<float>(m.x * per_unit), static_cast<float>(m.y * per_unit),
             static_cast<float>(m.z * per_unit), 0.0F};
      }  // else the default sample: (0,0,0), residual -1
    }
  }
  auto all_labels = file.point_labels();
  auto all_descriptions = file.point_descriptions();
  all_labels.insert(all_labels.end(), labels.begin(), labels.end());
  if (descriptions.empty()) {
    all_descriptions.resize(new_count);
  } else {
    all_descriptions.insert(all_descriptions.end(), descriptions.begin(), descriptions.end());
  }
  file.points = std::move(points);
  file.point_count = new_count;
  c3d::set_continued_strings(file, "LABELS", all_labels);
  c3d::set_continued_strings(file, "DESCRIPTIONS", all_descriptions);
  file.group("POINT").set(
      C3dParameter::make_int16("USED", std::array{static_cast<std::int16_t>(new_count)}));
}

}  // namespace legik
