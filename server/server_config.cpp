#include "server/server_config.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "config/config_error.hpp"
#include "config/load_config.hpp"
#include "server/replay_speed.hpp"

namespace legik::server {
namespace {

using nlohmann::json;

const std::vector<std::string> kChainKeys = {"markerset", "model", "variant", "algorithm",
                                             "chains", "calibration", "solver"};
const std::vector<std::string> kServerKeys = {"source", "budget_us", "prewarm_us", "outputs", "logging", "subjects"};

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

const json& object_at(const json& v, const std::string& path, const std::vector<std::string>& keys) {
  if (!v.is_object()) throw ConfigError(path, "expected an object");
  for (const auto& [key, value] : v.items()) {
    if (!contains(keys, key)) {
      throw ConfigError(path + "/" + key, "unknown key (expected one of: " + join(keys) + ")");
    }
  }
  return v;
}

double get_number(const json& v, const std::string& path, double lo, double hi) {
  if (!v.is_number()) throw ConfigError(path, "expected a number");
  const double d = v.get<double>();
  if (!(d >= lo && d <= hi)) throw ConfigError(path, fmt::format("must be within [{}, {}], got {}", lo, hi, d));
  return d;
}

std::size_t get_count(const json& v, const std::string& path, std::size_t lo, std::size_t hi) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0)) {
    throw ConfigError(path, "expected a non-negative integer");
  }
  const auto n = v.get<std::size_t>();
  if (n < lo || n > hi) throw ConfigError(path, fmt::format("must be within [{}, {}], got {}", lo, hi, n));
  return n;
}

std::string get_string(const json& v, const std::string& path, const std::vector<std::string>& allowed = {}) {
  if (!v.is_string()) throw ConfigError(path, "expected a string");
  auto s = v.get<std::string>();
  if (!allowed.empty() && !contains(allowed, s)) {
    throw ConfigError(path, "unknown value \"" + s + "\" (expected one of: " + join(allowed) + ")");
  }
  return s;
}

bool get_bool(const json& v, const std::string& path) {
  if (!v.is_boolean()) throw ConfigError(path, "expected true or false");
  return v.get<bool>();
}

std::vector<std::string> get_strings(const json& v, const std::string& path) {
  if (!v.is_array()) throw ConfigError(path, "expected an array of strings");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(get_string(v[i], path + "/" + std::to_string(i)));
  return out;
}

void read_synthetic(const json& j, SyntheticSourceConfig& s) {
  const std::string p = "/source/synthetic";
  object_at(j, p, {"rate_hz", "seconds", "motion", "marker_set", "noise_mm", "seed"});
  if (j.contains("rate_hz")) s.rate_hz = get_number(j["rate_hz"], p + "/rate_hz", 1.0, 10000.0);
  if (j.contains("seconds")) s.seconds = get_number(j["seconds"], p + "/seconds", 1.0, 600.0);
  if (j.contains("motion")) s.motion = get_string(j["motion"], p + "/motion", {"walk", "jog"});
  if (j.contains("marker_set")) {
    s.marker_set = get_string(j["marker_set"], p + "/marker_set", {"plugin-gait", "optitrack-baseline", "rizzoli"});
  }
  if (j.contains("noise_mm")) s.noise_mm = get_number(j["noise_mm"], p + "/noise_mm", 0.0, 100.0);
  if (j.contains("seed")) s.seed = get_count(j["seed"], p + "/seed", 0, SIZE_MAX);
}

void read_source(const json& j, SourceConfig& s) {
  object_at(j, "/source", {"kind", "file", "speed", "loop", "synthetic", "natnet"});
  if (j.contains("kind")) s.kind = get_string(j["kind"], "/source/kind", {"synthetic", "replay", "natnet"});
  if (j.contains("file")) s.file = get_string(j["file"], "/source/file");
  if (j.contains("speed")) {
    const json& v = j["speed"];
    if (v.is_string()) {
      if (v.get_ref<const std::string&>() != "max") throw ConfigError("/source/speed", "expected a number or \"max\"");
      s.speed = kMaxSpeed;
    } else {
      s.speed = get_number(v, "/source/speed", kMinSpeedFactor, kMaxSpeedFactor);
    }
  }
  if (j.contains("loop")) s.loop = get_bool(j["loop"], "/source/loop");
  if (j.contains("synthetic")) read_synthetic(j["synthetic"], s.synthetic);
  if (j.contains("natnet")) {
    const json& n = object_at(j["natnet"], "/source/natnet",
                              {"server", "local", "unicast", "multicast_group", "data_port", "up"});
    const std::string p = "/source/natnet/";
    if (n.contains("server")) s.natnet_server = get_string(n["server"], p + "server");
    if (n.contains("local")) s.natnet_local = get_string(n["local"], p + "local");
    if (n.contains("unicast")) s.natnet_unicast = get_bool(n["unicast"], p + "unicast");
    if (n.contains("multicast_group")) s.natnet_multicast_group = get_string(n["multicast_group"], p + "multicast_group");
    if (n.contains("data_port")) s.natnet_data_port = get_count(n["data_port"], p + "data_port", 1, 65535);
    if (n.contains("up")) s.natnet_up = get_string(n["up"], p + "up", {"y", "z"});
  }
}

// `outputs.vmc`: a list of targets, each "HOST:PORT" or an object.
void read_vmc(const json& j, std::vector<VmcTargetConfig>& out) {
  if (!j.is_array()) throw ConfigError("/outputs/vmc", "expected an array of targets");
  out.clear();
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string p = "/outputs/vmc/" + std::to_string(i);
    VmcTargetConfig t;
    if (j[i].is_string()) {
      t.target = j[i].get<std::string>();
      out.push_back(t);
      continue;
    }
    const json& v = object_at(j[i], p, {"target", "bundle", "rate_hz", "scale", "allow_remote", "subject"});
    if (!v.contains("target")) throw ConfigError(p + "/target", "missing (HOST:PORT of the VMC receiver)");
    t.target = get_string(v["target"], p + "/target");
    if (v.contains("bundle")) t.bundle = get_bool(v["bundle"], p + "/bundle");
    if (v.contains("rate_hz")) t.rate_hz = get_number(v["rate_hz"], p + "/rate_hz", 0.0, 10000.0);
    if (v.contains("scale")) t.scale = get_number(v["scale"], p + "/scale", 0.01, 100.0);
    if (v.contains("allow_remote")) t.allow_remote = get_bool(v["allow_remote"], p + "/allow_remote");
    if (v.contains("subject")) t.subject = get_string(v["subject"], p + "/subject");
    out.push_back(t);
  }
}

// `outputs.natnet`: an object (every key optional), or null for off.
void read_natnet_output(const json& j, NatNetOutputConfig& n) {
  const std::string p = "/outputs/natnet";
  if (j.is_null()) {
    n = NatNetOutputConfig{};
    return;
  }
  object_at(j, p, {"local", "command_port", "data_port", "multicast_group", "natnet_version", "skeleton_name",
                   "naming", "coordinates", "client_timeout_s", "allow_remote"});
  n.enabled = true;
  if (j.contains("local")) n.local = get_string(j["local"], p + "/local");
  if (j.contains("command_port")) n.command_port = get_count(j["command_port"], p + "/command_port", 0, 65535);
  if (j.contains("data_port")) n.data_port = get_count(j["data_port"], p + "/data_port", 0, 65535);
  if (j.contains("multicast_group")) n.multicast_group = get_string(j["multicast_group"], p + "/multicast_group");
  if (j.contains("natnet_version")) {
    n.natnet_version = get_string(j["natnet_version"], p + "/natnet_version", {"3.0", "3.1", "4.0", "4.1", "4.2"});
  }
  if (j.contains("skeleton_name")) n.skeleton_name = get_string(j["skeleton_name"], p + "/skeleton_name");
  if (j.contains("naming")) n.naming = get_string(j["naming"], p + "/naming", {"motive", "fbx", "bvh"});
  if (j.contains("coordinates")) {
    n.coordinates = get_string(j["coordinates"], p + "/coordinates", {"local", "global"});
  }
  if (j.contains("client_timeout_s")) {
    n.client_timeout_s = get_number(j["client_timeout_s"], p + "/client_timeout_s", 0.1, 3600.0);
  }
  if (j.contains("allow_remote")) n.allow_remote = get_bool(j["allow_remote"], p + "/allow_remote");
}

// `outputs.nats`: an object (every key optional), or null for off.
void read_nats_output(const json& j, NatsOutputConfig& n) {
  const std::string p = "/outputs/nats";
  if (j.is_null()) {
    n = NatsOutputConfig{};
    return;
  }
  object_at(j, p, {"url", "subject_prefix", "rate_hz", "user", "password", "token", "tls", "ca_file", "queue",
                   "allow_remote"});
  n.enabled = true;
  if (j.contains("url")) n.url = get_string(j["url"], p + "/url");
  if (j.contains("subject_prefix")) n.subject_prefix = get_string(j["subject_prefix"], p + "/subject_prefix");
  if (j.contains("rate_hz")) n.rate_hz = get_number(j["rate_hz"], p + "/rate_hz", 0.0, 10000.0);
  if (j.contains("user")) n.user = get_string(j["user"], p + "/user");
  if (j.contains("password")) n.password = get_string(j["password"], p + "/password");
  if (j.contains("token")) n.token = get_string(j["token"], p + "/token");
  if (j.contains("tls")) n.tls = get_bool(j["tls"], p + "/tls");
  if (j.contains("ca_file")) n.ca_file = get_string(j["ca_file"], p + "/ca_file");
  if (j.contains("queue")) n.queue = get_count(j["queue"], p + "/queue", 1, 4096);
  if (j.contains("allow_remote")) n.allow_remote = get_bool(j["allow_remote"], p + "/allow_remote");
}

// A subject prefix: dot-separated tokens of printable ASCII without spaces or wildcards.
bool valid_subject_prefix(const std::string& s) {
  if (s.empty() || s.front() == '.' || s.back() == '.' || s.find("..") != std::string::npos) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) { return ch > ' ' && ch < 127 && ch != '*' && ch != '>'; });
}

void validate_nats(const NatsOutputConfig& n) {
  const std::string p = "/outputs/nats";
  std::string host;
  unsigned short port = 0;
  split_nats_url(n.url, p + "/url", host, port);
  in_addr addr{};
  const bool loopback =
      host == "localhost" || (inet_pton(AF_INET, host.c_str(), &addr) == 1 && (ntohl(addr.s_addr) >> 24) == 127);
  if (!loopback && !n.allow_remote) {
    throw ConfigError(p + "/url", "\"" + host + "\" is not a loopback address; set \"allow_remote\": true "
                                  "(--nats-allow-remote) to publish the stream to a broker on another host");
  }
  if (!n.subject_prefix.empty() && !valid_subject_prefix(n.subject_prefix)) {
    throw ConfigError(p + "/subject_prefix", "\"" + n.subject_prefix +
                                                 "\" is not a subject prefix (dot-separated tokens, no spaces, "
                                                 "no * or >)");
  }
  if (n.user.empty() != n.password.empty()) {
    throw ConfigError(p + (n.user.empty() ? "/user" : "/password"), "user and password go together");
  }
  if (!n.token.empty() && !n.user.empty()) throw ConfigError(p + "/token", "give a token or user/password, not both");
  if (!n.ca_file.empty() && !n.tls && n.url.rfind("tls://", 0) != 0) {
    throw ConfigError(p + "/ca_file", "needs \"tls\": true (or a tls:// URL)");
  }
}

void read_udp_multicast(const json& j, UdpMulticastConfig& m) {
  const std::string p = "/outputs/udp_multicast";
  object_at(j, p, {"interface", "ttl", "loop"});
  if (j.contains("interface")) m.interface = get_string(j["interface"], p + "/interface");
  if (j.contains("ttl")) m.ttl = get_count(j["ttl"], p + "/ttl", 0, 255);
  if (j.contains("loop")) m.loop = get_bool(j["loop"], p + "/loop");
}

void read_outputs(const json& j, OutputsConfig& o) {
  object_at(j, "/outputs", {"listen", "udp", "ws_queue", "max_clients", "ws_sndbuf", "allowed_origins", "up",
                           "record", "vmc", "natnet", "nats", "allowed_hosts", "max_http_connections",
                           "max_http_per_address", "ws_threads", "ws_direct", "ws_keepalive_s", "udp_multicast"});
  if (j.contains("up")) o.up = get_string(j["up"], "/outputs/up", {"source", "+y", "+z"});
  if (j.contains("ws_sndbuf")) o.ws_sndbuf = get_count(j["ws_sndbuf"], "/outputs/ws_sndbuf", 0, 64u << 20);
  if (j.contains("listen")) o.listen = get_string(j["listen"], "/outputs/listen");
  if (j.contains("udp")) o.udp = get_strings(j["udp"], "/outputs/udp");
  if (j.contains("ws_queue")) o.ws_queue = get_count(j["ws_queue"], "/outputs/ws_queue", 1, 1024);
  if (j.contains("max_clients")) o.max_clients = get_count(j["max_clients"], "/outputs/max_clients", 1, 4096);
  if (j.contains("ws_threads")) o.ws_threads = get_count(j["ws_threads"], "/outputs/ws_threads", 0, kMaxWsThreads);
  if (j.contains("ws_direct")) o.ws_direct = get_bool(j["ws_direct"], "/outputs/ws_direct");
  if (j.contains("ws_keepalive_s")) o.ws_keepalive_s = get_number(j["ws_keepalive_s"], "/outputs/ws_keepalive_s", 0.2, 3600.0);
  if (j.contains("allowed_origins")) o.allowed_origins = get_strings(j["allowed_origins"], "/outputs/allowed_origins");
  if (j.contains("record")) o.record = get_string(j["record"], "/outputs/record");
  if (j.contains("allowed_hosts")) o.allowed_hosts = get_strings(j["allowed_hosts"], "/outputs/allowed_hosts");
  if (j.contains("max_http_connections")) {
    o.max_http_connections = get_count(j["max_http_connections"], "/outputs/max_http_connections", 1, 65536);
  }
  if (j.contains("max_http_per_address")) {
    o.max_http_per_address = get_count(j["max_http_per_address"], "/outputs/max_http_per_address", 1, 65536);
  }
  if (j.contains("udp_multicast")) read_udp_multicast(j["udp_multicast"], o.udp_multicast);
  if (j.contains("vmc")) read_vmc(j["vmc"], o.vmc);
  if (j.contains("natnet")) read_natnet_output(j["natnet"], o.natnet);
  if (j.contains("nats")) read_nats_output(j["nats"], o.nats);
}

void read_logging(const json& j, LoggingConfig& l) {
  object_at(j, "/logging", {"level", "status_interval_s"});
  if (j.contains("level")) {
    l.level = get_string(j["level"], "/logging/level", {"trace", "debug", "info", "warn", "error", "off"});
  }
  if (j.contains("status_interval_s")) {
    l.status_interval_s = get_number(j["status_interval_s"], "/logging/status_interval_s", 0.0, 3600.0);
  }
}

// An IPv4 literal, an IPv6 literal (when `v6`) or localhost: never a name to resolve.
bool is_ip_address(const std::string& host, bool v6) {
  if (host == "localhost") return true;
  unsigned char buf[sizeof(in6_addr)];
  return inet_pton(AF_INET, host.c_str(), buf) == 1 || (v6 && inet_pton(AF_INET6, host.c_str(), buf) == 1);
}

}  // namespace

void split_host_port(const std::string& text, const std::string& path, std::string& host,
                     unsigned short& port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) throw ConfigError(path, "\"" + text + "\" must be HOST:PORT");
  host = text.substr(0, colon);
  unsigned value = 0;
  const char* first = text.data() + colon + 1;
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc{} || ptr != last || first == last || value > 65535) {
    throw ConfigError(path, "\"" + text + "\": port must be 0..65535");
  }
  port = static_cast<unsigned short>(value);
}

void split_nats_url(const std::string& url, const std::string& path, std::string& host, unsigned short& port) {
  std::string rest;
  for (const char* scheme : {"nats://", "tls://"}) {
    if (url.rfind(scheme, 0) == 0) rest = url.substr(std::string_view(scheme).size());
  }
  if (rest.empty() || rest.find_first_of("/@,? ") != std::string::npos) {
    throw ConfigError(path, "\"" + url + "\" must be nats://HOST[:PORT] or tls://HOST[:PORT] (credentials go in "
                            "user/password or token)");
  }
  host = rest;
  port = 4222;
  if (rest.find(':') != std::string::npos) split_host_port(rest, path, host, port);
  if (host.empty() || port == 0) throw ConfigError(path, "\"" + url + "\": needs a host and a port 1..65535");
}

void apply_natnet_server_flag(const std::string& text, NatNetOutputConfig& c) {
  c.enabled = true;
  c.local = text;
  if (text.find(':') != std::string::npos) {
    unsigned short port = 0;
    split_host_port(text, "--natnet-server", c.local, port);
    if (port == 0 || port == 65535) throw ConfigError("--natnet-server", "\"" + text + "\": command port must be 1..65534");
    c.command_port = port;
    c.data_port = port + 1U;
  }
  if (c.local == "localhost") c.local = "127.0.0.1";
}

std::string vmc_target(const std::string& text, const std::string& path) {
  std::string host = text;
  unsigned short port = kVmcDefaultPort;
  if (text.find(':') != std::string::npos) {
    split_host_port(text, path, host, port);
    if (port == 0) throw ConfigError(path, "\"" + text + "\": port must be 1..65535");
  }
  if (host == "localhost") host = "127.0.0.1";
  return host + ":" + std::to_string(port);
}

namespace {

// `subjects`: [{"name", "prefix" | "marker_set", chain keys...}]; each subject's chain keys over
// the top-level ones (`chain`).
std::vector<SubjectConfig> read_subjects(const json& j, const json& chain) {
  if (!j.is_array()) throw ConfigError("/subjects", "expected an array of subjects ({\"name\", \"prefix\" or \"marker_set\", chain keys})");
  std::vector<std::string> keys = {"name", "prefix", "marker_set"};
  keys.insert(keys.end(), kChainKeys.begin(), kChainKeys.end());
  std::vector<SubjectConfig> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string path = "/subjects/" + std::to_string(i);
    const json& e = j[i];
    object_at(e, path, keys);
    SubjectConfig s;
    if (!e.contains("name")) throw ConfigError(path + "/name", "missing: every subject needs a name");
    s.name = get_string(e["name"], path + "/name");
    if (s.name.empty() || s.name.find(':') != std::string::npos) {
      throw ConfigError(path + "/name", "\"" + s.name + "\": a subject name must be non-empty and without ':'");
    }
    if (e.contains("prefix") == e.contains("marker_set")) {
      throw ConfigError(path, "give exactly one of \"prefix\" (label prefix, e.g. \"p1:\") or \"marker_set\" (NatNet asset)");
    }
    if (e.contains("prefix")) {
      s.prefix = get_string(e["prefix"], path + "/prefix");
      if (s.prefix.empty()) throw ConfigError(path + "/prefix", "must not be empty (an unprefixed file is one subject)");
      if (s.prefix.back() != ':') s.prefix += ':';
    } else {
      s.marker_set = get_string(e["marker_set"], path + "/marker_set");
      if (s.marker_set.empty()) throw ConfigError(path + "/marker_set", "must not be empty");
      s.prefix = s.marker_set + ":";
    }
    json own = chain;
    for (const auto& key : kChainKeys) {
      if (e.contains(key)) own[key] = e[key];
    }
    try {
      s.chains = chain_config_from_json(own);
    } catch (const ConfigError& err) {
      const std::string what = err.what();
      throw ConfigError(path + err.path(), err.path().empty() ? what : what.substr(err.path().size() + 2));
    }
    for (const SubjectConfig& o : out) {
      if (o.name == s.name) throw ConfigError(path + "/name", "\"" + s.name + "\" is listed twice");
      if (o.prefix == s.prefix) throw ConfigError(path, "prefix \"" + s.prefix + "\" is already subject " + o.name + "'s");
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

ServerConfig parse_server_config(std::string_view text) {
  const json j = parse_config_json(text);
  if (!j.is_object()) throw ConfigError("", "expected a JSON object");
  std::vector<std::string> all = kChainKeys;
  all.insert(all.end(), kServerKeys.begin(), kServerKeys.end());
  object_at(j, "", all);
  ServerConfig c;
  json chain = json::object();
  for (const auto& key : kChainKeys) {
    if (j.contains(key)) chain[key] = j[key];
  }
  c.chains = chain_config_from_json(chain);
  if (j.contains("subjects")) c.subjects = read_subjects(j["subjects"], chain);
  if (j.contains("source")) read_source(j["source"], c.source);
  if (j.contains("budget_us")) c.budget_us = get_number(j["budget_us"], "/budget_us", 1.0, 1e7);
  if (j.contains("prewarm_us")) c.prewarm_us = get_number(j["prewarm_us"], "/prewarm_us", 0.0, 1e5);
  if (j.contains("outputs")) read_outputs(j["outputs"], c.outputs);
  if (j.contains("logging")) read_logging(j["logging"], c.logging);
  validate(c);
  return c;
}

ServerConfig load_server_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("", "cannot read config file " + path);
  std::ostringstream text;
  text << in.rdbuf();
  try {
    return parse_server_config(text.str());
  } catch (const ConfigError& e) {
    // "FILE: /json/path: what" (the pointer stays in the message).
    throw ConfigError("", fmt::format("{}: {}", path, e.what()));
  }
}

void validate(const ServerConfig& c) {
  validate(c.chains);
  std::string host;
  unsigned short port = 0;
  split_host_port(c.outputs.listen, "/outputs/listen", host, port);
  if (!is_ip_address(host, true)) {
    throw ConfigError("/outputs/listen", "\"" + host + "\" is not an IP address (e.g. 127.0.0.1, 0.0.0.0, localhost)");
  }
  for (std::size_t i = 0; i < c.outputs.udp.size(); ++i) {
    const std::string path = "/outputs/udp/" + std::to_string(i);
    split_host_port(c.outputs.udp[i], path, host, port);
    if (port == 0) throw ConfigError(path, "port must be 1..65535");
    if (!is_ip_address(host, false)) {
      throw ConfigError(path, "\"" + host + "\" is not an IPv4 address (e.g. 127.0.0.1, localhost)");
    }
  }
  if (const std::string& itf = c.outputs.udp_multicast.interface; !itf.empty() && !is_ip_address(itf, false)) {
    throw ConfigError("/outputs/udp_multicast/interface",
                      "\"" + itf + "\" is not an IPv4 address (the outbound interface's, e.g. 127.0.0.1)");
  }
  for (std::size_t i = 0; i < c.outputs.vmc.size(); ++i) {
    const std::string path = "/outputs/vmc/" + std::to_string(i) + "/target";
    const VmcTargetConfig& t = c.outputs.vmc[i];
    split_host_port(vmc_target(t.target, path), path, host, port);
    in_addr addr{};
    if (inet_pton(AF_INET, host.c_str(), &addr) != 1) {
      throw ConfigError(path, "\"" + host + "\" is not an IPv4 address (e.g. 127.0.0.1, localhost)");
    }
    const bool loopback = (ntohl(addr.s_addr) >> 24) == 127;
    if (!loopback && !t.allow_remote) {
      throw ConfigError(path, "\"" + host + "\" is not a loopback address; set \"allow_remote\": true "
                              "(--vmc-allow-remote) to send the stream to another host");
    }
    if (!(t.scale > 0.0)) throw ConfigError("/outputs/vmc/" + std::to_string(i) + "/scale", "must be > 0");
  }
  if (c.outputs.natnet.enabled) {
    const NatNetOutputConfig& n = c.outputs.natnet;
    const std::string p = "/outputs/natnet";
    in_addr addr{};
    if (inet_pton(AF_INET, n.local.c_str(), &addr) != 1) {
      throw ConfigError(p + "/local", "\"" + n.local + "\" is not an IPv4 address (e.g. 127.0.0.1)");
    }
    if ((ntohl(addr.s_addr) >> 24) != 127 && !n.allow_remote) {
      throw ConfigError(p + "/local", "\"" + n.local + "\" is not a loopback address; set \"allow_remote\": true "
                                      "(--natnet-allow-remote) to serve NatNet clients on other hosts");
    }
    if (n.command_port != 0 && n.command_port == n.data_port) {
      throw ConfigError(p + "/data_port", "must differ from command_port");
    }
    if (!n.multicast_group.empty()) {
      if (inet_pton(AF_INET, n.multicast_group.c_str(), &addr) != 1 || (ntohl(addr.s_addr) >> 28) != 0xE) {
        throw ConfigError(p + "/multicast_group", "\"" + n.multicast_group + "\" is not an IPv4 multicast group");
      }
    }
    if (n.skeleton_name.empty() || n.skeleton_name.size() > 200) {
      throw ConfigError(p + "/skeleton_name", "must be 1..200 characters");
    }
  }
  if (c.outputs.nats.enabled) validate_nats(c.outputs.nats);
  if (c.source.kind == "natnet") {
    // HOST or HOST:PORT; the addresses themselves are checked when the sockets open.
    const std::string& server = c.source.natnet_server;
    if (server.empty()) throw ConfigError("/source/natnet/server", "must name the NatNet server");
    if (server.find(':') != std::string::npos) {
      split_host_port(server, "/source/natnet/server", host, port);
      if (port == 0) throw ConfigError("/source/natnet/server", "command port must be 1..65535");
    }
  }
  if (c.source.kind == "replay" && c.source.file.empty()) {
    throw ConfigError("/source/file", "the replay source needs a C3D or TRC file");
  }
}

json to_json(const ServerConfig& c) {
  json j = to_json(c.chains);
  const SyntheticSourceConfig& s = c.source.synthetic;
  j["source"] = {{"kind", c.source.kind},
                 {"file", c.source.file},
                 {"speed", speed_json(c.source.speed)},
                 {"loop", c.source.loop},
                 {"synthetic",
                  {{"rate_hz", s.rate_hz}, {"seconds", s.seconds}, {"motion", s.motion},
                   {"marker_set", s.marker_set}, {"noise_mm", s.noise_mm}, {"seed", s.seed}}},
                 {"natnet",
                  {{"server", c.source.natnet_server}, {"local", c.source.natnet_local},
                   {"unicast", c.source.natnet_unicast},
                   {"multicast_group", c.source.natnet_multicast_group},
                   {"data_port", c.source.natnet_data_port}, {"up", c.source.natnet_up}}}};
  j["budget_us"] = c.budget_us;
  j["prewarm_us"] = c.prewarm_us;
  j["outputs"] = {{"listen", c.outputs.listen},
                  {"udp", c.outputs.udp},
                  {"udp_multicast",
                   {{"interface", c.outputs.udp_multicast.interface},
                    {"ttl", c.outputs.udp_multicast.ttl},
                    {"loop", c.outputs.udp_multicast.loop}}},
                  {"ws_queue", c.outputs.ws_queue},
                  {"max_clients", c.outputs.max_clients},
                  {"ws_sndbuf", c.outputs.ws_sndbuf},
                  {"ws_threads", c.outputs.ws_threads},
                  {"ws_direct", c.outputs.ws_direct},
                  {"ws_keepalive_s", c.outputs.ws_keepalive_s},
                  {"allowed_origins", c.outputs.allowed_origins},
                  {"allowed_hosts", c.outputs.allowed_hosts},
                  {"max_http_connections", c.outputs.max_http_connections},
                  {"max_http_per_address", c.outputs.max_http_per_address},
                  {"up", c.outputs.up},
                  {"record", c.outputs.record},
                  {"vmc", json::array()}};
  const NatNetOutputConfig& n = c.outputs.natnet;
  j["outputs"]["natnet"] = nullptr;
  if (n.enabled) {
    j["outputs"]["natnet"] = {{"local", n.local}, {"command_port", n.command_port}, {"data_port", n.data_port},
                              {"multicast_group", n.multicast_group}, {"natnet_version", n.natnet_version},
                              {"skeleton_name", n.skeleton_name}, {"naming", n.naming},
                              {"coordinates", n.coordinates}, {"client_timeout_s", n.client_timeout_s},
                              {"allow_remote", n.allow_remote}};
  }
  const NatsOutputConfig& q = c.outputs.nats;
  j["outputs"]["nats"] = nullptr;
  if (q.enabled) {
    j["outputs"]["nats"] = {{"url", q.url}, {"subject_prefix", q.subject_prefix}, {"rate_hz", q.rate_hz},
                            {"user", q.user}, {"password", q.password}, {"token", q.token}, {"tls", q.tls},
                            {"ca_file", q.ca_file}, {"queue", q.queue}, {"allow_remote", q.allow_remote}};
  }
  for (const VmcTargetConfig& t : c.outputs.vmc) {
    j["outputs"]["vmc"].push_back({{"target", t.target}, {"bundle", t.bundle}, {"rate_hz", t.rate_hz},
                                   {"scale", t.scale}, {"allow_remote", t.allow_remote},
                                   {"subject", t.subject}});
  }
  j["logging"] = {{"level", c.logging.level}, {"status_interval_s", c.logging.status_interval_s}};
  if (!c.subjects.empty()) {
    j["subjects"] = json::array();
    for (const SubjectConfig& subject : c.subjects) {
      json e = to_json(subject.chains);
      e["name"] = subject.name;
      if (subject.marker_set.empty()) {
        e["prefix"] = subject.prefix;
      } else {
        e["marker_set"] = subject.marker_set;
      }
      j["subjects"].push_back(std::move(e));
    }
  }
  return j;
}

}  // namespace legik::server
