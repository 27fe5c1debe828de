#include "server/client_messages.hpp"

#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "config/load_config.hpp"
#include "server/result_json.hpp"

namespace legik::server {

ClientReply handle_client_message(std::string_view text, const StreamInfo& info,
                                  SourceControl* control, Subscription& sub,
                                  AlgorithmControl* algorithms) {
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
