#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace legik::cli {

//! A one-line progress bar on stderr, drawn only when stderr is a terminal (and not --quiet):
//! piped or redirected output never sees control characters.
class Progress {
 public:
  Progress(bool quiet, int steps);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  //! Marks the start of the next step, e.g. "solving 10000 frames".
  void step(const std::string& what);
  //! More steps than announced (one solve per subject of a multi-person recording).
  void add_steps(int n) noexcept { steps_ += n; }
  //! Redraws the bar inside the current step: `done` of `total` units of it (e.g. frames).
  void advance(std::size_t done, std::size_t total);
  //! Erases the bar (before printing results).
  void finish();
  [[nodiscard]] bool enabled() const noexcept { return enabled_; }

 private:
  bool enabled_ = false;
  int steps_ = 1;
  int done_ = 0;
  std::string what_;
};

//! True when both stdin and stderr are terminals (the interactive flow may prompt).
[[nodiscard]] bool interactive_terminal();

}  // namespace legik::cli
