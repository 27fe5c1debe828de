#include "server/server_config.hpp"
#include "server/replay_speed.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config/config_error.hpp"
#include "server/natnet_source.hpp"

namespace legik::server {
namespace {

std::string error_of(std::string_view text) {
  try {
    (void)parse_server_config(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ServerConfig, DefaultsServeTheSyntheticTrialOnLoopback) {
  const ServerConfig c = parse_server_config("{}");
  EXPECT_EQ(c.source.kind, "synthetic");
  EXPECT_EQ(c.outputs.listen, "127.0.0.1:8080");
  EXPECT_DOUBLE_EQ(c.budget_us, 1000.0);
  EXPECT_DOUBLE_EQ(c.prewarm_us, 100.0);
  EXPECT_DOUBLE_EQ(parse_server_config(R"({"prewarm_us": 0})").prewarm_us, 0.0);
  EXPECT_EQ(c.outputs.ws_queue, 8u);
  EXPECT_EQ(c.outputs.ws_threads, 0u);  // auto: cores - 1
  EXPECT_TRUE(c.outputs.ws_direct);
  EXPECT_DOUBLE_EQ(c.outputs.ws_keepalive_s, 150.0);
  const ServerConfig set = parse_server_config(R"({"outputs": {"ws_direct": false, "ws_keepalive_s": 2.5}})");
  EXPECT_FALSE(set.outputs.ws_direct);
  EXPECT_DOUBLE_EQ(set.outputs.ws_keepalive_s, 2.5);
  EXPECT_EQ(to_json(parse_server_config(to_json(set).dump())).dump(), to_json(set).dump());
}

TEST(ServerConfig, ChainKeysAndServerKeysShareOneFile) {
  const ServerConfig c = parse_server_config(R"({
    // comments are allowed
    "model": "thesis", "algorithm": "ccd",
    "source": {"kind": "replay", "file": "walk.c3d", "speed": 2, "loop": false},
    "budget_us": 500,
    "outputs": {"listen": "127.0.0.1:0", "udp": ["127.0.0.1:9000"], "ws_queue": 4},
    "logging": {"level": "debug", "status_interval_s": 1}
  })");
  EXPECT_EQ(c.chains.algorithm, "ccd");
  EXPECT_EQ(c.source.file, "walk.c3d");
  EXPECT_DOUBLE_EQ(c.source.speed, 2.0);
  EXPECT_FALSE(c.source.loop);
  EXPECT_DOUBLE_EQ(c.budget_us, 500.0);
  ASSERT_EQ(c.outputs.udp.size(), 1u);
  EXPECT_EQ(c.outputs.ws_queue, 4u);
  EXPECT_EQ(c.logging.level, "debug");
}

TEST(ServerConfig, DocumentedExampleLoadsAsTheDefaults) {
  const ServerConfig c = load_server_config(LEGIK_SOURCE_DIR "/config/examples/legikd.json");
  EXPECT_EQ(to_json(c).dump(), to_json(parse_server_config(R"({"model": "thesis"})")).dump());
}

TEST(ServerConfig, PrintedConfigParsesBackToTheSame) {
  const ServerConfig c = parse_server_config(R"({"source": {"synthetic": {"rate_hz": 360}}, "budget_us": 250})");
  const std::string printed = to_json(c).dump();
  const ServerConfig back = parse_server_config(printed);
  EXPECT_EQ(to_json(back).dump(), printed);
  EXPECT_DOUBLE_EQ(back.source.synthetic.rate_hz, 360.0);
}

TEST(ServerConfig, SubjectsTakeTheirOwnChainKeysOverTheTopLevelOnes) {
  const ServerConfig c = parse_server_config(R"({
    "algorithm": "ccd",
    "subjects": [
      {"name": "Patient", "prefix": "p1", "model": "thesis", "variant": "prior"},
      {"name": "Player", "marker_set": "Skeleton1"}
    ]})");
  ASSERT_EQ(c.subjects.size(), 2U);
  EXPECT_EQ(c.subjects[0].prefix, "p1:");
  EXPECT_EQ(c.subjects[0].chains.model, "thesis");
  EXPECT_EQ(c.subjects[0].chains.algorithm, "ccd") << "top-level keys apply where the subject says nothing";
  EXPECT_EQ(c.subjects[1].prefix, "Skeleton1:");
  EXPECT_EQ(c.subjects[1].marker_set, "Skeleton1");
  const ServerConfig back = parse_server_config(to_json(c).dump());
  EXPECT_EQ(to_json(back).dump(), to_json(c).dump());
  EXPECT_EQ(error_of(R"({"subjects": {}})").rfind("/subjects: expected an array", 0), 0U);
  EXPECT_EQ(error_of(R"({"subjects": [{"prefix": "a:"}]})"), "/subjects/0/name: missing: every subject needs a name");
  EXPECT_EQ(error_of(R"({"subjects": [{"name": "A"}]})"),
            "/subjects/0: give exactly one of \"prefix\" (label prefix, e.g. \"p1:\") or \"marker_set\" (NatNet asset)");
  EXPECT_EQ(error_of(R"({"subjects": [{"name": "A", "prefix": "a:"}, {"name": "A", "prefix": "b:"}]})"),
            "/subjects/1/name: \"A\" is listed twice");
  EXPECT_EQ(error_of(R"({"subjects": [{"name": "A", "prefix": "a:"}, {"name": "B", "prefix": "a"}]})"),
            "/subjects/1: prefix \"a:\" is already subject A's");
  EXPECT_EQ(error_of(R"({"subjects": [{"name": "A", "prefix": "a:", "model": "robot"}]})").rfind("/subjects/0/model: ", 0),
            0U) << error_of(R"({"subjects": [{"name": "A", "prefix": "a:", "model": "robot"}]})");
  EXPECT_EQ(error_of(R"({"subjects": [{"name": "A", "prefix": "a:", "colour": 3}]})").rfind("/subjects/0/colour: unknown key", 0),
            0U);
}

TEST(ServerConfig, SpeedMaxParsesAndPrintsAsMax) {
  const ServerConfig c = parse_server_config(R"({"source": {"kind": "synthetic", "speed": "max"}})");
  EXPECT_TRUE(is_max_speed(c.source.speed));
  EXPECT_EQ(to_json(c)["source"]["speed"], "max");
  EXPECT_TRUE(is_max_speed(parse_server_config(to_json(c).dump()).source.speed));
  EXPECT_EQ(error_of(R"({"source": {"speed": "fast"}})"), "/source/speed: expected a number or \"max\"");
  EXPECT_EQ(error_of(R"({"source": {"speed": 0}})"), "/source/speed: must be within [0.01, 100], got 0");
}

TEST(ServerConfig, BadInputNamesItsJsonPath) {
  EXPECT_EQ(error_of(R"({"sourse": {}})"),
            "/sourse: unknown key (expected one of: markerset, model, variant, algorithm, chains, "
            "calibration, solver, source, budget_us, prewarm_us, outputs, logging, subjects)");
  EXPECT_EQ(error_of(R"({"source": {"kind": "webcam"}})"),
            "/source/kind: unknown value \"webcam\" (expected one of: synthetic, replay, natnet)");
  EXPECT_EQ(error_of(R"({"source": {"kind": "replay"}})"),
            "/source/file: the replay source needs a C3D or TRC file");
  EXPECT_EQ(error_of(R"({"budget_us": -3})"), "/budget_us: must be within [1, 10000000], got -3");
  EXPECT_EQ(error_of(R"({"prewarm_us": -1})"), "/prewarm_us: must be within [0, 100000], got -1");
  EXPECT_EQ(error_of(R"({"prewarm_us": "on"})"), "/prewarm_us: expected a number");
  EXPECT_EQ(error_of(R"({"outputs": {"listen": "127.0.0.1"}})"),
            "/outputs/listen: \"127.0.0.1\" must be HOST:PORT");
  EXPECT_EQ(error_of(R"({"outputs": {"udp": ["127.0.0.1:99999"]}})"),
            "/outputs/udp/0: \"127.0.0.1:99999\": port must be 0..65535");
  EXPECT_EQ(error_of(R"({"outputs": {"ws_queue": 0}})"), "/outputs/ws_queue: must be within [1, 1024], got 0");
  EXPECT_EQ(error_of(R"({"outputs": {"ws_threads": 65}})"), "/outputs/ws_threads: must be within [0, 64], got 65");
  EXPECT_EQ(error_of(R"({"outputs": {"ws_direct": "yes"}})"), "/outputs/ws_direct: expected true or false");
  EXPECT_EQ(error_of(R"({"outputs": {"ws_keepalive_s": 0.1}})"),
            "/outputs/ws_keepalive_s: must be within [0.2, 3600], got 0.1");
  EXPECT_EQ(error_of(R"({"outputs": {"udp_multicast": {"ttl": 256}}})"),
            "/outputs/udp_multicast/ttl: must be within [0, 255], got 256");
  EXPECT_EQ(error_of(R"({"outputs": {"udp_multicast": {"interface": "eth0"}}})"),
            "/outputs/udp_multicast/interface: \"eth0\" is not an IPv4 address (the outbound interface's, e.g. "
            "127.0.0.1)");
  EXPECT_EQ(error_of(R"({"outputs": {"udp_multicast": {"loop": 1}}})").rfind("/outputs/udp_multicast/loop: ", 0), 0u);
  EXPECT_EQ(error_of(R"({"logging": {"level": "loud"}})"),
            "/logging/level: unknown value \"loud\" (expected one of: trace, debug, info, warn, error, off)");
  EXPECT_EQ(error_of(R"({"source": {"synthetic": {"rate": 100}}})"),
            "/source/synthetic/rate: unknown key (expected one of: rate_hz, seconds, motion, marker_set, "
            "noise_mm, seed)");
  EXPECT_NE(error_of(R"({"model": "puppet"})").find("/model"), std::string::npos);
  EXPECT_NE(error_of("{").find("invalid JSON"), std::string::npos);
  // Addresses are IP literals (or localhost), checked with their path before anything binds.
  EXPECT_EQ(error_of(R"({"outputs": {"listen": "0.0.0.0.1:80"}})"),
            "/outputs/listen: \"0.0.0.0.1\" is not an IP address (e.g. 127.0.0.1, 0.0.0.0, localhost)");
  EXPECT_EQ(error_of(R"({"outputs": {"udp": ["127.0.0.1:9000", "example.com:9000"]}})"),
            "/outputs/udp/1: \"example.com\" is not an IPv4 address (e.g. 127.0.0.1, localhost)");
  EXPECT_EQ(error_of(R"({"outputs": {"listen": "localhost:0", "udp": ["localhost:9"]}})"), "no error");
  // Found by fuzz_config: an overflowing number used to escape as nlohmann's out_of_range.
  EXPECT_EQ(error_of(R"({"source": {"speed": 1e4001}})"), "invalid JSON: number overflow parsing '1e4001'");
}

}  // namespace
}  // namespace legik::server

namespace legik::server {
namespace {

TEST(ServerConfig, RecordIsAnOutputKey) {
  EXPECT_EQ(parse_server_config("{}").outputs.record, "") << "recording is off by default";
  const ServerConfig c = parse_server_config(R"({"outputs": {"record": "session.c3d"}})");
  EXPECT_EQ(c.outputs.record, "session.c3d");
  EXPECT_EQ(to_json(c)["outputs"]["record"], "session.c3d");
  EXPECT_EQ(error_of(R"({"outputs": {"record": 3}})"), "/outputs/record: expected a string");
}

}  // namespace
}  // namespace legik::server

namespace legik::server {
namespace {

TEST(ServerConfigNatNet, SourceKeysReachTheClientOptions) {
  const ServerConfig c = parse_server_config(
      R"({"source": {"kind": "natnet", "natnet": {"server": "127.0.0.2:3510", "local": "127.0.0.1",
          "unicast": false, "multicast_group": "239.1.2.3", "data_port": 4511, "up": "z"}},
          "calibration": {"seconds": 2.5}})");
  EXPECT_EQ(c.source.natnet_up, "z");
  const NatNetClientOptions o = natnet_client_options(c.source);
  EXPECT_EQ(o.server_address, "127.0.0.2");
  EXPECT_EQ(o.command_port, 3510);
  EXPECT_TRUE(o.multicast);
  EXPECT_EQ(o.multicast_group, "239.1.2.3");
  EXPECT_EQ(o.data_port, 4511);
  EXPECT_EQ(c.chains.calibration.seconds, 2.5);
  EXPECT_EQ(natnet_client_options(parse_server_config(R"({"source": {"natnet": {"server": "10.0.0.1"}}})").source)
                .command_port,
            natnet::kDefaultCommandPort);
  EXPECT_EQ(parse_server_config(to_json(c).dump()).source.natnet_server, "127.0.0.2:3510");
}

TEST(ServerConfigNatNet, BadNatNetValuesNameTheirPath) {
  const auto error_at = [](const char* text) {
    try {
      (void)parse_server_config(text);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_at(R"({"source": {"natnet": {"up": "x"}}})"),
            "/source/natnet/up: unknown value \"x\" (expected one of: y, z)");
  EXPECT_EQ(error_at(R"({"source": {"kind": "natnet", "natnet": {"server": "127.0.0.1:0"}}})"),
            "/source/natnet/server: command port must be 1..65535");
  EXPECT_EQ(error_at(R"({"source": {"kind": "natnet", "natnet": {"server": "127.0.0.1:port"}}})"),
            "/source/natnet/server: \"127.0.0.1:port\": port must be 0..65535");
  EXPECT_EQ(error_at(R"({"source": {"natnet": {"data_port": 0}}})"),
            "/source/natnet/data_port: must be within [1, 65535], got 0");
  EXPECT_EQ(error_at(R"({"source": {"natnet": {"group": "x"}}})").rfind("/source/natnet/group: unknown key", 0), 0U);
}

TEST(ServerConfigVmc, TargetsAsStringsOrObjects) {
  const ServerConfig c = parse_server_config(R"({"outputs": {"vmc": ["localhost",
      {"target": "127.0.0.2:39540", "bundle": false, "rate_hz": 60, "scale": 1.25},
      {"target": "192.0.2.7:39539", "allow_remote": true, "subject": "B"}]}})");
  ASSERT_EQ(c.outputs.vmc.size(), 3u);
  EXPECT_EQ(vmc_target(c.outputs.vmc[0].target, "t"), "127.0.0.1:39539");
  EXPECT_TRUE(c.outputs.vmc[0].bundle);
  EXPECT_FALSE(c.outputs.vmc[1].bundle);
  EXPECT_DOUBLE_EQ(c.outputs.vmc[1].rate_hz, 60.0);
  EXPECT_DOUBLE_EQ(c.outputs.vmc[1].scale, 1.25);
  EXPECT_TRUE(c.outputs.vmc[2].allow_remote);
  EXPECT_EQ(c.outputs.vmc[0].subject, "");  // the stream's first subject
  EXPECT_EQ(c.outputs.vmc[2].subject, "B");
  const std::string printed = to_json(c).dump();
  EXPECT_EQ(to_json(parse_server_config(printed)).dump(), printed);
}

TEST(ServerConfigVmc, BadTargetsNameTheirPath) {
  EXPECT_EQ(error_of(R"({"outputs": {"vmc": [{"target": "127.0.0.1:1", "bundel": true}]}})"),
            "/outputs/vmc/0/bundel: unknown key (expected one of: target, bundle, rate_hz, scale, allow_remote, "
            "subject)");
  EXPECT_EQ(error_of(R"({"outputs": {"vmc": [{"target": "127.0.0.1:1", "subject": 2}]}})").rfind(
                "/outputs/vmc/0/subject: ", 0),
            0U);
  EXPECT_EQ(error_of(R"({"outputs": {"vmc": [{"bundle": true}]}})"),
            "/outputs/vmc/0/target: missing (HOST:PORT of the VMC receiver)");
  EXPECT_EQ(error_of(R"({"outputs": {"vmc": ["127.0.0.1:1", "192.168.1.20:39539"]}})"),
            "/outputs/vmc/1/target: \"192.168.1.20\" is not a loopback address; set \"allow_remote\": true "
            "(--vmc-allow-remote) to send the stream to another host");
  EXPECT_EQ(error_of(R"({"outputs": {"vmc": ["mocap-pc:39539"]}})"),
            "/outputs/vmc/0/target: \"mocap-pc\" is not an IPv4 address (e.g. 127.0.0.1, localhost)");
  EXPECT_EQ(error_of(R"({"outputs": {"vmc": ["127.0.0.1:0"]}})"),
            "/outputs/vmc/0/target: \"127.0.0.1:0\": port must be 1..65535");
  EXPECT_EQ(error_of(R"({"outputs": {"vmc": [{"target": "127.0.0.1:1", "scale": 0}]}})"),
            "/outputs/vmc/0/scale: must be within [0.01, 100], got 0");
  EXPECT_EQ(error_of(R"({"outputs": {"vmc": "127.0.0.1:1"}})"), "/outputs/vmc: expected an array of targets");
}

TEST(ServerConfigNatNetOutput, OffUnlessGivenAndDefaultsAsMotive) {
  EXPECT_FALSE(parse_server_config("{}").outputs.natnet.enabled);
  EXPECT_FALSE(parse_server_config(R"({"outputs": {"natnet": null}})").outputs.natnet.enabled);
  const NatNetOutputConfig n = parse_server_config(R"({"outputs": {"natnet": {}}})").outputs.natnet;
  EXPECT_TRUE(n.enabled);
  EXPECT_EQ(n.local, "127.0.0.1");
  EXPECT_EQ(n.command_port, 1510U);
  EXPECT_EQ(n.data_port, 1511U);
  EXPECT_EQ(n.natnet_version, "3.1");
  EXPECT_EQ(n.naming, "motive");
  EXPECT_EQ(n.coordinates, "local");
  EXPECT_TRUE(n.multicast_group.empty());
  const ServerConfig c = parse_server_config(R"({"outputs": {"natnet": {"local": "127.0.0.2", "command_port": 3510,
      "data_port": 3511, "natnet_version": "4.1", "skeleton_name": "Avatar", "naming": "bvh",
      "coordinates": "global", "client_timeout_s": 2.5, "multicast_group": "239.255.42.100"}}})");
  EXPECT_EQ(c.outputs.natnet.skeleton_name, "Avatar");
  EXPECT_EQ(c.outputs.natnet.natnet_version, "4.1");
  EXPECT_DOUBLE_EQ(c.outputs.natnet.client_timeout_s, 2.5);
  const std::string printed = to_json(c).dump();
  EXPECT_EQ(to_json(parse_server_config(printed)).dump(), printed);
}

TEST(ServerConfigNatNetOutput, FlagGivesTheDataPortAboveTheCommandPort) {
  NatNetOutputConfig n;
  apply_natnet_server_flag("127.0.0.3:4000", n);
  EXPECT_TRUE(n.enabled);
  EXPECT_EQ(n.local, "127.0.0.3");
  EXPECT_EQ(n.command_port, 4000U);
  EXPECT_EQ(n.data_port, 4001U);
  NatNetOutputConfig d;
  apply_natnet_server_flag("localhost", d);
  EXPECT_EQ(d.local, "127.0.0.1");
  EXPECT_EQ(d.command_port, 1510U);
  EXPECT_EQ(d.data_port, 1511U);
  EXPECT_THROW(apply_natnet_server_flag("127.0.0.1:65535", d), ConfigError);
}

TEST(ServerConfigNatNetOutput, BadValuesNameTheirPath) {
  EXPECT_EQ(error_of(R"({"outputs": {"natnet": {"local": "192.168.1.5"}}})"),
            "/outputs/natnet/local: \"192.168.1.5\" is not a loopback address; set \"allow_remote\": true "
            "(--natnet-allow-remote) to serve NatNet clients on other hosts");
  EXPECT_TRUE(parse_server_config(R"({"outputs": {"natnet": {"local": "0.0.0.0", "allow_remote": true}}})")
                  .outputs.natnet.allow_remote);
  EXPECT_EQ(error_of(R"({"outputs": {"natnet": {"natnet_version": "2.9"}}})"),
            "/outputs/natnet/natnet_version: unknown value \"2.9\" (expected one of: 3.0, 3.1, 4.0, 4.1, 4.2)");
  EXPECT_EQ(error_of(R"({"outputs": {"natnet": {"naming": "unity"}}})"),
            "/outputs/natnet/naming: unknown value \"unity\" (expected one of: motive, fbx, bvh)");
  EXPECT_EQ(error_of(R"({"outputs": {"natnet": {"command_port": 1600, "data_port": 1600}}})"),
            "/outputs/natnet/data_port: must differ from command_port");
  EXPECT_EQ(error_of(R"({"outputs": {"natnet": {"multicast_group": "10.0.0.1"}}})"),
            "/outputs/natnet/multicast_group: \"10.0.0.1\" is not an IPv4 multicast group");
  EXPECT_EQ(error_of(R"({"outputs": {"natnet": {"port": 1}}})").rfind("/outputs/natnet/port: unknown key", 0), 0U);
}

TEST(ServerConfigNats, OffUnlessGivenWithLoopbackDefaults) {
  EXPECT_FALSE(parse_server_config("{}").outputs.nats.enabled);
  EXPECT_FALSE(parse_server_config(R"({"outputs": {"nats": null}})").outputs.nats.enabled);
  const NatsOutputConfig n = parse_server_config(R"({"outputs": {"nats": {}}})").outputs.nats;
  EXPECT_TRUE(n.enabled);
  EXPECT_EQ(n.url, "nats://127.0.0.1:4222");
  EXPECT_TRUE(n.subject_prefix.empty());
  EXPECT_EQ(n.queue, 64U);
  const ServerConfig c = parse_server_config(R"({"outputs": {"nats": {"url": "tls://localhost:4443",
      "subject_prefix": "legik.stage-a", "rate_hz": 60, "token": "t0k", "tls": true, "ca_file": "ca.pem",
      "queue": 16}}})");
  EXPECT_EQ(c.outputs.nats.subject_prefix, "legik.stage-a");
  EXPECT_DOUBLE_EQ(c.outputs.nats.rate_hz, 60.0);
  EXPECT_EQ(c.outputs.nats.token, "t0k");
  const std::string printed = to_json(c).dump();
  EXPECT_EQ(to_json(parse_server_config(printed)).dump(), printed);
  std::string host;
  unsigned short port = 0;
  split_nats_url("nats://127.0.0.1", "x", host, port);
  EXPECT_EQ(host, "127.0.0.1");
  EXPECT_EQ(port, 4222);
}

TEST(ServerConfigNats, DocumentedExampleLoads) {
  const ServerConfig c = load_server_config(LEGIK_SOURCE_DIR "/config/examples/legikd-nats.json");
  EXPECT_TRUE(c.outputs.nats.enabled);
  EXPECT_EQ(c.outputs.nats.subject_prefix, "legik.stage-a");
  EXPECT_EQ(c.outputs.nats.url, NatsOutputConfig{}.url);
}

TEST(ServerConfigNats, BadValuesNameTheirPath) {
  EXPECT_EQ(error_of(R"({"outputs": {"nats": {"url": "nats://10.0.0.5:4222"}}})"),
            "/outputs/nats/url: \"10.0.0.5\" is not a loopback address; set \"allow_remote\": true "
            "(--nats-allow-remote) to publish the stream to a broker on another host");
  EXPECT_TRUE(parse_server_config(R"({"outputs": {"nats": {"url": "nats://broker.site:4222", "allow_remote": true}}})")
                  .outputs.nats.allow_remote);
  for (const char* url : {"http://127.0.0.1:4222", "nats://", "nats://u:p@127.0.0.1:4222", "nats://127.0.0.1:0",
                          "nats://127.0.0.1:99999", "nats://a:1,nats://b:2"}) {
    const std::string text = std::string(R"({"outputs": {"nats": {"url": ")") + url + R"("}}})";
    EXPECT_EQ(error_of(text).rfind("/outputs/nats/url: ", 0), 0U) << url;
  }
  for (const char* prefix : {"a b", "a.*", "a.>", ".a", "a.", "a..b"}) {
    const std::string text = std::string(R"({"outputs": {"nats": {"subject_prefix": ")") + prefix + R"("}}})";
    EXPECT_EQ(error_of(text).rfind("/outputs/nats/subject_prefix: ", 0), 0U) << prefix;
  }
  EXPECT_EQ(error_of(R"({"outputs": {"nats": {"user": "u"}}})"), "/outputs/nats/password: user and password go together");
  EXPECT_EQ(error_of(R"({"outputs": {"nats": {"user": "u", "password": "p", "token": "t"}}})"),
            "/outputs/nats/token: give a token or user/password, not both");
  EXPECT_EQ(error_of(R"({"outputs": {"nats": {"ca_file": "ca.pem"}}})"),
            "/outputs/nats/ca_file: needs \"tls\": true (or a tls:// URL)");
  EXPECT_EQ(error_of(R"({"outputs": {"nats": {"queue": 0}}})"), "/outputs/nats/queue: must be within [1, 4096], got 0");
  EXPECT_EQ(error_of(R"({"outputs": {"nats": {"rate_hz": -1}}})").rfind("/outputs/nats/rate_hz: ", 0), 0U);
  EXPECT_EQ(error_of(R"({"outputs": {"nats": {"tls": "yes"}}})"), "/outputs/nats/tls: expected true or false");
  EXPECT_EQ(error_of(R"({"outputs": {"nats": {"servers": []}}})").rfind("/outputs/nats/servers: unknown key", 0), 0U);
}

}  // namespace
}  // namespace legik::server
