#include "server/solver_switch.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "solver/leg_model.hpp"
#include "solver/solver.hpp"

namespace legik::server {
namespace {

// The optional string `key` of `msg`, else `fallback`; a present non-string is an error.
std::string string_or(const nlohmann::json& msg, const char* key, const std::string& fallback) {
  const auto it = msg.find(key);
  if (it == msg.end()) return fallback;
  if (!it->is_string()) throw std::invalid_argument(fmt::format("'{}' must be a string", key));
  return it->get<std::string>();
}

void require_one_of(const std::string& value, const std::vector<std::string_view>& names,
                    const char* key) {
  if (std::find(names.begin(), names.end(), value) == names.end()) {
    throw std::invalid_argument(
        fmt::format("unknown {} '{}' (expected one of: {})", key, value, fmt::join(names, ", ")));
  }
}

}  // namespace

SwitchableSolver::SwitchableSolver(SolverFactory factory, std::unique_ptr<FrameSolver> initial)
    : factory_(std::move(factory)), current_(std::move(initial)) {
  if (!current_ || current_->chains().empty()) throw std::invalid_argument("no chains to solve");
}

const std::vector<ChainInfo>& SwitchableSolver::chains() const noexcept { return current_->chains(); }

void SwitchableSolver::solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept {
  current_->solve(markers, out);
}

void SwitchableSolver::reset() noexcept { current_->reset(); }

std::string SwitchableSolver::algorithms() const {
  nlohmann::json chains = nlohmann::json::array();
  for (const ChainInfo& c : current_->chains()) {
    chains.push_back({{"name", c.name}, {"model", c.model}, {"algorithm", c.algorithm},
                      {"variant", c.variant}});
  }
  const nlohmann::json j = {{"op", "algorithms"},
                            {"chains", std::move(chains)},
                            {"algorithms", solver_names()},
                            {"variants", thesis_variant_names()}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string SwitchableSolver::set_algorithm(const nlohmann::json& msg) {
  if (!msg.contains("algorithm") && !msg.contains("variant")) {
    throw std::invalid_argument("set_algorithm needs 'algorithm' or 'variant'");
  }
  const ChainInfo& now = current_->chains().front();
  const std::string algorithm = string_or(msg, "algorithm", now.algorithm);
  const std::string variant = string_or(msg, "variant", now.variant);
  require_one_of(algorithm, solver_names(), "algorithm");
  require_one_of(variant, thesis_variant_names(), "variant");
  if (variant != now.variant && now.model != "thesis") {
    throw std::invalid_argument(fmt::format("variants apply to the thesis model only (this stream "
                                            "runs the {} model)", now.model));
  }
  std::unique_ptr<FrameSolver> next;
  try {
    next = factory_(algorithm, variant);
  } catch (const std::exception& e) {
    throw std::invalid_argument(fmt::format("cannot switch to {}/{}: {}", algorithm, variant, e.what()));
  }
  const auto& a = current_->chains();
  const auto& b = next->chains();
  const bool same_joints = a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(),
      [](const ChainInfo& x, const ChainInfo& y) { return x.name == y.name && x.joints == y.joints; });
  if (!same_joints) {
    throw std::invalid_argument(fmt::format(
        "switching to {}/{} would change the chains' joints; restart legikd with it instead",
        algorithm, variant));
  }
  current_ = std::move(next);
  if (on_switched_) on_switched_();
  return algorithms();
}

}  // namespace legik::server
