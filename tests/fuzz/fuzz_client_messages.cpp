// libFuzzer target for WebSocket client messages: each input is one text message handled as
// legikd handles it (handle_client_message: JSON, op dispatch, subscribe parsing, the replay
// source's controls, set_algorithm's request parsing and the per-client control rate limit),
// followed by publishing a frame under the client's subscription.
// Invariants: nothing throws; every reply is a JSON object with a string "op"; malformed JSON is
// an error reply; a `subscribed` reply, sent back as a subscribe request, selects the same
// frames (round trip); the filtered frame is valid JSON.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "server/client_messages.hpp"
#include "server/metrics.hpp"
#include "server/replay_source.hpp"
#include "server/result_json.hpp"
#include "server/switch_request.hpp"
#include "tests/server/stream_fixture.hpp"

namespace ls = legik::server;
using nlohmann::json;

namespace {

// set_algorithm as SwitchableSolver parses it (the solver rebuild itself is not fuzzed: it is
// the leg models' code, driven by two validated names).
class Algorithms final : public ls::AlgorithmControl {
 public:
  explicit Algorithms(const ls::StreamInfo& info) : info_(info) {}
  [[nodiscard]] std::string algorithms() const override { return R"({"op":"algorithms"})"; }
  std::string set_algorithm(const json& msg) override {
    static constexpr std::string_view kAlgorithms[] = {"fabrik", "analytic", "ccd", "lsq"};
    static constexpr std::string_view kVariants[] = {"unconstrained", "sacrum", "constrained", "prior"};
    const ls::SwitchRequest r = ls::parse_switch_request(msg, info_.chains.front(), kAlgorithms, kVariants);
    if (r.algorithm.empty() || r.variant.empty()) std::abort();
    if (++switches_ % 3 == 0) throw ls::RateLimited("switching too often");
    return json{{"op", "algorithms"}, {"algorithm", r.algorithm}, {"variant", r.variant}}.dump();
  }

 private:
  const ls::StreamInfo& info_;
  int switches_ = 0;
};

struct World {
  World() {
    legik::Trial t;
    t.source = "fuzz.trc";
    t.labels = {"A", "B"};
    t.rate = 100.0;
    t.frame_count = 50;
    t.markers.assign(t.frame_count * t.labels.size(), legik::Marker{});
    replay = std::make_unique<ls::ReplaySource>(io, std::move(t), ls::ReplayOptions{1.0, true},
                                                [](const ls::SourceFrame&) {}, metrics);
    replay->start();
  }
  ls::asio::io_context io;
  ls::Metrics metrics;
  ls::StreamInfo info = legik::test::two_chain_stream();
  std::unique_ptr<ls::ReplaySource> replay;
  Algorithms algorithms{info};
  ls::ControlRateLimit limit{1e5, 1.0};  // mostly allowed at fuzzing speed, sometimes limited
  ls::FrameWriter writer;
  ls::FrameRecord frame = legik::test::sample_frame(7);
};

// The same selection: chains, the joints of selected chains, fields, decimation, stats.
bool same_selection(const ls::Subscription& a, const ls::Subscription& b, const ls::StreamInfo& info) {
  if (a.fields != b.fields || a.divisor != b.divisor || a.stats != b.stats) return false;
  for (std::size_t c = 0; c < info.chains.size(); ++c) {
    if (a.wants_chain(c) != b.wants_chain(c)) return false;
    if (!a.wants_chain(c)) continue;
    for (std::size_t j = 0; j < info.chains[c].joints.size(); ++j) {
      if (a.wants_joint(c, j) != b.wants_joint(c, j)) return false;
    }
  }
  return true;
}

json parse_reply(const std::string& text) {
  const json j = json::parse(text, nullptr, false);
  if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) std::abort();
  return j;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static World w;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  ls::Subscription sub = ls::default_subscription(w.info);
  const ls::ClientReply reply =
      ls::handle_client_message(text, w.info, w.replay.get(), sub, &w.algorithms, &w.limit);
  const json r = parse_reply(reply.text);
  if (reply.malformed && r["op"] != "error") std::abort();
  if (reply.rate_limited && (r["op"] != "error" || r["code"] != "rate_limited")) std::abort();
  if (reply.subscribed) {
    if (r["op"] != "subscribed" || sub.divisor == 0) std::abort();
    json again = r;
    again["op"] = "subscribe";
    again.erase("divisor");
    ls::Subscription back = ls::default_subscription(w.info);
    const ls::ClientReply second = ls::handle_client_message(again.dump(), w.info, nullptr, back);
    if (!second.subscribed || !same_selection(sub, back, w.info)) std::abort();
  }
  const std::string_view frame = w.writer.write(w.frame, w.info, sub);
  if (json::parse(frame, nullptr, false).is_discarded()) std::abort();
  w.io.poll();  // lets the replay timer run (its handlers must not pile up)
  return 0;
}
