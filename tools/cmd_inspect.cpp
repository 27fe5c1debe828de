// legik inspect FILE [--json] [--frame K]: what a C3D or TRC file holds.
//
// JSON keys (exactly): processor, storage, points, frames, first_frame, rate, units, labels,
// warnings, and with --frame K also frame: [[x, y, z, residual], ...] in the file's own units.
// A value the file stores as NaN is written as null. C3D samples are given as stored (an
// invalid point keeps its coordinates and its negative residual); a missing TRC sample is
// [null, null, null, -1] and a present one has residual 0.
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "protocol/c3d_file.hpp"
#include "protocol/file_error.hpp"
#include "protocol/subjects.hpp"
#include "protocol/trc_reader.hpp"
#include "config/chain_config.hpp"
#include "config/leg_setup.hpp"
#include "protocol/trial.hpp"
#include "solver/leg_model.hpp"
#include "solver/marker_sets.hpp"
#include "tools/commands.hpp"

namespace legik::cli {
namespace {

using Row = std::array<double, 4>;

//! What inspect prints, whatever the format.
struct Summary {
  std::string file;
  std::string processor;
  std::string storage;
  std::size_t points = 0;
  std::size_t frames = 0;
  std::int64_t first_frame = 0;
  double rate = 0.0;
  std::string units;
  std::vector<std::string> labels;
  std::vector<std::string> warnings;
  std::vector<Row> frame;  //!< only with --frame
  std::vector<DeclaredSubject> declared_subjects;  //!< C3D SUBJECTS group
};

//! A float as the shortest decimal that reads back as the same float, as a double
//! (so JSON shows 0.1, not 0.10000000149011612).
double shortest(float v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  *res.ptr = '\0';
  return std::strtod(buf.data(), nullptr);
}

void check_frame(std::size_t k, std::size_t frames, const std::string& file) {
  if (k >= frames) {
    throw UsageError(file + ": --frame " + std::to_string(k) + " is out of range (the file has " +
                     std::to_string(frames) + " frames, 0-based)");
  }
}

Summary from_c3d(const C3dFile& f, std::optional<std::size_t> frame) {
  Summary s;
  s.processor = std::string(to_string(f.processor));
  s.storage = std::string(to_string(f.storage));
  s.points = f.point_count;
  s.frames = f.frame_count;
  s.first_frame = f.first_frame;
  s.rate = shortest(static_cast<float>(f.rate));
  s.units = f.point_units();
  s.labels = f.point_labels();
  s.declared_subjects = declared_subjects(f);
  s.warnings = f.warnings;
  if (frame) {
    check_frame(*frame, f.frame_count, f.source);
    for (std::size_t p = 0; p < f.point_count; ++p) {
      const C3dSample& x = f.sample(*frame, p);
      s.frame.push_back({shortest(x.x), shortest(x.y), shortest(x.z), shortest(x.residual)});
    }
  }
  return s;
}

Summary from_trc(const Trial& t, std::optional<std::size_t> frame) {
  Summary s;
  s.processor = "text";
  s.storage = "text";
  s.points = t.point_count();
  s.frames = t.frame_count;
  s.first_frame = t.first_frame;
  s.rate = t.rate;
  s.units = t.units;
  s.labels = t.labels;
  s.warnings = t.warnings;
  if (frame) {
    check_frame(*frame, t.frame_count, t.source);
    const double per_metre = 1.0 / t.metres_per_unit;
    for (const Marker& m : t.frame(*frame)) {
      if (!m.valid()) {
        s.frame.push_back({NAN, NAN, NAN, -1.0});
      } else {
        s.frame.push_back({m.x * per_metre, m.y * per_metre, m.z * per_metre, 0.0});
      }
    }
  }
  return s;
}

Summary summarize(const std::string& path, std::optional<std::size_t> frame) {
  std::string head(512, '\0');
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FileError(path, "cannot open file");
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
  }
  if (looks_like_trc(head)) {
    Summary s = from_trc(read_trc(path), frame);
    s.file = path;
    return s;
  }
  if (head.size() >= 2 && head[1] != 'P') {
    throw FileError(path, "neither a C3D file (byte 1 is not 0x50) nor a TRC file (no PathFileType line)", 1);
  }
  Summary s = from_c3d(read_c3d(path, C3dReadOptions{.analog = false}), frame);
  s.file = path;
  return s;
}

nlohmann::ordered_json number_or_null(double v) {
  return std::isnan(v) ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(v);
}

std::string to_json(const Summary& s, bool with_frame) {
  nlohmann::ordered_json j;
  j["processor"] = s.processor;
  j["storage"] = s.storage;
  j["points"] = s.points;
  j["frames"] = s.frames;
  j["first_frame"] = s.first_frame;
  j["rate"] = s.rate;
  j["units"] = s.units;
  j["labels"] = s.labels;
  j["warnings"] = s.warnings;
  if (with_frame) {
    j["frame"] = nlohmann::ordered_json::array();
    for (const Row& r : s.frame) {
      j["frame"].push_back({number_or_null(r[0]), number_or_null(r[1]), number_or_null(r[2]),
                            number_or_null(r[3])});
    }
  }
  // Labels and warnings come from the file: replace invalid UTF-8 rather than throw.
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string to_text(const Summary& s, std::optional<std::size_t> frame) {
  std::string out = "file:        " + s.file + "\n";
  out += "processor:   " + s.processor + "\n";
  out += "storage:     " + s.storage + "\n";
  out += "points:      " + std::to_string(s.points) + "\n";
  out += "frames:      " + std::to_string(s.frames) + "\n";
  out += "first_frame: " + std::to_string(s.first_frame) + "\n";
  out += "rate:        " + nlohmann::json(s.rate).dump() + " Hz\n";
  out += "units:       " + (s.units.empty() ? std::string("(none)") : s.units) + "\n";
  out += "labels:\n";
  for (std::size_t i = 0; i < s.labels.size(); ++i) {
    out += "  " + std::to_string(i) + "\t" + s.labels[i];
    if (frame && i < s.frame.size()) {
      for (double v : s.frame[i]) out += "\t" + (std::isnan(v) ? std::string("nan") : nlohmann::json(v).dump());
    }
    out += "\n";
  }
  out += "warnings:" + std::string(s.warnings.empty() ? " none\n" : "\n");
  for (const auto& w : s.warnings) out += "  - " + w + "\n";
  return out;
}

//! The people in the file (protocol/subjects.hpp): name, label prefix, points.
std::vector<Subject> subjects_of(const Summary& s) {
  Trial lite;
  lite.labels = s.labels;
  lite.declared_subjects = s.declared_subjects;
  return find_subjects(lite);
}

std::string subjects_text(const std::vector<Subject>& subjects) {
  std::string out = "subjects:\n";
  for (const Subject& sub : subjects) {
    out += "  " + (sub.name.empty() ? std::string("(unnamed)") : sub.name) + "\tprefix " +
           (sub.prefix.empty() ? std::string("(none)") : "'" + sub.prefix + "'") + "\t" +
           std::to_string(sub.points.size()) + " points\n";
  }
  return out;
}

//! The marker protocol that fits the labels best (or the one given), landmark -> label per side,
//! and what each leg model still lacks.
std::string auto_choice_text(std::span<const std::string> labels, const std::string& markerset);
std::string protocol_text(const Summary& s, const std::string& markerset) {
  std::optional<MarkerProtocol> given;
  if (is_protocol_file(markerset)) given = load_marker_protocol_file(markerset);
  ProtocolMatch m;
  if (given) {
    m = match_protocol(*given, s.labels);
  } else {
    const std::vector<ProtocolMatch> all = match_protocols(s.labels);
    m = all.front();
    if (!markerset.empty() && markerset != "auto") {
      for (const ProtocolMatch& c : all) {
        if (schema_markerset_name(c.protocol->name) == markerset) m = c;
      }
    }
  }
  const MarkerProtocol& p = given ? *given : *m.protocol;
  m.protocol = &p;
  const bool complete = m.missing_chain.empty() || m.missing_no_heel.empty() || m.missing_cluster.empty();
  std::string out = "marker protocol: " + p.name + (complete ? "" : " (closest; no chain of it is complete)") +
                    " [" + p.source + "]\n";
  if (!p.description.empty()) out += "  " + p.description + "\n";
  char line[160];
  std::snprintf(line, sizeof line, "  %-20s %-18s %s\n", "landmark", "left", "right");
  out += line;
  for (std::size_t i = 0; i < m.landmarks[0].size(); ++i) {
    const auto& l = m.landmarks[0][i].second;
    const auto& r = m.landmarks[1][i].second;
    std::snprintf(line, sizeof line, "  %-20s %-18s %s\n", m.landmarks[0][i].first.c_str(), l.empty() ? "-" : l.c_str(),
                  r.empty() ? "-" : r.c_str());
    out += line;
  }
  auto missing = [](const std::vector<std::string>& v) {
    std::string t;
    for (const auto& e : v) t += (t.empty() ? "" : ", ") + e;
    return v.empty() ? std::string("complete") : "missing " + t;
  };
  out += "  thesis chain: " + missing(m.missing_chain) + "\n";
  out += "  no-heel chain (hip -> knee -> ankle -> toe, hip regressed from the ASIS): " + missing(m.missing_no_heel) + "\n";
  out += "  tracked:      " + missing(m.missing_tracked) + "\n";
  out += "  cluster (pelvis, thigh, shank and foot clusters of 3+, functional joint centres): " +
         missing(m.missing_cluster) + "\n";
  return out + auto_choice_text(s.labels, markerset);
}

//! What `legik solve` with no chain flags would run on these labels: the model --model auto picks
//! and the marker set of its chain (or that none is found).
std::string auto_choice_text(std::span<const std::string> labels, const std::string& markerset) {
  ChainConfig c;
  if (!markerset.empty()) c.markerset = markerset;
  std::string why;
  const ChainConfig r = resolve_model(c, labels, &why);
  std::string out = "auto choice: model " + r.model + (r.model == "thesis" ? " / " + r.variant : "") + " (" + why + ")\n";
  if (c.markerset != "auto") return out + "  marker set: " + c.markerset + " (given)\n";
  try {
    const MarkerNeeds needs = r.model == "tracked"   ? MarkerNeeds::Tracked
                              : r.model == "cluster" ? MarkerNeeds::Cluster
                                                     : MarkerNeeds::Chain;
    const DetectedMarkerSet d = detect_marker_set(labels, needs);
    out += "  " + d.reason + "\n";
  } catch (const std::invalid_argument&) {
    const std::string note = unsupported_labels_note(labels);
    out += "  no chain of any protocol is complete" + (note.empty() ? "" : " (" + note + ")") +
           ": legik solve needs --joints-left/--joints-right\n";
  }
  return out;
}

//! For a file --model auto solves with the segment-cluster model: how calibration places the joint
//! centres (SCoRE / SARA, or the regression hip when the window moves the hip too little).
std::string cluster_calibration_text(const std::string& file, const std::string& markerset) {
  Trial trial = load_trial(file);
  ChainConfig c;
  if (!markerset.empty()) c.markerset = markerset;
  if (resolve_model(c, trial.labels).model != "cluster") return {};
  try {
    const auto setup = make_leg_setup(c, trial, nullptr, {ChainOrigin{"", ""}, ChainOrigin{"", ""}});
    if (!setup) return {};
    LegTracker tracker(setup->model, trial.labels);
    const CalibrationSummary summary = tracker.calibrate(trial, setup->options.window);
    return "  calibration: " + summary.note + "\n";
  } catch (const std::invalid_argument& e) {
    return std::string("  calibration fails: ") + e.what() + "\n";
  }
}

}  // namespace

void add_inspect(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("inspect", "Summarise a C3D or TRC file (chosen by content)");
  struct Options {
    std::string file;
    bool json = false;
    std::optional<std::int64_t> frame;
    std::string markerset;
  };
  auto opts = std::make_shared<Options>();
  cmd->add_option("FILE", opts->file, "C3D or TRC file")->required();
  cmd->add_flag("--json", opts->json, "one JSON object instead of text");
  cmd->add_option("--frame", opts->frame, "also print frame K (0-based) in the file's units");
  cmd->add_option("--markerset", opts->markerset,
                  "show how this protocol (a name or FILE.json) matches, instead of the best one (text output)");
  cmd->callback([opts, &exit_code] {
    std::optional<std::size_t> frame;
    if (opts->frame) {
      if (*opts->frame < 0) throw UsageError("--frame must be >= 0 (got " + std::to_string(*opts->frame) + ")");
      frame = static_cast<std::size_t>(*opts->frame);
    }
    const Summary s = summarize(opts->file, frame);
    std::string out;
    if (opts->json) {
      out = to_json(s, frame.has_value()) + "\n";
    } else {
      out = to_text(s, frame);
      const std::vector<Subject> subjects = subjects_of(s);
      out += subjects_text(subjects);
      if (subjects.size() <= 1) {
        out += protocol_text(s, opts->markerset) + cluster_calibration_text(opts->file, opts->markerset);
      } else {
        // Several people: each matched on its own labels, as solve and bench do.
        for (const Subject& sub : subjects) {
          Summary own = s;
          own.labels.clear();
          for (const std::size_t p : sub.points) own.labels.push_back(s.labels[p].substr(sub.prefix.size()));
          out += "subject " + (sub.name.empty() ? std::string("(unnamed)") : sub.name) + ": " +
                 protocol_text(own, opts->markerset);
        }
      }
    }
    std::fwrite(out.data(), 1, out.size(), stdout);
    exit_code = 0;
  });
}

}  // namespace legik::cli
