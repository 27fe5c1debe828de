#include "server/http_routes.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/server/stream_fixture.hpp"

namespace legik::server {
namespace {

TEST(HttpRoutes, OriginDefaultsToTheSameHost) {
  const std::vector<std::string> none;
  EXPECT_TRUE(origin_allowed("", "127.0.0.1:8080", none));  // not a browser
  EXPECT_TRUE(origin_allowed("http://127.0.0.1:8080", "127.0.0.1:8080", none));
  EXPECT_FALSE(origin_allowed("http://evil.example", "127.0.0.1:8080", none));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1:9999", "127.0.0.1:8080", none));
  EXPECT_FALSE(origin_allowed("null", "127.0.0.1:8080", none));
  EXPECT_TRUE(origin_allowed("http://localhost:8080", "localhost:8080", none));
  EXPECT_TRUE(origin_allowed("http://[::1]:8080", "[::1]:8080", none));
  EXPECT_TRUE(origin_allowed("http://192.168.1.20:8080", "192.168.1.20:8080", none));
}

// DNS rebinding: a page of attacker.example whose name is re-pointed at 127.0.0.1 sends
// "Host: attacker.example"; only IP literals, localhost and configured names are served.
TEST(HttpRoutes, HostMustBeAnAddressLocalhostOrAConfiguredName) {
  const std::vector<std::string> none;
  EXPECT_TRUE(host_allowed("", none));  // HTTP/1.0 tools send none
  EXPECT_TRUE(host_allowed("127.0.0.1:8080", none));
  EXPECT_TRUE(host_allowed("127.0.0.1", none));
  EXPECT_TRUE(host_allowed("[::1]:8080", none));
  EXPECT_TRUE(host_allowed("localhost:8080", none));
  EXPECT_TRUE(host_allowed("LocalHost", none));
  EXPECT_TRUE(host_allowed("192.168.1.20:8080", none));
  EXPECT_FALSE(host_allowed("attacker.example", none));
  EXPECT_FALSE(host_allowed("attacker.example:8080", none));
  EXPECT_FALSE(host_allowed("localhost.attacker.example", none));
  EXPECT_FALSE(host_allowed("127.0.0.1.nip.io:8080", none));
  const std::vector<std::string> lab{"mocap-pc.lab"};
  EXPECT_TRUE(host_allowed("mocap-pc.lab:8080", lab));
  EXPECT_TRUE(host_allowed("MOCAP-PC.lab", lab));
  EXPECT_FALSE(host_allowed("attacker.example", lab));
  EXPECT_TRUE(host_allowed("attacker.example", std::vector<std::string>{"*"}));
}

TEST(HttpRoutes, OriginOfARebindableNameIsRefusedByDefault) {
  const std::vector<std::string> none;
  EXPECT_FALSE(origin_allowed("http://evil.example:8080", "evil.example:8080", none));
  EXPECT_FALSE(origin_allowed("http://mocap-pc:8080", "mocap-pc:8080", none));
  EXPECT_TRUE(origin_allowed("http://mocap-pc:8080", "mocap-pc:8080", {"http://mocap-pc:8080"}));
}

TEST(HttpRoutes, OriginAllowList) {
  const std::vector<std::string> list = {"http://localhost:3000"};
  EXPECT_TRUE(origin_allowed("http://localhost:3000", "127.0.0.1:8080", list));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1:8080", "127.0.0.1:8080", list));  // list replaces the default
  EXPECT_TRUE(origin_allowed("http://anything", "h:1", {"*"}));
}

TEST(HttpRoutes, SubprotocolListIsCommaSeparated) {
  EXPECT_TRUE(offers_subprotocol("legik.v1", kSubprotocol));
  EXPECT_TRUE(offers_subprotocol("chat, legik.v1", kSubprotocol));
  EXPECT_TRUE(offers_subprotocol(" legik.v1 ,x", kSubprotocol));
  EXPECT_FALSE(offers_subprotocol("legik.v2", kSubprotocol));
  EXPECT_FALSE(offers_subprotocol("", kSubprotocol));
}

TEST(HttpRoutes, Health) {
  asio::io_context io;
  const StreamInfo info = test::two_chain_stream();
  Metrics metrics;
  metrics.counters.frames_published = 42;
  WsPublisher publisher(info, metrics);
  ServerContext ctx(io, info, metrics, publisher, nullptr);
  ctx.server_name = "legikd 0.1.0";
  ctx.live_sessions = 3;
  const auto health = nlohmann::json::parse(health_json(ctx));
  EXPECT_EQ(health["status"], "ok");
  EXPECT_EQ(health["frames"], 42);
  EXPECT_EQ(health["source"]["kind"], "synthetic");
  EXPECT_EQ(health["source"]["state"], "running");
  EXPECT_EQ(health["sessions"], 3);  // WebSocket session objects alive (leak check of e2e_ws_faults)
}

}  // namespace
}  // namespace legik::server
