#include "tools/progress.hpp"

#include <unistd.h>

namespace legik::cli {

Progress::Progress(bool quiet, int steps) : enabled_(!quiet && ::isatty(STDERR_FILENO) == 1), steps_(steps) {}

Progress::~Progress() { finish(); }

void Progress::step(const std::string& what) {
  if (!enabled_) return;
  constexpr int kWidth = 24;
  const int filled = steps_ > 0 ? done_ * kWidth / steps_ : kWidth;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '-');
  ++done_;
  std::fprintf(stderr, "\r\033[K[%s] %d/%d %s", bar.c_str(), done_, steps_, what.c_str());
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
