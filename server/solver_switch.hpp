#pragma once

// Live switching of the chains' algorithm and variant (`set_algorithm`): a FrameSolver that
// forwards to the current model and replaces it, between two frames, by one a factory builds.
// io_context thread only (the pipeline solves on the same thread, so a switch never lands
// inside a solve).

#include <chrono>
#include <functional>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include "server/client_messages.hpp"
#include "server/frame_solver.hpp"

namespace legik::server {

//! Builds (and calibrates) the frame solver for an algorithm and a variant. Throws
//! std::invalid_argument / ConfigError naming what is wrong.
using SolverFactory =
    std::function<std::unique_ptr<FrameSolver>(const std::string& algorithm, const std::string& variant)>;

class SwitchableSolver final : public FrameSolver, public AlgorithmControl {
 public:
  static constexpr std::chrono::milliseconds kMinSwitchInterval{500};

  //! `initial` is the solver the stream starts with (non-null); `factory` builds the others.
  //! `min_interval`: the shortest time between two switches (kMinSwitchInterval in legikd; 0: no
  //! limit at all).
  SwitchableSolver(SolverFactory factory, std::unique_ptr<FrameSolver> initial,
                   std::chrono::milliseconds min_interval = kMinSwitchInterval);

  [[nodiscard]] const std::vector<ChainInfo>& chains() const noexcept override;
  void solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept override;
  void reset() noexcept override;
  void warm(std::span<const Marker> markers, std::vector<ChainFrame>& scratch) noexcept override;

  //! {"op":"algorithms"}: the chains with their algorithm/variant and the names accepted.
  [[nodiscard]] std::string algorithms() const override;
  //! {"op":"set_algorithm","algorithm":"ccd","variant":"constrained"}: at least one of the two.
  //! Throws std::invalid_argument naming the bad key or value, or a switch that would change
  //! the chains' joints; the current solver is then kept.
  //! A switch rebuilds and recalibrates the solver on the server thread: the next one is
  //! accepted no sooner than min_interval and 9 rebuild durations after it (all clients
  //! together: rebuilds take at most a tenth of the thread); one sooner throws RateLimited.
  std::string set_algorithm(const nlohmann::json& msg) override;
  //! When the next switch is accepted (none before the first switch).
  [[nodiscard]] std::optional<std::chrono::steady_clock::time_point> next_switch() const noexcept {
    return next_switch_;
  }
  //! The solver frames go to now (replaced by a switch).
  [[nodiscard]] FrameSolver& current() noexcept { return *current_; }
  //! Called after every successful switch (the app refreshes hello and the stream info).
  void on_switched(std::function<void()> callback) { on_switched_ = std::move(callback); }

 private:
  SolverFactory factory_;
  std::unique_ptr<FrameSolver> current_;
  std::function<void()> on_switched_;
  std::chrono::milliseconds min_interval_;
  std::optional<std::chrono::steady_clock::time_point> next_switch_;  //!< none before the first switch
  long long last_build_ms_ = 0;
};

}  // namespace legik::server
