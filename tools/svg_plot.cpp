#include "tools/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include <fmt/format.h>

namespace legik::cli {
namespace {

constexpr double kLeft = 58;
constexpr double kRight = 12;
constexpr double kTitle = 26;  // title line; the legend rows follow, then the frame
constexpr double kBottom = 40;
constexpr std::size_t kMaxPoints = 4000;

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  //! Adds a 4 % margin so lines at the extremes stay off the frame.
  void finish() {
    if (!std::isfinite(lo)) lo = 0, hi = 1;
    if (hi - lo < 1e-12) lo -= 0.5, hi += 0.5;
    const double margin = 0.04 * (hi - lo);
    lo -= margin;
    hi += margin;
  }
  [[nodiscard]] double span() const { return hi - lo; }
};

//! A "nice" tick step (1, 2 or 5 times a power of ten) giving about `count` ticks.
double tick_step(double span, int count) {
  const double raw = span / count;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (raw <= m * mag) return m * mag;
  }
  return 10.0 * mag;
}

struct Frame {
  Range x, y;
  double top = kTitle, w = 0, h = 0;
  [[nodiscard]] double px(double v) const { return kLeft + (v - x.lo) / x.span() * w; }
  [[nodiscard]] double py(double v) const { return top + h - (v - y.lo) / y.span() * h; }
};

void equalize(Frame& f) {
  const double sx = f.x.span() / f.w;
  const double sy = f.y.span() / f.h;
  const double s = std::max(sx, sy);
  const double cx = (f.x.lo + f.x.hi) / 2, cy = (f.y.lo + f.y.hi) / 2;
  f.x = {cx - s * f.w / 2, cx + s * f.w / 2};
  f.y = {cy - s * f.h / 2, cy + s * f.h / 2};
}

void draw_axes(fmt::memory_buffer& out, const Frame& f, const PlotSpec& spec) {
  auto o = std::back_inserter(out);
  fmt::format_to(o, "<rect x='{:.1f}' y='{:.1f}' width='{:.1f}' height='{:.1f}' class='frame'/>", kLeft, f.top, f.w, f.h);
  const double xs = tick_step(f.x.span(), 6);
  for (double v = std::ceil(f.x.lo / xs) * xs; v <= f.x.hi + 1e-9 * xs; v += xs) {
    fmt::format_to(o, "<line x1='{0:.1f}' x2='{0:.1f}' y1='{1:.1f}' y2='{2:.1f}' class='grid'/>"
                      "<text x='{0:.1f}' y='{3:.1f}' class='tick' text-anchor='middle'>{4:g}</text>",
                   f.px(v), f.top, f.top + f.h, f.top + f.h + 14, std::abs(v) < xs * 1e-6 ? 0.0 : v);
  }
  const double ys = tick_step(f.y.span(), 5);
  for (double v = std::ceil(f.y.lo / ys) * ys; v <= f.y.hi + 1e-9 * ys; v += ys) {
    fmt::format_to(o, "<line x1='{0:.1f}' x2='{1:.1f}' y1='{2:.1f}' y2='{2:.1f}' class='grid'/>"
                      "<text x='{3:.1f}' y='{4:.1f}' class='tick' text-anchor='end'>{5:g}</text>",
                   kLeft, kLeft + f.w, f.py(v), kLeft - 4, f.py(v) + 4, std::abs(v) < ys * 1e-6 ? 0.0 : v);
  }
  fmt::format_to(o, "<text x='{:.1f}' y='16' class='title'>{}</text>", kLeft, html_escape(spec.title));
  fmt::format_to(o, "<text x='{:.1f}' y='{:.1f}' class='label' text-anchor='middle'>{}</text>", kLeft + f.w / 2,
                 f.top + f.h + 32, html_escape(spec.x_label));
  fmt::format_to(o, "<text transform='translate(14 {:.1f}) rotate(-90)' class='label' text-anchor='middle'>{}</text>",
                 f.top + f.h / 2, html_escape(spec.y_label));
}

void draw_series(fmt::memory_buffer& out, const Frame& f, const PlotSeries& s) {
  auto o = std::back_inserter(out);
  const std::size_t n = std::min(s.x.size(), s.y.size());
  const std::size_t stride = std::max<std::size_t>(1, (n + kMaxPoints - 1) / kMaxPoints);
  fmt::format_to(o, "<path class='series' stroke='{}' d='", s.color);
  bool pen_down = false;
  for (std::size_t i = 0; i < n; i += stride) {
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
      pen_down = false;
      continue;
    }
    fmt::format_to(o, "{}{:.1f} {:.1f}", pen_down ? "L" : "M", f.px(s.x[i]), f.py(s.y[i]));
    pen_down = true;
  }
  fmt::format_to(o, "'><title>{}</title></path>", html_escape(s.name));
}

}  // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

//! Legend entries, wrapped into rows above the frame; returns the number of rows.
int draw_legend(fmt::memory_buffer& out, const std::vector<PlotSeries>& series, double width, bool draw) {
  double lx = kLeft;
  double ly = kTitle - 4;
  int rows = series.empty() ? 0 : 1;
  for (const auto& s : series) {
    const double w = 20 + 6.0 * static_cast<double>(s.name.size());
    if (lx + w > width && lx > kLeft) lx = kLeft, ly += 12, ++rows;
    if (draw) {
      fmt::format_to(std::back_inserter(out),
                     "<rect x='{:.1f}' y='{:.1f}' width='10' height='3' fill='{}'/><text x='{:.1f}' y='{:.1f}' "
                     "class='legend'>{}</text>",
                     lx, ly, s.color, lx + 13, ly + 4, html_escape(s.name));
    }
    lx += w;
  }
  return rows;
}

}  // namespace

std::string svg_line_plot(const PlotSpec& spec, const std::vector<PlotSeries>& series) {
  fmt::memory_buffer out;
  Frame f;
  f.top = kTitle + 12.0 * draw_legend(out, series, spec.width - kRight, false);
  f.w = spec.width - kLeft - kRight;
  f.h = spec.height - f.top - kBottom;
  for (const auto& s : series) {
    for (double v : s.x) f.x.add(v);
    for (double v : s.y) f.y.add(v);
  }
  f.x.finish();
  f.y.finish();
  if (spec.equal_axes) equalize(f);
  auto o = std::back_inserter(out);
  fmt::format_to(o, "<svg xmlns='http://www.w3.org/2000/svg' class='plot' width='{0}' height='{1}' viewBox='0 0 {0} {1}'>",
                 spec.width, spec.height);
  draw_axes(out, f, spec);
  draw_legend(out, series, spec.width - kRight, true);
  // Ranges come from the data, so every point is inside the frame: no clipping needed.
  for (const auto& s : series) draw_series(out, f, s);
  fmt::format_to(o, "</svg>");
  return fmt::to_string(out);
}

}  // namespace legik::cli
