#include "tools/progress.hpp"

#include <unistd.h>

namespace legik::cli {

Progress::Progress(bool quiet, int steps) : enabled_(!quiet && ::isatty(STDERR_FILENO) == 1), steps_(steps) {}

Progress::~Progress() { finish(); }

namespace {

constexpr int kWidth = 24;

}  // namespace

void Progress::step(const std::string& what) {
  if (!enabled_) return;
  const int filled = steps_ > 0 ? done_ * kWidth / steps_ : kWidth;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '-');
  ++done_;
  what_ = what;
  std::fprintf(stderr, "\r\033[K[%s] %d/%d %s", bar.c_str(), done_, steps_, what.c_str());
  std::fflush(stderr);
}

void Progress::advance(std::size_t done, std::size_t total) {
  if (!enabled_ || total == 0 || steps_ <= 0 || done_ == 0) return;
  // The bar spans all steps; the current step (done_ - 1 finished before it) fills its share.
  const double fraction = (static_cast<double>(done_ - 1) +
                           static_cast<double>(done) / static_cast<double>(total)) /
                          static_cast<double>(steps_);
  std::string bar(static_cast<std::size_t>(fraction * kWidth), '#');
  bar.resize(kWidth, '-');
  std::fprintf(stderr, "\r\033[K[%s] %d/%d %s: %zu/%zu (%.0f %%)", bar.c_str(), done_, steps_,
               what_.c_str(), done, total, 100.0 * static_cast<double>(done) / static_cast<double>(total));
  std::fflush(stderr);
}

void Progress::finish() {
  if (!enabled_ || done_ == 0) return;
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
  done_ = 0;
}

bool interactive_terminal() { return ::isatty(STDIN_FILENO) == 1 && ::isatty(STDERR_FILENO) == 1; }

}  // namespace legik::cli
