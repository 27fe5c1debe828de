#include "tools/input_file.hpp"

#include <array>
#include <fstream>

#include "tools/commands.hpp"

namespace legik::cli {
namespace {

//! C3D files start with the parameter block number and the 0x50 key byte.
bool looks_like_c3d(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 2> head{};
  return in.read(head.data(), head.size()) && head[1] == 0x50;
}

}  // namespace

InputFile load_input(const std::filesystem::path& path) {
  InputFile in;
  if (looks_like_c3d(path)) {
    in.c3d = read_c3d(path);
    in.trial = to_trial(in.c3d);
  } else {
    in.trial = load_trial(path);
    in.c3d = c3d_from_trial(in.trial);
  }
  return in;
}

std::filesystem::path sample_trial_path() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const auto& dir : {exe.parent_path() / "sample", exe.parent_path().parent_path() / "sample"}) {
      const auto p = dir / "synthetic_walk.c3d";
      if (std::filesystem::exists(p, ec)) return p;
    }
  }
  const auto built = std::filesystem::path(LEGIK_SAMPLE_DIR) / "synthetic_walk.c3d";
  if (std::filesystem::exists(built, ec)) return built;
  throw UsageError("-t: the bundled sample synthetic_walk.c3d was not found next to the legik executable (" +
                   (exe.parent_path() / "sample").string() + ") nor in " + LEGIK_SAMPLE_DIR +
                   "; build the legik_sample target");
}

}  // namespace legik::cli
