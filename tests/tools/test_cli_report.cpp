// `legik solve --report`: the HTML report rendered by headless Chromium has its plots drawn.
#include <cstdlib>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/run_cli.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

std::string chromium_path() {
  if (const char* env = std::getenv("LEGIK_CHROMIUM"); env != nullptr && *env != '\0') return env;
  return "/usr/bin/chromium";
}

bool browser_required() {
  const char* env = std::getenv("LEGIK_REQUIRE_BROWSER");
  return env != nullptr && std::string(env) == "1";
}

//! Renders `html` headless (fresh profile, no network services) and returns the rendered DOM.
std::string render_dom(const std::filesystem::path& html, const std::filesystem::path& work) {
  const std::string cmd = "timeout 120 '" + chromium_path() +
                          "' --headless --no-sandbox --disable-gpu --disable-background-networking "
                          "--disable-component-update --disable-sync --no-first-run --user-data-dir='" +
                          (work / "profile").string() + "' --dump-dom 'file://" + html.string() + "' >'" +
                          (work / "dom.html").string() + "' 2>'" + (work / "chromium.log").string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << test::read_file(work / "chromium.log");
  return test::read_file(work / "dom.html");
}

TEST(CliReport, ChromiumRendersEveryPlot) {
  if (!std::filesystem::exists(chromium_path())) {
    if (browser_required()) FAIL() << chromium_path() << " not found and LEGIK_REQUIRE_BROWSER=1";
    GTEST_SKIP() << chromium_path() << " not found (apt-get install chromium, or set LEGIK_CHROMIUM)";
  }
  const auto dir = test::scratch_dir("cli_report");
  const auto report = dir / "report.html";
  const auto r = test::run_cli({"solve", LEGIK_SAMPLE_TRIAL, (dir / "out.c3d").string(),
                                "--joints-left={LASI;LKNE;LHEE;LTOE}", "--joints-right={RASI;RKNE;RHEE;RTOE}",
                                "--results", (dir / "res").string(), "--report", report.string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = test::read_file(report);
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg")) << "the report must not load anything";
  EXPECT_EQ(html.find("<script"), std::string::npos);
  const std::string dom = render_dom(report, dir);
  // 4 joints x 2 error plots + 2 segment plots + 2 legs x 3 planes.
  const std::regex svg("<svg[^>]*class=\"plot\"");
  EXPECT_EQ(std::distance(std::sregex_iterator(dom.begin(), dom.end(), svg), std::sregex_iterator()), 8 + 2 + 6);
  // Every series is a drawn path with many points (the sample has 2000 frames).
  const std::regex path("<path class=\"series\"[^>]* d=\"([^\"]*)\"");
  std::size_t paths = 0;
  for (auto it = std::sregex_iterator(dom.begin(), dom.end(), path); it != std::sregex_iterator(); ++it) {
    const std::string d = (*it)[1];
    EXPECT_GT(std::count(d.begin(), d.end(), 'L'), 500) << d.substr(0, 80);
    ++paths;
  }
  // Error plots: 4 x (1 + 3) series; segments: 2 x 3; planes: 2 legs x 3 planes x 4 series.
  EXPECT_EQ(paths, 16u + 6u + 24u);
}

}  // namespace
}  // namespace legik
