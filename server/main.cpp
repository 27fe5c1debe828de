// legikd: the real-time IK server. Command line and config file -> App; the only catch-all.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "config/config_error.hpp"
#include "config/thesis_syntax.hpp"
#include "legik/version.hpp"
#include "server/app.hpp"
#include "server/replay_speed.hpp"
#include "server/server_config.hpp"

namespace {

using legik::server::ServerConfig;

struct Flags {
  std::string config_file;
  bool print_config = false;
  std::string replay, natnet, local, listen, log_level, markerset, model, variant, algorithm;
  std::string joints_left, joints_right, constraints_left, constraints_right, record, up;
  std::string natnet_up, calibration_trial;
  double calibration_seconds = 0.0;
  std::size_t calibration_frames = 0;
  std::string speed;
  double budget_us = 0.0, status_interval = -1.0;
  double prewarm_us = -1.0;
  bool loop = false, no_loop = false, unicast = false, synthetic = false;
  std::vector<std::string> udp, origins, hosts, vmc;
  bool vmc_allow_remote = false;
  std::string natnet_server;
  bool natnet_allow_remote = false;
  std::string nats;
  bool nats_allow_remote = false;
  std::size_t ws_queue = 0, max_clients = 0, ws_sndbuf = 0;
  int ws_threads = -1;
  std::string ws_direct;
  std::string udp_multicast_if;
};

void add_flags(CLI::App& app, Flags& f) {
  app.add_option("--config", f.config_file, "JSON config file (chain schema + server keys)");
  app.add_flag("--print-config", f.print_config, "print the effective config as JSON and exit");
  app.add_option("--replay", f.replay, "replay a C3D or TRC file in real time");
  app.add_flag("--synthetic", f.synthetic, "serve the bundled synthetic trial (the default)");
  app.add_option("--speed", f.speed,
                 "replay speed factor (0, 100], or max: as fast as solved and published, no frame skipped");
  app.add_flag("--loop", f.loop, "replay: start again after the last frame");
  app.add_flag("--no-loop", f.no_loop, "replay: stop after the last frame");
  app.add_option("--natnet", f.natnet, "NatNet server address (live source)");
  app.add_option("--local", f.local, "NatNet local interface address");
  app.add_flag("--unicast", f.unicast, "NatNet unicast instead of multicast");
  app.add_option("--natnet-up", f.natnet_up, "the NatNet stream's up axis: y (Motive's default) or z");
  app.add_option("--calibration-seconds", f.calibration_seconds,
                 "calibrate from this many seconds (live: of fully visible frames, default 3)");
  app.add_option("--calibration-frames", f.calibration_frames, "calibrate from this many frames");
  app.add_option("--calibration-trial", f.calibration_trial, "calibrate from this C3D/TRC file");
  app.add_option("--listen", f.listen, "HTTP/WebSocket HOST:PORT (default 127.0.0.1:8080; port 0 = any free)");
  app.add_option("--udp", f.udp, "UDP JSON destination HOST:PORT (repeatable)");
  app.add_option("--vmc", f.vmc, "VMC (OSC) target HOST[:PORT], default port 39539 (repeatable)");
  app.add_flag("--vmc-allow-remote", f.vmc_allow_remote, "allow --vmc targets that are not on loopback");
  app.add_option("--natnet-server", f.natnet_server,
                 "serve NatNet (as Motive) on LOCAL[:COMMAND_PORT]; data port = command port + 1 (default 1510/1511)");
  app.add_flag("--natnet-allow-remote", f.natnet_allow_remote, "allow a --natnet-server address that is not loopback");
  app.add_option("--nats", f.nats, "publish to the NATS broker at URL (nats://HOST[:PORT]; docs/scale.md)");
  app.add_flag("--nats-allow-remote", f.nats_allow_remote, "allow a --nats broker that is not on loopback");
  app.add_option("--record", f.record, "record markers and joints to a C3D file");
  app.add_option("--budget-us", f.budget_us, "per-frame budget in microseconds (default 1000)");
  app.add_option("--prewarm-us", f.prewarm_us,
                 "dry-run the last frame this long before the next is due, to warm the caches "
                 "(default 100; 0 = off)")
      ->check(CLI::Range(0.0, 1e5));
  app.add_option("--ws-queue", f.ws_queue, "frames queued per WebSocket client (default 8)");
  app.add_option("--max-clients", f.max_clients, "WebSocket clients at once (default 64)");
  app.add_option("--ws-sndbuf", f.ws_sndbuf, "SO_SNDBUF of each client socket in bytes (default: system)");
  app.add_option("--ws-threads", f.ws_threads,
                 "WebSocket sender threads (default 0 = cores - 1, 1 on 2 cores; 1 = on the server's thread)")
      ->check(CLI::Range(0, static_cast<int>(legik::server::kMaxWsThreads)));
  app.add_option("--ws-direct", f.ws_direct,
                 "true (default): a frame for a client with nothing queued goes to its socket at once; false: "
                 "every write through Beast's async_write")
      ->check(CLI::IsMember({"true", "false"}));
  app.add_option("--allow-origin", f.origins, "allowed WebSocket Origin (repeatable; * = any)");
  app.add_option("--allow-host", f.hosts, "a Host name served besides IP addresses and localhost (repeatable; * = any)");
  app.add_option("--udp-multicast-if", f.udp_multicast_if,
                 "IPv4 address of the interface UDP JSON to multicast groups leaves from (default: the route's)");
  app.add_option("--up", f.up, "output up axis: source (default), +y or +z");
  app.add_option("--log-level", f.log_level, "trace|debug|info|warn|error|off");
  app.add_option("--status-interval", f.status_interval, "seconds between status lines (0 = off)");
  app.add_option("--markerset", f.markerset,
                 "auto|NAME|FILE.json: a protocol of config/marker_sets (plugin-gait, bts-davis, ...), a heel-less "
                 "chain NAME-no-heel, or a protocol file");
  app.add_option("--model", f.model, "auto (default: tracked where its markers exist, else cluster where thigh, shank and foot "
                 "clusters exist, else thesis with the prior, on the heel-less chain where there are no heel "
                 "markers)|thesis|tracked|cluster");
  app.add_option("--variant", f.variant, "unconstrained|sacrum|constrained|prior (thesis model; implies it under --model auto)");
  app.add_option("--algorithm", f.algorithm, "fabrik|ccd|analytic|lsq");
  app.add_option("--joints-left", f.joints_left, "left chain, thesis syntax {j;j;j;j}");
  app.add_option("--joints-right", f.joints_right, "right chain, thesis syntax {j;j;j;j}");
  app.add_option("--joints-constraints-left", f.constraints_left, "{j->[up,down,left,right];...}");
  app.add_option("--joints-constraints-right", f.constraints_right, "{j->[up,down,left,right];...}");
}

void apply_chain_flags(const Flags& f, legik::ChainConfig& c) {
  if (!f.markerset.empty()) c.markerset = f.markerset;
  if (!f.model.empty()) c.model = f.model;
  if (!f.variant.empty()) c.variant = f.variant;
  if (!f.algorithm.empty()) c.algorithm = f.algorithm;
  if (f.calibration_seconds > 0.0) c.calibration = {legik::CalibrationKind::Seconds, 0, f.calibration_seconds, {}};
  if (f.calibration_frames > 0) c.calibration = {legik::CalibrationKind::Frames, f.calibration_frames, 0.0, {}};
  if (!f.calibration_trial.empty()) c.calibration = {legik::CalibrationKind::Trial, 0, 0.0, f.calibration_trial};
  const auto side = [](std::optional<legik::ChainSpec>& spec, const std::string& joints,
                       const std::string& constraints, const char* jname, const char* cname) {
    if (!joints.empty()) {
      if (!spec) spec.emplace();
      spec->joints = legik::parse_joint_list(joints, jname);
    }
    if (!constraints.empty()) {
      if (!spec) throw legik::ConfigError(cname, "needs the chain's joints too");
      spec->constraints = legik::parse_joint_constraints(constraints, cname);
    }
  };
  side(c.left, f.joints_left, f.constraints_left, "--joints-left", "--joints-constraints-left");
  side(c.right, f.joints_right, f.constraints_right, "--joints-right", "--joints-constraints-right");
}

ServerConfig make_config(const Flags& f) {
  ServerConfig c;
  if (!f.config_file.empty()) c = legik::server::load_server_config(f.config_file);
  if (!f.record.empty()) c.outputs.record = f.record;
  if (f.synthetic) c.source.kind = "synthetic";
  if (!f.replay.empty()) {
    c.source.kind = "replay";
    c.source.file = f.replay;
  }
  if (!f.natnet.empty()) {
    c.source.kind = "natnet";
    c.source.natnet_server = f.natnet;
  }
  if (!f.local.empty()) c.source.natnet_local = f.local;
  if (f.unicast) c.source.natnet_unicast = true;
  if (!f.natnet_up.empty()) c.source.natnet_up = f.natnet_up;
  if (!f.speed.empty()) c.source.speed = legik::server::parse_speed(f.speed, "--speed");
  if (f.loop) c.source.loop = true;
  if (f.no_loop) c.source.loop = false;
  if (!f.listen.empty()) c.outputs.listen = f.listen;
  if (!f.udp.empty()) c.outputs.udp = f.udp;
  if (!f.origins.empty()) c.outputs.allowed_origins = f.origins;
  if (!f.hosts.empty()) c.outputs.allowed_hosts = f.hosts;
  if (!f.vmc.empty()) {
    c.outputs.vmc.clear();
    for (const std::string& t : f.vmc) {
      legik::server::VmcTargetConfig v;
      v.target = legik::server::vmc_target(t, "--vmc");
      v.allow_remote = f.vmc_allow_remote;
      c.outputs.vmc.push_back(v);
    }
  }
  if (!f.natnet_server.empty()) legik::server::apply_natnet_server_flag(f.natnet_server, c.outputs.natnet);
  if (f.natnet_allow_remote) c.outputs.natnet.allow_remote = true;
  if (!f.nats.empty()) {
    c.outputs.nats.enabled = true;
    c.outputs.nats.url = f.nats;
  }
  if (f.nats_allow_remote) c.outputs.nats.allow_remote = true;
  if (!f.up.empty()) c.outputs.up = f.up;
  if (f.ws_queue != 0) c.outputs.ws_queue = f.ws_queue;
  if (f.max_clients != 0) c.outputs.max_clients = f.max_clients;
  if (f.ws_sndbuf != 0) c.outputs.ws_sndbuf = f.ws_sndbuf;
  if (!f.udp_multicast_if.empty()) c.outputs.udp_multicast.interface = f.udp_multicast_if;
  if (f.ws_threads >= 0) c.outputs.ws_threads = static_cast<std::size_t>(f.ws_threads);
  if (!f.ws_direct.empty()) c.outputs.ws_direct = f.ws_direct == "true";
  if (f.budget_us != 0.0) c.budget_us = f.budget_us;
  if (f.prewarm_us >= 0.0) c.prewarm_us = f.prewarm_us;
  if (!f.log_level.empty()) c.logging.level = f.log_level;
  if (f.status_interval >= 0.0) c.logging.status_interval_s = f.status_interval;
  apply_chain_flags(f, c.chains);
  // Flags go through the same checks as the file: re-parse the merged config.
  return legik::server::parse_server_config(legik::server::to_json(c).dump());
}

int serve(const ServerConfig& config) {
  auto logger = spdlog::stderr_color_mt("legikd");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(config.logging.level));
  legik::server::App app(config);
  const auto& ep = app.endpoint();
  const std::string host = ep.address().to_string();
  const unsigned port = ep.port();
  std::printf("legikd listening on %s:%u\n  dashboard http://%s:%u/\n  stream    ws://%s:%u/stream\n",
              host.c_str(), port, host.c_str(), port, host.c_str(), port);
  std::fflush(stdout);
  return app.run();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"legikd: real-time lower-body IK server (WebSocket/UDP JSON, VMC, NatNet and NATS out)"};
  cli.set_version_flag("--version,-V", std::string("legikd ") + legik::kVersion);
  Flags flags;
  add_flags(cli, flags);
  try {
    cli.parse(argc, argv);
    const ServerConfig config = make_config(flags);
    if (flags.print_config) {
      std::printf("%s\n", legik::server::to_json(config).dump(2).c_str());
      return 0;
    }
    return serve(config);
  } catch (const CLI::CallForHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return cli.exit(e);
  } catch (const legik::server::StartInterrupted& e) {
    std::fprintf(stderr, "legikd: %s\n", e.what());
    return 0;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "legikd: %s (see legikd --help)\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "legikd: %s\n", e.what());
    return 2;
  }
}
