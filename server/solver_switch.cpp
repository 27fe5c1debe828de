#include "server/solver_switch.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "server/switch_request.hpp"
#include "solver/leg_model.hpp"
#include "solver/solver.hpp"

namespace legik::server {

SwitchableSolver::SwitchableSolver(SolverFactory factory, std::unique_ptr<FrameSolver> initial,
                                   std::chrono::milliseconds min_interval)
    : factory_(std::move(factory)), current_(std::move(initial)), min_interval_(min_interval) {
  if (!current_ || current_->chains().empty()) throw std::invalid_argument("no chains to solve");
}

const std::vector<ChainInfo>& SwitchableSolver::chains() const noexcept { return current_->chains(); }

void SwitchableSolver::solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept {
  current_->solve(markers, out);
}

void SwitchableSolver::reset() noexcept { current_->reset(); }

void SwitchableSolver::warm(std::span<const Marker> markers, std::vector<ChainFrame>& scratch) noexcept {
  current_->warm(markers, scratch);
}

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
  const ChainInfo& now = current_->chains().front();
  const auto& variant_list = thesis_variant_names();
  const SwitchRequest r = parse_switch_request(msg, now, solver_names(), variant_list);
  const std::string& algorithm = r.algorithm;
  const std::string& variant = r.variant;
  const auto t = std::chrono::steady_clock::now();
  if (next_switch_ && t < *next_switch_) {
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(*next_switch_ - t).count();
    throw RateLimited(fmt::format("switching too often: the next set_algorithm is accepted in {} ms (a switch "
                                  "rebuilds the model on the server thread; the last took {} ms); the chains "
                                  "keep {}/{}", wait, last_build_ms_, now.algorithm, now.variant));
  }
  std::unique_ptr<FrameSolver> next;
  try {
    next = factory_(algorithm, variant);
  } catch (const std::exception& e) {
    throw std::invalid_argument(fmt::format("cannot switch to {}/{}: {}", algorithm, variant, e.what()));
  }
  // The rebuild ran on the server thread: the next one waits at least min_interval and at least
  // 9 times as long as this one took, so rebuilds take at most a tenth of its time, however slow
  // the machine or the build (a sanitizer build is ~10x slower).
  const auto built = std::chrono::steady_clock::now();
  last_build_ms_ = std::chrono::duration_cast<std::chrono::milliseconds>(built - t).count();
  if (min_interval_.count() > 0) {  // 0: no limit (tests)
    next_switch_ = built + std::max<std::chrono::steady_clock::duration>(min_interval_, 9 * (built - t));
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
