// `legik natnet dump FILE`, `legik natnet listen` and `legik natnet-sim FILE`: decode one NatNet
// packet; receive a live stream through NatNetClient; emulate Motive.
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "protocol/file_error.hpp"
#include "protocol/natnet_parser.hpp"
#include "server/natnet_client.hpp"
#include "server/natnet_sim.hpp"
#include "tools/commands.hpp"
#include "tools/natnet_json.hpp"

namespace legik::cli {
namespace {

namespace nn = natnet;

std::vector<std::byte> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open");
  const std::vector<char> chars((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  std::vector<std::byte> bytes(chars.size());
  for (std::size_t i = 0; i < chars.size(); ++i) bytes[i] = static_cast<std::byte>(chars[i]);
  return bytes;
}

nn::NatNetVersion version_option(const std::string& text, const char* option) {
  const auto v = nn::NatNetVersion::parse(text);
  if (!v) throw UsageError(std::string(option) + ": '" + text + "' is not a version like 3.0");
  if (!nn::is_supported(*v)) {
    throw UsageError(std::string(option) + ": NatNet " + text + " is not supported (2.0 to 4.x)");
  }
  return *v;
}

struct DumpOptions {
  std::string file;
  std::string version = "3.0";
  bool json = false;
};

void run_dump(const DumpOptions& o) {
  const nn::NatNetVersion version = version_option(o.version, "--version");
  const auto bytes = read_file(o.file);
  nn::Message message;
  const nn::ParseResult r = nn::parse_message(bytes, version, message, nn::ParseMode::Strict);
  if (r.error) {
    nn::PacketHeader header;
    const bool known = !nn::parse_header(bytes, header);
    throw FileError(o.file,
                    r.error.message() + (known ? std::string(" (message ") +
                                                     nn::message_name(header.id) + ", NatNet " +
                                                     version.to_string() + ")"
                                               : std::string()),
                    nn::kHeaderBytes + r.consumed);
  }
  const nlohmann::json j = to_json(message);
  const std::string text = o.json ? j.dump(2) + "\n" : to_text(j);
  std::fputs(text.c_str(), stdout);
}

void add_dump(CLI::App& natnet, int& exit_code) {
  auto options = std::make_shared<DumpOptions>();
  auto* dump = natnet.add_subcommand("dump", "Decode one NatNet packet file (raw UDP payload)");
  dump->add_option("FILE", options->file, "packet file: u16 id, u16 size, payload")->required();
  dump->add_option("--version", options->version,
                   "stream version for frames and model definitions (M.m, default 3.0)");
  dump->add_flag("--json", options->json, "print JSON (snake_case field names)");
  dump->callback([options, &exit_code] {
    run_dump(*options);
    exit_code = 0;
  });
}

void add_sim(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<server::NatNetSimOptions>();
  auto version = std::make_shared<std::string>("3.0");
  auto multicast = std::make_shared<std::string>();
  auto* sim = app.add_subcommand("natnet-sim", "Motive emulator: serve a C3D/TRC recording as NatNet");
  sim->add_option("FILE", o->recording,
                 "C3D or TRC recording, a captured payload TSV, or `synthetic` (the bundled walk)")
      ->required();
  sim->add_option("--local", o->local_address, "address to bind (loopback only, default 127.0.0.1)");
  sim->add_option("--command-port", o->command_port, "command port (default 1510, 0 = any)");
  sim->add_option("--data-port", o->data_port, "data source port (default 1511, 0 = any)");
  auto unicast_flag = std::make_shared<bool>(false);
  auto* unicast = sim->add_flag("--unicast", *unicast_flag,
                                "send frames to each connected client (default)");
  sim->add_option("--multicast", *multicast, "send frames to this group (loopback interface)")
      ->excludes(unicast);
  sim->add_option("--rate", o->rate, "frames per second (default: the file's rate)");
  sim->add_option("--natnet-version", *version, "stream version M.m (default 3.0)");
  sim->add_option("--up-axis", o->up_axis, "y (file axes, default) or z: turn a Y-up file Z-up")
      ->check(CLI::IsMember({"y", "z"}));
  sim->add_flag("--loop", o->loop, "start again after the last frame");
  sim->add_option("--max-frames", o->max_frames, "stop after sending this many frames (0 = no limit)");
  sim->add_option("--first-frame", o->first_frame, "NatNet number of the first frame (default: the file's)")
      ->check(CLI::NonNegativeNumber);
  sim->add_option("--ready-file", o->ready_file, "write the bound ports here once listening");
  auto appears = std::make_shared<std::vector<std::string>>();
  auto vanishes = std::make_shared<std::vector<std::string>>();
  sim->add_option("--subject-appears", *appears,
                  "NAME:SECONDS: that subject's marker set joins the model definitions and frames "
                  "SECONDS into the stream (repeatable; a recording of several named subjects)")
      ->allow_extra_args(false)
      ->take_all();
  sim->add_option("--subject-vanishes", *vanishes,
                  "NAME:START:DURATION: that subject's markers are not seen (at the origin, not "
                  "labeled) for DURATION seconds from START (repeatable)")
      ->allow_extra_args(false)
      ->take_all();
  // The flag's storage must outlive this function: CLI11 writes it while parsing (the callback
  // keeps it alive; a local shared_ptr here was a use-after-free ASan caught).
  sim->callback([o, version, multicast, unicast_flag, appears, vanishes, &exit_code] {
    o->version = version_option(*version, "--natnet-version");
    o->multicast_group = *multicast;
    try {
      for (const std::string& a : *appears) o->appears.push_back(server::parse_subject_appears(a));
      for (const std::string& v : *vanishes) o->vanishes.push_back(server::parse_subject_vanishes(v));
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    exit_code = server::run_natnet_sim(*o);
  });
}

struct ListenOptions {
  server::NatNetClientOptions client;
  std::uint64_t count = 10;
  double timeout_s = 10.0;
  bool json = false;
};

//! Receives frames through NatNetClient (as legikd does) and prints them, one per line.
int run_listen(const ListenOptions& o) {
  boost::asio::io_context io;
  std::uint64_t printed = 0;
  server::NatNetClient client(io, o.client, [&](const nn::Frame& frame) {
    if (printed >= o.count) return;
    const nlohmann::json j = to_json(frame);
    const std::string line = o.json ? j.dump() + "\n"
                                    : "frame " + std::to_string(frame.frame_number) + ": " +
                                          std::to_string(frame.labeled_markers.size()) +
                                          " labeled markers\n";
    std::fputs(line.c_str(), stdout);
    std::fflush(stdout);
    if (++printed == o.count) io.stop();
  });
  client.start();
  io.run_for(std::chrono::milliseconds(static_cast<std::int64_t>(o.timeout_s * 1000)));
  const auto& s = client.stats();
  std::fprintf(stderr,
               "natnet listen: %llu frames, %llu gaps, %llu dropped, %llu parse errors, NatNet %s\n",
               static_cast<unsigned long long>(s.frames),
               static_cast<unsigned long long>(s.frame_gaps),
               static_cast<unsigned long long>(s.frames_dropped),
               static_cast<unsigned long long>(s.parse_errors),
               client.version().to_string().c_str());
  client.stop();
  return printed >= o.count ? 0 : 1;
}

void add_listen(CLI::App& natnet, int& exit_code) {
  auto o = std::make_shared<ListenOptions>();
  auto group = std::make_shared<std::string>();
  auto* listen = natnet.add_subcommand("listen", "Receive frames from a NatNet server and print them");
  listen->add_option("--server", o->client.server_address, "server address (default 127.0.0.1)");
  listen->add_option("--command-port", o->client.command_port, "server command port (1510)");
  listen->add_option("--local", o->client.local_address, "local interface address (127.0.0.1)");
  listen->add_option("--multicast", *group, "join this group for frames (default: unicast)");
  listen->add_option("--data-port", o->client.data_port, "multicast data port (1511)");
  listen->add_option("--count", o->count, "stop after this many frames (default 10)");
  listen->add_option("--timeout", o->timeout_s, "give up after this many seconds (default 10)");
  listen->add_flag("--json", o->json, "print each frame as one JSON line");
  listen->callback([o, group, &exit_code] {
    o->client.multicast = !group->empty();
    if (o->client.multicast) o->client.multicast_group = *group;
    exit_code = run_listen(*o);
  });
}

}  // namespace

void add_natnet(CLI::App& app, int& exit_code) {
  auto* natnet = app.add_subcommand("natnet", "NatNet packet tools");
  natnet->require_subcommand(1);
  add_dump(*natnet, exit_code);
  add_listen(*natnet, exit_code);
  add_sim(app, exit_code);
}

}  // namespace legik::cli
