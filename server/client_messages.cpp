#include "server/client_messages.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "config/load_config.hpp"
#include "server/result_json.hpp"

namespace legik::server {

bool ControlRateLimit::allow(Clock::time_point now) noexcept {
  if (last_) {
    const double elapsed = std::chrono::duration<double>(now - *last_).count();
    tokens_ = std::min(burst_, tokens_ + std::max(0.0, elapsed) * rate_);
  }
  last_ = now;
  if (tokens_ < 1.0) return false;
  tokens_ -= 1.0;
  return true;
}

ClientReply handle_client_message(std::string_view text, const StreamInfo& info,
                                  SourceControl* control, Subscription& sub,
                                  AlgorithmControl* algorithms, ControlRateLimit* limit) {
  ClientReply reply;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // "malformed JSON: parse error at line 1, column 2: syntax error while parsing ..."
    reply.malformed = true;
    reply.text = error_message("bad_request", "malformed JSON: " + without_json_prefix(e.what()));
    return reply;
  }
  const auto op = j.is_object() ? j.find("op") : j.end();
  if (!j.is_object() || op == j.end() || !op->is_string()) {
    reply.text = error_message("bad_request", "a message must be a JSON object with a string \"op\"");
    return reply;
  }
  const auto name = op->get<std::string>();
  if (name == "subscribe") {
    std::string error;
    if (auto parsed = parse_subscribe(text, info, error)) {
      sub = *parsed;
      reply.subscribed = true;
      reply.text = subscribed_message(sub, info);
    } else {
      reply.text = error_message("bad_request", error);
    }
    return reply;
  }
  // Queries are cheap; anything that changes the source or rebuilds the solver spends a token.
  if (limit != nullptr && name != "algorithms" && name != "replay" && !limit->allow(ControlRateLimit::Clock::now())) {
    reply.rate_limited = true;
    reply.text = error_message("rate_limited", fmt::format("too many control messages: at most {} per second "
                                                           "(this one, '{}', was not carried out)",
                                                           limit->rate(), name));
    return reply;
  }
  try {
    if (algorithms != nullptr && (name == "algorithms" || name == "set_algorithm")) {
      reply.text = name == "algorithms" ? algorithms->algorithms() : algorithms->set_algorithm(j);
      return reply;
    }
    if (control != nullptr) {
      if (auto r = control->control(name, j)) {
        reply.text = std::move(*r);
        return reply;
      }
    }
  } catch (const RateLimited& e) {
    reply.rate_limited = true;
    reply.text = error_message("rate_limited", e.what());
    return reply;
  } catch (const std::exception& e) {
    reply.text = error_message("bad_request", e.what());
    return reply;
  }
  reply.text = error_message(
      "bad_request",
      fmt::format("unknown op '{}' (expected subscribe{}{})", name,
                  control != nullptr ? ", pause, resume, seek, speed, loop, replay" : "",
                  algorithms != nullptr ? ", algorithms, set_algorithm" : ""));
  return reply;
}

}  // namespace legik::server
