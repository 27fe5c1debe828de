#include "tests/support/test_data.hpp"

#include <cstdlib>
#include <string_view>

#include <unistd.h>

namespace legik::test {

std::optional<std::filesystem::path> data_dir() {
  std::filesystem::path root;
  if (const char* env = std::getenv("LEGIK_TEST_DATA"); env != nullptr && *env != '\0') {
    root = env;
  } else {
    root = std::filesystem::path(LEGIK_SOURCE_DIR) / ".." / "shared" / "data";
  }
  std::error_code ec;
  if (!std::filesystem::is_directory(root, ec)) return std::nullopt;
  return std::filesystem::canonical(root, ec);
}

bool data_required() {
  const char* env = std::getenv("LEGIK_REQUIRE_TEST_DATA");
  return env != nullptr && std::string_view(env) == "1";
}

std::filesystem::path cli_path() { return LEGIK_CLI_PATH; }

std::filesystem::path scratch_dir(const std::string& name) {
  // One directory per process: ctest -j runs each test in its own process, and two tests that
  // ask for the same name must not delete each other's files.
  auto dir = std::filesystem::path(LEGIK_SCRATCH_DIR) / (name + "." + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace legik::test
