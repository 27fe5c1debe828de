// libFuzzer target: parse_trc() on arbitrary bytes must return a consistent Trial or throw
// legik::FileError; anything else (crash, hang, other exception, sanitizer report) is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "protocol/file_error.hpp"
#include "protocol/trc_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const legik::Trial t = legik::parse_trc(text, "fuzz.trc");
    if (t.markers.size() != t.frame_count * t.labels.size() || t.labels.empty() ||
        t.frame_count == 0 || !(t.rate > 0.0)) {
      std::abort();
    }
  } catch (const legik::FileError&) {
    // Rejected with a message: the expected outcome for most inputs.
  }
  return 0;
}
