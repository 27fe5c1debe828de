#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace legik::test {

//! Root of the shared real-world data: $LEGIK_TEST_DATA, else <source dir>/../shared/data.
//! nullopt when that folder does not exist.
[[nodiscard]] std::optional<std::filesystem::path> data_dir();
//! True when LEGIK_REQUIRE_TEST_DATA=1 (CI): missing data then fails instead of skipping.
[[nodiscard]] bool data_required();
//! The path to the `legik` CLI binary built with the tests.
[[nodiscard]] std::filesystem::path cli_path();
//! A fresh, empty scratch directory for this test process (under the build tree; the name gets
//! the process id appended so parallel tests never share one).
[[nodiscard]] std::filesystem::path scratch_dir(const std::string& name);

}  // namespace legik::test

//! Declares `var` as the shared data root, or skips (fails under LEGIK_REQUIRE_TEST_DATA=1) the
//! current test with a message that says why.
#define LEGIK_TEST_DATA_OR_SKIP(var)                                                         \
  const auto var##_found = ::legik::test::data_dir();                                        \
  if (!var##_found) {                                                                        \
    if (::legik::test::data_required()) {                                                    \
      FAIL() << "shared test data not found (set LEGIK_TEST_DATA) and LEGIK_REQUIRE_TEST_DATA=1"; \
    } else {                                                                                 \
      GTEST_SKIP() << "shared test data not found: set LEGIK_TEST_DATA to ../shared/data";   \
    }                                                                                        \
  }                                                                                          \
  const std::filesystem::path var = *var##_found
