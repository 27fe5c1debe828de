#include "tools/report_html.hpp"

#include <array>
#include <cmath>
#include <iterator>

#include <fmt/format.h>

#include "tools/svg_plot.hpp"

namespace legik::cli {
namespace {

constexpr std::array<const char*, 6> kColors{"#1f5fbf", "#d9480f", "#2b8a3e", "#7048e8", "#c2255c", "#5c940d"};

constexpr const char* kStyle = R"(body{font:14px/1.4 sans-serif;margin:24px;color:#222;max-width:1200px}
h1{font-size:20px}h2{font-size:16px;margin-top:28px;border-bottom:1px solid #ccc}
table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
th:first-child,td:first-child{text-align:left}.plots{display:flex;flex-wrap:wrap;gap:12px}
svg.plot{background:#fff;border:1px solid #ddd}.frame{fill:none;stroke:#888}.grid{stroke:#eee}
.series{fill:none;stroke-width:1.2}.tick{font-size:10px;fill:#555}.label{font-size:11px;fill:#333}
.title{font-size:12px;font-weight:bold}.legend{font-size:10px})";

std::vector<double> frame_axis(const SolvedTrial& run) {
  std::vector<double> x(run.frames.size());
  for (std::size_t f = 0; f < x.size(); ++f) x[f] = static_cast<double>(f);
  return x;
}

//! The horizontal axis (0 = x, 1 = y) the measured points move along most: "forward".
int forward_axis(const SolvedTrial& run) {
  std::array<double, 2> lo{INFINITY, INFINITY}, hi{-INFINITY, -INFINITY};
  for (const auto& frame : run.frames) {
    for (const auto& leg : frame.legs) {
      for (std::size_t p = 0; p < leg.point_count; ++p) {
        for (int a = 0; a < 2; ++a) {
          if (!std::isfinite(leg.measured[p][a])) continue;
          lo[a] = std::min(lo[a], leg.measured[p][a]);
          hi[a] = std::max(hi[a], leg.measured[p][a]);
        }
      }
    }
  }
  return hi[1] - lo[1] > hi[0] - lo[0] ? 1 : 0;
}

std::string error_plots(const SolvedTrial& run, std::size_t leg, std::size_t p) {
  const auto x = frame_axis(run);
  std::array<PlotSeries, 4> s{PlotSeries{"|delta|", kColors[0], x, {}}, PlotSeries{"|dx|", kColors[1], x, {}},
                              PlotSeries{"|dy|", kColors[2], x, {}}, PlotSeries{"|dz|", kColors[3], x, {}}};
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    const LegResult& r = run.frames[f].legs[leg];
    const bool ok = r.status != SolveStatus::InvalidInput && p < r.point_count && f >= run.first_evaluated_frame;
    const Vec3 d = ok ? Vec3(r.estimated[p] - r.measured[p]) : Vec3::Constant(NAN);
    s[0].y.push_back(100 * d.norm());
    for (int a = 0; a < 3; ++a) s[1 + a].y.push_back(100 * std::abs(d[a]));
  }
  const std::string name = std::string(kLegNames[leg]) + "." + run.layouts[leg].point_names[p];
  const std::string marker = run.layouts[leg].point_markers[p];
  PlotSpec magnitude{"Error of " + name + " (" + marker + "): magnitude", "frame", "cm", false, 560, 260};
  PlotSpec parts{"Error of " + name + " (" + marker + "): |x|, |y|, |z| components", "frame", "cm", false, 560, 260};
  return svg_line_plot(magnitude, {s[0]}) + svg_line_plot(parts, {s[1], s[2], s[3]});
}

std::string segment_plot(const SolvedTrial& run, std::size_t leg) {
  const auto x = frame_axis(run);
  const LegLayout& layout = run.layouts[leg];
  std::vector<PlotSeries> series;
  for (std::size_t j = 0; j + 1 < layout.joint_names.size(); ++j) {
    PlotSeries s{layout.joint_names[j] + "-" + layout.joint_names[j + 1], kColors[j % kColors.size()], x, {}};
    for (const auto& frame : run.frames) {
      const LegResult& r = frame.legs[leg];
      const bool ok = r.status != SolveStatus::InvalidInput && j + 1 < r.joint_count;
      s.y.push_back(ok ? 100 * (r.joints[j + 1] - r.joints[j]).norm() : NAN);
    }
    series.push_back(std::move(s));
  }
  return svg_line_plot({std::string("Segment lengths, ") + kLegNames[leg] + " leg", "frame", "cm", false, 560, 260},
                       series);
}

//! Measured vs solved trajectory of every compared point of one leg on one plane, relative to
//! the leg's solved root (the origin marker): over-ground walks then stay in view.
std::string plane_plot(const SolvedTrial& run, std::size_t leg, const char* plane, int ax, int ay,
                       const std::array<std::string, 3>& axis_names) {
  std::vector<PlotSeries> series;
  const LegLayout& layout = run.layouts[leg];
  const auto add = [](PlotSeries& s, const Vec3& v, int a, int b) {
    s.x.push_back(100 * v[a]);
    s.y.push_back(100 * v[b]);
  };
  for (std::size_t p = 0; p < layout.point_names.size(); ++p) {
    PlotSeries measured{layout.point_markers[p] + " measured", kColors[(2 * p) % kColors.size()], {}, {}};
    PlotSeries solved{layout.point_names[p] + " solved", kColors[(2 * p + 1) % kColors.size()], {}, {}};
    for (const auto& frame : run.frames) {
      const LegResult& r = frame.legs[leg];
      const bool ok = r.status != SolveStatus::InvalidInput && p < r.point_count && r.joint_count > 0;
      const Vec3 root = ok ? r.joints[0] : Vec3::Constant(NAN);
      add(measured, ok ? Vec3(r.measured[p] - root) : root, ax, ay);
      add(solved, ok ? Vec3(r.estimated[p] - root) : root, ax, ay);
    }
    series.push_back(std::move(measured));
    series.push_back(std::move(solved));
  }
  const std::string title = std::string(plane) + " plane, " + kLegNames[leg] + " leg, relative to " +
                            (layout.joint_names.empty() ? std::string("root") : layout.joint_names[0]);
  return svg_line_plot({title, axis_names[static_cast<std::size_t>(ax)] + " (cm)",
                        axis_names[static_cast<std::size_t>(ay)] + " (cm)", true, 380, 360},
                       series);
}

void summary_table(fmt::memory_buffer& out, const SolvedTrial& run) {
  auto o = std::back_inserter(out);
  fmt::format_to(o, "<table><tr><th>joint</th><th>marker</th><th>mean cm</th><th>median cm</th><th>p95 cm</th>"
                    "<th>max cm</th><th>rmse cm</th><th>std cm</th></tr>");
  for (const auto& p : run.metrics.points) {
    const auto& m = p.magnitude;
    fmt::format_to(o, "<tr><td>{}</td><td>{}</td><td>{:.2f}</td><td>{:.2f}</td><td>{:.2f}</td><td>{:.2f}</td>"
                      "<td>{:.2f}</td><td>{:.2f}</td></tr>",
                   html_escape(p.name), html_escape(p.marker), 100 * m.mean, 100 * m.median, 100 * m.p95,
                   100 * m.max, 100 * m.rmse, 100 * m.std);
  }
  fmt::format_to(o, "</table>");
}

}  // namespace

std::string report_html(const SolvedTrial& run) {
  fmt::memory_buffer out;
  auto o = std::back_inserter(out);
  fmt::format_to(o, "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>legik report: {}</title>"
                    "<style>{}</style></head><body>",
                 html_escape(run.source), kStyle);
  fmt::format_to(o, "<h1>legik solve: {}</h1><p>model <b>{}</b>, variant <b>{}</b>, algorithm <b>{}</b>, marker set "
                    "<b>{}</b>; {} frames at {:g} Hz, frames 0&ndash;{} calibrate (not evaluated), {} evaluated.</p>",
                 html_escape(run.source), html_escape(run.model), html_escape(run.variant), html_escape(run.algorithm),
                 html_escape(run.markerset), run.frame_count, run.rate,
                 run.first_evaluated_frame == 0 ? 0 : run.first_evaluated_frame - 1, run.metrics.frames_evaluated);
  summary_table(out, run);
  fmt::format_to(o, "<h2>Error per frame</h2>");
  for (std::size_t leg = 0; leg < 2; ++leg) {
    for (std::size_t p = 0; p < run.layouts[leg].point_names.size(); ++p) {
      fmt::format_to(o, "<div class='plots'>{}</div>", error_plots(run, leg, p));
    }
  }
  fmt::format_to(o, "<h2>Segment lengths per frame</h2><div class='plots'>{}{}</div>", segment_plot(run, 0),
                 segment_plot(run, 1));
  const int fwd = forward_axis(run);
  const int lat = 1 - fwd;
  std::array<std::string, 3> axes{"x", "y", "z (up)"};
  axes[static_cast<std::size_t>(fwd)] += " (forward)";
  fmt::format_to(o, "<h2>Measured vs solved trajectories</h2>");
  for (std::size_t leg = 0; leg < 2; ++leg) {
    fmt::format_to(o, "<div class='plots'>{}{}{}</div>", plane_plot(run, leg, "Sagittal", fwd, 2, axes),
                   plane_plot(run, leg, "Coronal", lat, 2, axes), plane_plot(run, leg, "Transverse", fwd, lat, axes));
  }
  fmt::format_to(o, "</body></html>\n");
  return fmt::to_string(out);
}

}  // namespace legik::cli
