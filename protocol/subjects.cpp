// Subjects of a recording: label prefixes and the C3D SUBJECTS group.
#include "protocol/subjects.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace legik {
namespace {

std::string_view label_prefix(std::string_view label) noexcept {
  const auto colon = label.rfind(':');
  return colon == std::string_view::npos ? std::string_view{} : label.substr(0, colon + 1);
}

std::string name_for(std::string_view prefix, std::span<const DeclaredSubject> declared) {
  for (const DeclaredSubject& d : declared) {
    if (d.prefix == prefix && !d.name.empty()) return d.name;
  }
  if (prefix.empty()) {
    // A file that says its labels carry no prefix and declares one subject names it so.
    if (declared.size() == 1 && declared.front().prefix.empty()) return declared.front().name;
    return {};
  }
  return std::string(prefix.substr(0, prefix.size() - 1));
}

}  // namespace

std::vector<Subject> find_subjects(const Trial& trial) {
  std::vector<Subject> subjects;
  for (std::size_t i = 0; i < trial.labels.size(); ++i) {
    const std::string_view prefix = label_prefix(trial.labels[i]);
    auto it = std::find_if(subjects.begin(), subjects.end(),
                           [&](const Subject& s) { return s.prefix == prefix; });
    if (it == subjects.end()) {
      subjects.push_back(Subject{name_for(prefix, trial.declared_subjects), std::string(prefix), {}});
      it = subjects.end() - 1;
    }
    it->points.push_back(i);
  }
  return subjects;
}

std::string subject_prefix(std::string_view name) { return name.empty() ? std::string() : std::string(name) + ":"; }

void push_solved_label(std::vector<std::string>& out, std::string_view prefix, std::string_view base,
                       std::string_view suffix) {
  const std::string stem = std::string(prefix) + std::string(base);
  std::string label = stem + std::string(suffix);
  for (int k = 2; std::find(out.begin(), out.end(), label) != out.end(); ++k) {
    label = stem + std::to_string(k) + std::string(suffix);
  }
  out.push_back(std::move(label));
}

Trial subject_trial(const Trial& trial, const Subject& subject) {
  Trial t;
  t.source = trial.source;
  t.format = trial.format;
  t.rate = trial.rate;
  t.first_frame = trial.first_frame;
  t.frame_count = trial.frame_count;
  t.units = trial.units;
  t.metres_per_unit = trial.metres_per_unit;
  t.warnings = trial.warnings;
  t.labels.reserve(subject.points.size());
  for (const std::size_t p : subject.points) t.labels.push_back(trial.labels.at(p).substr(subject.prefix.size()));
  t.markers.resize(trial.frame_count * subject.points.size());
  for (std::size_t k = 0; k < trial.frame_count; ++k) {
    const auto in = trial.frame(k);
    const auto out = t.frame(k);
    for (std::size_t j = 0; j < subject.points.size(); ++j) out[j] = in[subject.points[j]];
  }
  return t;
}

Trial combine_subjects(std::span<const SubjectPart> parts) {
  if (parts.empty()) throw std::invalid_argument("combine_subjects: no parts");
  Trial out;
  out.format = "c3d";
  out.rate = parts.front().trial->rate;
  out.units = parts.front().trial->units;
  out.metres_per_unit = parts.front().trial->metres_per_unit;
  out.first_frame = 1;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const SubjectPart& p = parts[i];
    if (p.trial == nullptr) throw std::invalid_argument("combine_subjects: part " + std::to_string(i) + " has no trial");
    if (p.name.empty() || p.name.find(':') != std::string::npos) {
      throw std::invalid_argument("combine_subjects: subject name \"" + p.name +
                                  "\" must be non-empty and without ':'");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (parts[j].name == p.name) throw std::invalid_argument("combine_subjects: subject \"" + p.name + "\" twice");
    }
    if (std::abs(p.trial->rate - out.rate) > 1e-9 * out.rate) {
      throw std::invalid_argument("combine_subjects: subject \"" + p.name + "\" is at " +
                                  std::to_string(p.trial->rate) + " Hz, the first at " +
                                  std::to_string(out.rate) + " Hz");
    }
    out.frame_count = std::max(out.frame_count, p.frame_shift + p.trial->frame_count);
    out.source += (i == 0 ? "" : " + ") + p.trial->source;
    out.declared_subjects.push_back(DeclaredSubject{p.name, p.name + ":"});
    for (const std::string& label : p.trial->labels) out.labels.push_back(p.name + ":" + label);
  }
  out.markers.assign(out.frame_count * out.labels.size(), Marker::missing());
  std::size_t column = 0;
  for (const SubjectPart& p : parts) {
    const std::size_t n = p.trial->labels.size();
    for (std::size_t k = 0; k < p.trial->frame_count; ++k) {
      const auto in = p.trial->frame(k);
      const auto dst = out.frame(k + p.frame_shift);
      for (std::size_t j = 0; j < n; ++j) {
        if (in[j].valid()) dst[column + j] = Marker{in[j].x + p.offset.x, in[j].y + p.offset.y, in[j].z + p.offset.z};
      }
    }
    column += n;
  }
  return out;
}

}  // namespace legik
