// libFuzzer target: parse_c3d() on arbitrary bytes returns a consistent file or throws
// legik::FileError; a file that parses converts to a Trial, re-encodes, and the re-encoded bytes
// parse again to the same point data (the writer's round trip). Anything else is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "protocol/c3d_file.hpp"
#include "protocol/file_error.hpp"

namespace {

bool same_value(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  legik::C3dFile file;
  try {
    file = legik::parse_c3d(bytes, "fuzz.c3d");
  } catch (const legik::FileError&) {
    return 0;  // rejected with a message: the expected outcome for most inputs
  }
  if (file.points.size() != file.frame_count * file.point_count) std::abort();
  const legik::Trial trial = legik::to_trial(file);
  if (trial.markers.size() != trial.frame_count * trial.labels.size()) std::abort();
  if (file.frame_count == 0 || file.frame_count * file.point_count > 100000) return 0;
  std::vector<std::byte> again;
  try {
    again = legik::encode_c3d(file);
  } catch (const legik::FileError&) {
    return 0;  // e.g. a file that cannot be re-encoded as Intel float: refused with a message
  }
  const legik::C3dFile reread = legik::parse_c3d(again, "fuzz-reencoded.c3d");
  if (reread.points.size() != file.points.size()) std::abort();
  for (std::size_t i = 0; i < file.points.size(); ++i) {
    const auto& a = file.points[i];
    const auto& b = reread.points[i];
    if (!same_value(a.x, b.x) || !same_value(a.y, b.y) || !same_value(a.z, b.z)) std::abort();
  }
  return 0;
}
