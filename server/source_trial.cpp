#include "server/source_trial.hpp"

#include <stdexcept>

#include "solver/synthetic_trial.hpp"

namespace legik::server {

Trial make_source_trial(const SourceConfig& source) {
  if (source.kind == "replay") return load_trial(source.file);
  if (source.kind != "synthetic") {
    throw std::invalid_argument("source kind '" + source.kind + "' is not a file or synthetic source");
  }
  const SyntheticSourceConfig& s = source.synthetic;
  SynthOptions options;
  options.rate = s.rate_hz;
  options.seconds = s.seconds;
  options.noise_mm = s.noise_mm;
  options.seed = s.seed;
  const auto set = parse_marker_set(s.marker_set);
  const auto motion = parse_motion(s.motion);
  if (!set) throw std::invalid_argument("unknown synthetic marker set '" + s.marker_set + "'");
  if (!motion) throw std::invalid_argument("unknown synthetic motion '" + s.motion + "'");
  options.marker_set = *set;
  options.motion = *motion;
  Trial trial = make_synthetic_trial(options);
  trial.source = "synthetic " + s.motion + " (" + s.marker_set + ")";
  return trial;
}

}  // namespace legik::server
