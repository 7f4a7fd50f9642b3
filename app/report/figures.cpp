// The paper's Fig. 6 and Fig. 7 as plot descriptions (app/plot.hpp); this file only decides what
// goes in which panel, in which colour and style.
#include "app/report/figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "app/report/plot.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Series make_series(const std::string& label, int colour, int style, double width) {
  Series s;
  s.label = label;
  s.color = colour;
  s.style = style;
  s.width = width;
  return s;
}

void append(Series& s, const std::vector<Vec2>& pts) {
  if (!s.x.empty()) s.x.push_back(kNaN), s.y.push_back(kNaN);  // break between polylines
  for (const Vec2& p : pts) s.x.push_back(p.x()), s.y.push_back(p.y());
}

/// Loops as one series, each closed.
void append_loops(Series& s, const std::vector<std::vector<Vec2>>& loops) {
  for (const auto& loop : loops) {
    append(s, loop);
    if (loop.size() > 2 && loop.front() != loop.back()) s.x.push_back(loop.front().x()), s.y.push_back(loop.front().y());
  }
}

std::vector<Vec2> circle(const Vec2& c, double r) {
  std::vector<Vec2> pts;
  for (int k = 0; k <= 96; ++k) pts.push_back(c + r * Vec2(std::cos(k * M_PI / 48), std::sin(k * M_PI / 48)));
  return pts;
}

Series line(const std::vector<double>& t, const std::vector<double>& y, const std::string& label, int colour,
            int style = 0, double width = 1.0) {
  Series s = make_series(label, colour, style, width);
  s.x = t;
  s.y = y;
  return s;
}

void check_length(const std::string& path, const std::string& name, size_t n, size_t expected,
                  const std::string& time_name) {
  if (n != 0 && n != expected)
    throw InputError(located(path, 0, "fig7: " + name + " has " + std::to_string(n) + " samples but " +
                                          time_name + " has " + std::to_string(expected)));
}

}  // namespace

std::vector<Vec2> polyline(const Loop& loop, double max_chord_error_mm) {
  if (!(max_chord_error_mm > 0) || !std::isfinite(max_chord_error_mm))
    throw std::invalid_argument("polyline: max_chord_error_mm must be positive");
  std::vector<Vec2> pts;
  for (const Primitive& p : loop) {
    int n = 1;
    if (p.kind == Primitive::Kind::Arc && p.radius > max_chord_error_mm) {
      // Chord of angle a has sagitta r (1 - cos(a/2)); keep it within the error.
      const double a = 2.0 * std::acos(1.0 - max_chord_error_mm / p.radius);
      n = int(std::clamp(std::ceil(std::abs(p.sweep_rad) / a), 1.0, 100000.0));
    }
    for (int k = 0; k < n; ++k) pts.push_back(point_at(p, double(k) / n));
  }
  if (!loop.empty()) pts.push_back(point_at(loop.back(), 1.0));
  return pts;
}

void write_fig6(const std::vector<Snapshot>& snapshots, const std::vector<std::vector<Vec2>>& nominal_outline,
                const std::string& path) {
  // Common limits for all panels, so that the snapshots compare directly.
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto grow = [&](const std::vector<Vec2>& pts) {
    for (const Vec2& p : pts)
      if (p.allFinite()) x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x()), y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  };
  for (const auto& l : nominal_outline) grow(l);
  for (const Snapshot& s : snapshots) {
    for (const auto& l : s.true_outline) grow(l);
    for (const auto& l : s.estimated_outline) grow(l);
    grow(s.nominal_path), grow(s.corrected_path), grow(s.tool_trace);
    if (s.tool_radius_mm > 0 && s.tool_centre.allFinite()) grow(circle(s.tool_centre, s.tool_radius_mm));
  }

  // Panels a, b.. and a legend cell, three per row; the height follows the part's aspect ratio so
  // that equal-aspect panels are not mostly white.
  Figure fig;
  fig.cols = 3;
  fig.rows = int(snapshots.size() + 2 + 2) / 3;
  std::optional<std::pair<double, double>> xlim, ylim;
  double aspect = 1.0;
  if (x1 > x0 && y1 > y0) {
    const double m = 0.05 * std::max(x1 - x0, y1 - y0);
    xlim = std::make_pair(x0 - m, x1 + m);
    ylim = std::make_pair(y0 - m, y1 + m);
    aspect = std::clamp((y1 - y0 + 2 * m) / (x1 - x0 + 2 * m), 0.3, 3.0);
  }
  fig.width_px = 1800;
  const double box_w = fig.width_px / 3.0 - 120;  // cell minus the axis label margins, pixels
  fig.height_px = int(std::clamp(fig.rows * (box_w * aspect + 110), 600.0, 2400.0));

  auto panel = [&](const std::string& title) {
    Panel p;
    p.title = title;
    p.xlabel = "x (mm)";
    p.ylabel = "y (mm)";
    p.equal_aspect = true;
    p.xlim = xlim;
    p.ylim = ylim;
    p.legend = false;  // one legend cell for all panels
    return p;
  };
  const Series truth_style = make_series("true part", color::black, 0, 1.5);
  const Series est_style = make_series("estimate", color::blue, 1, 1.5);
  const Series nominal_style = make_series("original path", color::gray, 2, 1.2);
  const Series corrected_style = make_series("corrected path", color::orange, 0, 1.5);
  const Series trace_style = make_series("tool centre trace", color::green, 0, 1.0);
  const Series tool_style = make_series("tool", color::red, 0, 1.5);

  Panel a = panel("a) part and nominal path");
  Series part = truth_style;
  append_loops(part, nominal_outline);
  a.series.push_back(part);
  if (!snapshots.empty()) {
    Series np = nominal_style;
    append(np, snapshots.front().nominal_path);
    a.series.push_back(np);
  }
  fig.panels.push_back(a);

  for (size_t i = 0; i < snapshots.size(); ++i) {
    const Snapshot& s = snapshots[i];
    char buf[64];
    std::snprintf(buf, sizeof buf, "%c) t = %.1f s", char('b' + std::min<size_t>(i, 24)), s.t_s);
    Panel p = panel(s.label.empty() ? std::string(buf) : s.label);
    Series truth = truth_style, est = est_style, nom = nominal_style, cor = corrected_style, trace = trace_style,
           tool = tool_style, centre = make_series("", color::red, 3, 1.0);
    append_loops(truth, s.true_outline);
    append_loops(est, s.estimated_outline);
    append(nom, s.nominal_path);
    append(cor, s.corrected_path);
    append(trace, s.tool_trace);
    if (s.tool_radius_mm > 0 && s.tool_centre.allFinite()) {
      append(tool, circle(s.tool_centre, s.tool_radius_mm));
      centre.x = {s.tool_centre.x()}, centre.y = {s.tool_centre.y()};
    }
    p.series = {nom, trace, cor, est, truth, tool, centre};  // later ones on top
    fig.panels.push_back(p);
  }
  Panel key;
  key.legend_only = true;
  key.series = {truth_style, est_style, nominal_style, corrected_style, trace_style, tool_style};
  fig.panels.push_back(key);
  write_png(fig, path);
}

void write_fig7(const Fig7Data& d, const std::string& path) {
  const size_t n = d.t_s.size(), m = d.t_path_s.size();
  check_length(path, "sigma_a_mm", d.sigma_a_mm.size(), n, "t_s");
  check_length(path, "gamma_a", d.gamma_a.size(), n, "t_s");
  for (int k = 0; k < 4; ++k) check_length(path, "rho_error[" + std::to_string(k) + "]", d.rho_error[k].size(), n, "t_s");
  check_length(path, "path_error_nominal_mm", d.path_error_nominal_mm.size(), m, "t_path_s");
  check_length(path, "path_error_sram_mm", d.path_error_sram_mm.size(), m, "t_path_s");

  // Shared time axis over both sample sets.
  double t0 = std::numeric_limits<double>::infinity(), t1 = -t0;
  for (const auto* v : {&d.t_s, &d.t_path_s})
    for (double t : *v)
      if (std::isfinite(t)) t0 = std::min(t0, t), t1 = std::max(t1, t);
  std::optional<std::pair<double, double>> tlim;
  if (t1 > t0) tlim = std::make_pair(t0, t1);

  Figure fig;
  fig.rows = 3;
  fig.cols = 1;
  Panel top;
  top.title = "admittance variance estimate and adaptation";
  top.ylabel = "σ#da#u (mm)";
  top.y2label = "γ#da#u";
  top.log_y = true;
  top.xlim = tlim;
  if (!d.sigma_a_mm.empty()) top.series.push_back(line(d.t_s, d.sigma_a_mm, "σ#da#u (mm, left)", color::blue, 0, 1.5));
  if (!d.gamma_a.empty()) top.series_y2.push_back(line(d.t_s, d.gamma_a, "γ#da#u (right)", color::red, 1, 1.5));

  Panel mid;
  mid.title = "state error (estimate - truth)";
  mid.ylabel = "error (mm, deg)";
  mid.xlim = tlim;
  const char* names[4] = {"δx (mm)", "δy (mm)", "δθ (deg)", "δr (mm)"};
  const int colours[4] = {color::blue, color::orange, color::green, color::purple};
  for (int k = 0; k < 4; ++k)
    if (!d.rho_error[k].empty()) mid.series.push_back(line(d.t_s, d.rho_error[k], names[k], colours[k], 0, 1.5));

  Panel bottom;
  bottom.title = "projected path error";
  bottom.xlabel = "t (s)";
  bottom.ylabel = "path error (mm)";
  bottom.xlim = tlim;
  if (!d.path_error_nominal_mm.empty())
    bottom.series.push_back(line(d.t_path_s, d.path_error_nominal_mm, "without SRAM", color::gray, 0, 1.5));
  if (!d.path_error_sram_mm.empty())
    bottom.series.push_back(line(d.t_path_s, d.path_error_sram_mm, "with SRAM", color::blue, 0, 1.5));

  fig.panels = {top, mid, bottom};
  write_png(fig, path);
}

}  // namespace sram::app
