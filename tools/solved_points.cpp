#include "tools/solved_points.hpp"

#include "protocol/subjects.hpp"

namespace legik::cli {
namespace {

//! The marker behind chain joint j of a leg: the chain label, or the compared point's marker. The
//! thesis model's "sacrum" root and the heel-less chain's "hip" (regressed) are no marker.
std::string joint_marker(const SolvedTrial& run, std::size_t leg, std::size_t j) {
  const LegLayout& layout = run.layouts[leg];
  const auto& chain = run.chain_labels[leg];
  const bool computed = layout.joint_names[j] == "sacrum" || layout.joint_names[j] == "hip";
  if (j < chain.size() && !chain[j].empty() && run.model == "thesis" && !computed) {
    return chain[j];
  }
  for (std::size_t p = 0; p < layout.point_names.size(); ++p) {
    if (layout.point_names[p] == layout.joint_names[j] && p < layout.point_markers.size()) {
      return layout.point_markers[p];
    }
  }
  return {};
}

//! The compared points written as estimates: those of a model whose compared points are not its
//! chain joints (the tracked model's knee marker, predicted from the solved knee through the
//! calibrated offset) and that have a marker. The thesis model's points are its joints.
std::vector<std::size_t> estimate_points(const SolvedTrial& run, std::size_t leg) {
  std::vector<std::size_t> out;
  if (run.model == "thesis") return out;
  const LegLayout& layout = run.layouts[leg];
  for (std::size_t p = 0; p < layout.point_names.size() && p < layout.point_markers.size(); ++p) {
    if (!layout.point_markers[p].empty()) out.push_back(p);
  }
  return out;
}

}  // namespace

std::vector<std::string> solved_point_labels(const SolvedTrial& run) {
  std::vector<std::string> out;
  for (std::size_t leg = 0; leg < 2; ++leg) {
    const LegLayout& layout = run.layouts[leg];
    for (std::size_t j = 0; j < layout.joint_names.size(); ++j) {
      const std::string marker = joint_marker(run, leg, j);
      const std::string base = marker.empty() ? std::string(leg == 0 ? "L_" : "R_") + layout.joint_names[j] : marker;
      // Both chains may use the same point (e.g. a shared root): keep the labels unique.
      push_solved_label(out, run.subject_prefix, base, "_" + run.algorithm);
    }
  }
  for (std::size_t leg = 0; leg < 2; ++leg) {
    for (std::size_t p : estimate_points(run, leg)) {
      push_solved_label(out, run.subject_prefix, run.layouts[leg].point_markers[p], "_est_" + run.algorithm);
    }
  }
  return out;
}

void add_solved_points(C3dFile& file, const SolvedTrial& run) {
  const std::vector<std::string> labels = solved_point_labels(run);
  std::vector<std::string> descriptions;
  for (std::size_t leg = 0; leg < 2; ++leg) {
    for (const auto& joint : run.layouts[leg].joint_names) {
      descriptions.push_back(std::string(kLegNames[leg]) + " " + joint + " solved by legik " + run.algorithm);
    }
  }
  for (std::size_t leg = 0; leg < 2; ++leg) {
    for (std::size_t p : estimate_points(run, leg)) {
      descriptions.push_back(run.layouts[leg].point_markers[p] + " as the " + run.model + " model estimates it (" +
                             run.algorithm + "; its errors are measured from this)");
    }
  }
  std::vector<Marker> points;
  points.reserve(file.frame_count * labels.size());
  for (std::size_t f = 0; f < file.frame_count; ++f) {
    for (std::size_t leg = 0; leg < 2; ++leg) {
      const std::size_t n = run.layouts[leg].joint_names.size();
      const LegResult* r = f < run.frames.size() ? &run.frames[f].legs[leg] : nullptr;
      const bool solved = r != nullptr && r->status != SolveStatus::InvalidInput;
      for (std::size_t j = 0; j < n; ++j) {
        points.push_back(solved && j < r->joint_count && all_finite(r->joints[j]) ? to_marker(r->joints[j])
                                                                                   : Marker::missing());
      }
    }
    for (std::size_t leg = 0; leg < 2; ++leg) {
      const LegResult* r = f < run.frames.size() ? &run.frames[f].legs[leg] : nullptr;
      const bool solved = r != nullptr && r->status != SolveStatus::InvalidInput;
      for (std::size_t p : estimate_points(run, leg)) {
        points.push_back(solved && p < r->point_count && all_finite(r->estimated[p]) ? to_marker(r->estimated[p])
                                                                                      : Marker::missing());
      }
    }
  }
  add_points(file, labels, descriptions, points);
}

}  // namespace legik::cli
