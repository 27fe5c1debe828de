#pragma once

// Minimal inline-SVG line plots for the HTML report: no scripts, no external resources.

#include <string>
#include <vector>

namespace legik::cli {

struct PlotSeries {
  std::string name;
  std::string color;       //!< CSS colour
  std::vector<double> x;   //!< same length as y; a NaN in x or y breaks the line
  std::vector<double> y;
};

struct PlotSpec {
  std::string title;
  std::string x_label;
  std::string y_label;
  bool equal_axes = false;  //!< same scale on x and y (trajectories on a plane)
  int width = 560;
  int height = 300;
};

//! One <svg> element: axes with ticks, one <path class="series"> per series, a legend.
//! Series are thinned to at most 4000 points each (every k-th sample), so files stay small.
[[nodiscard]] std::string svg_line_plot(const PlotSpec& spec, const std::vector<PlotSeries>& series);

//! Escapes &, <, >, " for HTML text and attributes.
[[nodiscard]] std::string html_escape(const std::string& text);

}  // namespace legik::cli
