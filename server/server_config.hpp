#pragma once

// legikd's configuration: one JSON file whose keys are those of the chain schema
// (`legik solve --config`: markerset, model, variant, algorithm, chains, calibration, solver) plus
// the server's own: source, budget_us, outputs, logging. Unknown keys and bad values throw
// ConfigError with their JSON pointer path.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "config/chain_config.hpp"

namespace legik::server {

struct SyntheticSourceConfig {
  double rate_hz = 120.0;
  double seconds = 10.0;
  std::string motion = "walk";             //!< walk | jog
  std::string marker_set = "plugin-gait";  //!< plugin-gait | optitrack-baseline | rizzoli
  double noise_mm = 0.0;
  std::uint64_t seed = 1;
};

struct SourceConfig {
  std::string kind = "synthetic";  //!< synthetic | replay | natnet
  std::string file;                //!< replay: C3D or TRC file
  double speed = 1.0;              //!< replay and synthetic: playback speed, (0, 100] or kMaxSpeed
  bool loop = true;                //!< replay and synthetic: start again after the last frame
  SyntheticSourceConfig synthetic;
  std::string natnet_server = "127.0.0.1";  //!< HOST or HOST:COMMAND_PORT (default port 1510)
  std::string natnet_local = "127.0.0.1";
  bool natnet_unicast = false;
  std::string natnet_multicast_group = "239.255.42.99";
  std::size_t natnet_data_port = 1511;     //!< multicast data port
  std::string natnet_up = "y";             //!< the stream's up axis (Motive's setting): y | z
};

//! Default UDP port of VMC receivers ("Marionettes": VSeeFace, EVMC4U, VirtualMotionCapture).
inline constexpr unsigned short kVmcDefaultPort = 39539;

//! One VMC (OSC over UDP) target: `outputs.vmc[i]` (docs/avatar-outputs.md).
struct VmcTargetConfig {
  std::string target;         //!< HOST:PORT, an IPv4 literal or localhost
  bool bundle = true;         //!< one OSC bundle per frame; false: plain messages
  double rate_hz = 0.0;       //!< 0 = every frame; else an integer divisor of the source rate
  double scale = 1.0;         //!< avatar scale on top of the subject's own offsets
  bool allow_remote = false;  //!< a target that is not on loopback must say so
  //! The subject (person) whose legs this target drives (ChainInfo::subject); "" = the stream's
  //! first subject. A VMC receiver drives one avatar per target.
  std::string subject;
};

//! How UDP JSON goes to multicast destinations of outputs.udp: `outputs.udp_multicast`.
struct UdpMulticastConfig {
  std::string interface;  //!< IPv4 address of the outbound interface (IP_MULTICAST_IF); "" = the routing table's
  std::size_t ttl = 1;    //!< IP_MULTICAST_TTL: 1 stays on the local network
  bool loop = true;       //!< IP_MULTICAST_LOOP: receivers on this host get the datagrams too
};

//! legikd as a NatNet server (Motive's side): `outputs.natnet` (docs/avatar-outputs.md).
struct NatNetOutputConfig {
  bool enabled = false;                 //!< the key (or --natnet-server) is present
  std::string local = "127.0.0.1";      //!< IPv4 address both sockets bind to
  std::size_t command_port = 1510;      //!< 0 = any free port
  std::size_t data_port = 1511;         //!< 0 = any free port; the multicast port in multicast mode
  std::string multicast_group;          //!< empty: unicast to each client that sent CONNECT
  std::string natnet_version = "3.1";   //!< the stream version announced: 3.0, 3.1, 4.0 ... 4.2
  std::string skeleton_name = "legik"; //!< bones are named <skeleton_name>_<bone>
  std::string naming = "motive";        //!< motive | fbx | bvh (until a client sends SetProperty)
  std::string coordinates = "local";    //!< local | global (until a client sends SetProperty)
  double client_timeout_s = 10.0;       //!< a client silent for this long is dropped
  bool allow_remote = false;            //!< a non-loopback `local` must say so
};

//! NATS output (docs/scale.md): `outputs.nats` or --nats URL.
struct NatsOutputConfig {
  bool enabled = false;                        //!< the key (or --nats) is present
  std::string url = "nats://127.0.0.1:4222";   //!< nats://HOST:PORT or tls://HOST:PORT
  std::string subject_prefix;                  //!< "" = legik.<host>.<session>
  double rate_hz = 0.0;                        //!< 0 = every frame; else an integer divisor of the source rate
  std::string user, password;                  //!< user/password authentication (both or neither)
  std::string token;                           //!< token authentication (instead of user/password)
  bool tls = false;                            //!< require TLS (also implied by a tls:// URL)
  std::string ca_file;                         //!< PEM CA certificates that sign the broker's (TLS)
  std::size_t queue = 64;                      //!< frames waiting for the sender thread; more are dropped
  bool allow_remote = false;                   //!< a broker that is not on loopback must say so
};

//! Most WebSocket sender threads (outputs.ws_threads).
inline constexpr std::size_t kMaxWsThreads = 64;

struct OutputsConfig {
  std::string listen = "127.0.0.1:8080";    //!< HOST:PORT of HTTP + WebSocket; port 0 = any free
  std::vector<std::string> udp;             //!< HOST:PORT destinations of UDP JSON
  UdpMulticastConfig udp_multicast;         //!< for the destinations that are multicast groups
  std::size_t ws_queue = 8;                 //!< frames queued per client (drop-oldest)
  std::size_t max_clients = 64;
  std::size_t ws_sndbuf = 0;                //!< SO_SNDBUF per client in bytes; 0 = system default
  //! WebSocket sender threads: 0 = cores - 1 (1 on 2 cores); 1 = the clients on the io_context thread.
  std::size_t ws_threads = 0;
  //! Write a client's message straight to its socket when nothing of its is queued or in flight
  //! (ws_session.cpp); false: every write through Beast's asynchronous write.
  bool ws_direct = true;
  //! Seconds a WebSocket client may send nothing before it is pinged; twice that, it is dropped.
  double ws_keepalive_s = 150.0;
  std::vector<std::string> allowed_origins; //!< empty: same host only; "*": any
  //! Host header names served besides IP literals and localhost (DNS rebinding); "*": any.
  std::vector<std::string> allowed_hosts;
  std::size_t max_http_connections = 256;   //!< HTTP connections not (yet) upgraded, at once
  std::size_t max_http_per_address = 64;    //!< of those, from one client address (= max_clients: one host may open all its clients at once)
  std::string up = "source";                //!< "source" (keep the source's axes), "+y" or "+z"
  std::string record;                       //!< C3D file to record markers + joints to; "" = off
  std::vector<VmcTargetConfig> vmc;         //!< VMC (OSC) targets
  NatNetOutputConfig natnet;                //!< NatNet server output
  NatsOutputConfig nats;                    //!< NATS output
};

struct LoggingConfig {
  std::string level = "info";      //!< trace | debug | info | warn | error | off
  double status_interval_s = 5.0;  //!< periodic one-line status; 0 = off
};

//! One person of the stream, listed in the config (`subjects`): how to find its labels and the
//! chain keys (markerset, model, variant, algorithm, chains, calibration, solver) it runs with,
//! over the top-level ones. Subjects the stream has but the config does not list run with the
//! top-level keys.
struct SubjectConfig {
  std::string name;        //!< the subject's name in every output
  std::string prefix;      //!< its label prefix with the ':' ("p1:"); from marker_set: "SET:"
  std::string marker_set;  //!< or: the NatNet marker set (Motive asset) it streams as
  ChainConfig chains;      //!< the top-level chain keys with the subject's own over them
};

struct ServerConfig {
  ChainConfig chains;
  std::vector<SubjectConfig> subjects;
  SourceConfig source;
  double budget_us = 1000.0;
  //! How long before a frame is due the pipeline runs a dry solve of the last frame to warm the
  //! caches (Pipeline::warm, PipelineOptions::prewarm_us); 0 = never.
  double prewarm_us = 100.0;
  OutputsConfig outputs;
  LoggingConfig logging;
};

//! Parses a legikd config (comments allowed). Throws ConfigError with the JSON path.
[[nodiscard]] ServerConfig parse_server_config(std::string_view text);
//! Reads and parses a config file; an unreadable file throws ConfigError naming it.
[[nodiscard]] ServerConfig load_server_config(const std::string& path);
//! The effective config as JSON (what --print-config prints); parses back to the same config.
[[nodiscard]] nlohmann::json to_json(const ServerConfig& config);
//! Range and cross-field checks; throws ConfigError with the path of the bad value.
void validate(const ServerConfig& config);

//! A VMC target's "HOST" or "HOST:PORT" (default port 39539) as "HOST:PORT"; localhost is
//! 127.0.0.1. Throws ConfigError at `path` for a bad port.
[[nodiscard]] std::string vmc_target(const std::string& text, const std::string& path);

//! `--natnet-server LOCAL[:COMMAND_PORT]` applied to `c`: enabled, the local address, and when a
//! port is given the command port and the data port one above it. Throws ConfigError.
void apply_natnet_server_flag(const std::string& text, NatNetOutputConfig& c);

//! A NATS URL's host and port ("nats://HOST[:PORT]", "tls://HOST[:PORT]", default port 4222);
//! throws ConfigError at `path` for anything else (credentials in the URL included).
void split_nats_url(const std::string& url, const std::string& path, std::string& host, unsigned short& port);

//! "HOST:PORT" with a numeric port 0..65535; throws ConfigError at `path` otherwise.
void split_host_port(const std::string& text, const std::string& path, std::string& host,
                     unsigned short& port);

}  // namespace legik::server
