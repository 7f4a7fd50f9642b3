// A small plotting layer on PLplot: a figure is described as plain data (panels of line series)
// and rendered to a PNG in one call. PLplot draws the axes, ticks, labels and legends; this layer
// only chooses ranges, layout, colours and where the legend goes.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sram::app {

/// Indices into the plot palette (Series::color). White background, black axes.
namespace color {
constexpr int blue = 0, orange = 1, green = 2, red = 3, purple = 4, brown = 5, pink = 6, gray = 7,
              olive = 8, cyan = 9, black = 10;
constexpr int count = 11;
}  // namespace color

/// One curve. Non-finite x or y values are skipped and break the line, so several polylines can
/// share one series (separated by a NaN). x and y must have the same length.
struct Series {
  std::vector<double> x, y;
  std::string label;    // legend text; "" = not in the legend
  int color = -1;       // sram::app::color index; -1 = next palette colour in the panel
  int style = 0;        // 0 line, 1 dashed, 2 dotted, 3 points
  double width = 1.0;   // relative line width (1 = the figure's normal line)
};

/// One set of axes. Ranges not given are fitted to the finite data (constant data gets a span
/// around the value). With log_y, non-positive y are skipped.
struct Panel {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  bool equal_aspect = false;                            // 1 mm in x = 1 mm in y on the page
  bool log_y = false;
  std::optional<std::pair<double, double>> ylim, xlim;
  bool legend = true;          // inside, in the emptiest corner (a single row in wide panels);
                               // with free y limits, head room is added if no corner is empty
  bool legend_only = false;    // no axes: the cell shows just the legend of `series`, centred

  // Optional right-hand axis sharing x (drawn only when series_y2 is not empty).
  std::string y2label;
  std::vector<Series> series_y2;
  std::optional<std::pair<double, double>> y2lim;
};

/// Panels fill a rows x cols grid row by row (rows grow if there are more panels than cells).
struct Figure {
  int width_px = 1600, height_px = 1200;
  int rows = 1, cols = 1;
  std::vector<Panel> panels;
  std::string title;
};

/// Renders the figure with PLplot's pngcairo device (one private plot stream per call).
/// Throws InputError naming `path` if it cannot be written or the description is inconsistent.
void write_png(const Figure& figure, const std::string& path);

}  // namespace sram::app
