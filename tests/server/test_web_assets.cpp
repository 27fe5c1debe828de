#include "server/web_assets.hpp"

#include <gtest/gtest.h>

namespace legik::server {
namespace {

TEST(WebAssets, TheDashboardIsEmbeddedAndServedAtTheRoot) {
  WebAsset index;
  ASSERT_TRUE(find_web_asset("/", index));
  EXPECT_EQ(index.content_type, "text/html; charset=utf-8");
  EXPECT_NE(index.body.find("dashboard.js"), std::string_view::npos);
  EXPECT_NE(index.body.find("/stream"), std::string_view::npos);
  WebAsset same;
  ASSERT_TRUE(find_web_asset("/index.html", same));
  EXPECT_EQ(same.etag, index.etag);
  EXPECT_EQ(index.etag.size(), 42u);  // quoted SHA-1
  WebAsset js;
  ASSERT_TRUE(find_web_asset("/dashboard.js", js));
  EXPECT_EQ(js.content_type, "text/javascript; charset=utf-8");
  EXPECT_NE(js.etag, index.etag);
}

TEST(WebAssets, OnlyExactEmbeddedNamesMatch) {
  WebAsset a;
  EXPECT_FALSE(find_web_asset("/../CMakeLists.txt", a));
  EXPECT_FALSE(find_web_asset("/web/index.html", a));
  EXPECT_FALSE(find_web_asset("index.html", a));
  EXPECT_FALSE(find_web_asset("/index.html/", a));
  EXPECT_FALSE(find_web_asset("", a));
  EXPECT_FALSE(find_web_asset("/%2e%2e/etc/passwd", a));
}

TEST(WebAssets, EveryFileHasAKnownTypeAndItsBytes) {
  for (const EmbeddedFile& f : embedded_web_files()) {
    EXPECT_NE(content_type_for(f.name), "application/octet-stream") << f.name;
    EXPECT_GT(f.size, 0u) << f.name;
    EXPECT_EQ(f.data[f.size], 0) << f.name << ": the generator's terminator";
  }
  EXPECT_EQ(content_type_for("x.css"), "text/css; charset=utf-8");
  EXPECT_EQ(content_type_for("x.bin"), "application/octet-stream");
}

TEST(WebAssets, CspAllowsOnlyThisServer) {
  EXPECT_EQ(dashboard_csp("127.0.0.1:8080"),
            "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; "
            "connect-src 'self' ws://127.0.0.1:8080; base-uri 'none'; form-action 'none'; "
            "frame-ancestors 'none'");
  // A Host header with anything but host:port characters is not echoed into the policy.
  const std::string odd = dashboard_csp("x; script-src *");
  EXPECT_NE(odd.find("connect-src 'self';"), std::string::npos);
  EXPECT_EQ(odd.find("script-src *"), std::string::npos);
  EXPECT_NE(dashboard_csp("[::1]:80").find("ws://[::1]:80"), std::string::npos);
}

}  // namespace
}  // namespace legik::server
