// PLplot rendering of the plain figure description. Layout is computed in normalised device
// coordinates (0..1 of the page) from the character height, so the figure looks the same at any
// pixel size; PLplot then draws boxes, ticks, labels and legends in each panel's viewport.
#include "app/report/plot.hpp"

#include <plplot/plstream.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "registration/error.hpp"

namespace sram::app {
namespace {

// cmap0: background, axes, grid, then the palette (Tableau 10 and black).
constexpr int kBackground = 0, kAxes = 1, kGrid = 2, kMuted = 3, kFirstColour = 4;
constexpr std::array<std::array<int, 3>, color::count> kPalette{{{31, 119, 180},
                                                                 {255, 127, 14},
                                                                 {44, 160, 44},
                                                                 {214, 39, 40},
                                                                 {148, 103, 189},
                                                                 {140, 86, 75},
                                                                 {227, 119, 194},
                                                                 {127, 127, 127},
                                                                 {188, 189, 34},
                                                                 {23, 190, 207},
                                                                 {0, 0, 0}}};
constexpr double kDpi = 100.0;
constexpr double kCharFraction = 0.017;  // character height / sqrt(page area): readable, not big
constexpr double kDigitWidth = 0.75;     // width of a digit, in character heights (DejaVu Sans)
constexpr int kSeriesStyle[4] = {1, 3, 2, 1};  // PLplot line styles for line, dashed, dotted, points
const char* const kPointSymbol = "•";

struct Axis {
  double lo = 0, hi = 1;  // window limits (log10 of the data on a log axis)
  bool log = false;
  double step = 0.2;      // major tick interval in window units
  int precision = 1;      // decimals of the tick labels
  double label_chars = 3; // widest tick label, in character heights
};

struct PanelLayout {
  Axis x, y, y2;
  bool has_y2 = false;
  bool has_data = false;
  double vx0 = 0, vx1 = 1, vy0 = 0, vy1 = 1;  // viewport, normalised device coordinates
};

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }
double to_window(double v, bool log) { return log ? std::log10(v) : v; }

/// Finite data extent of the series along x or y (in window units), false if there is none.
bool extent(const std::vector<Series>& series, bool along_x, bool log_y, double& lo, double& hi) {
  bool any = false;
  for (const Series& s : series)
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !usable(s.y[i], log_y)) continue;
      const double v = along_x ? s.x[i] : to_window(s.y[i], log_y);
      lo = any ? std::min(lo, v) : v;
      hi = any ? std::max(hi, v) : v;
      any = true;
    }
  return any;
}

std::string format_tick(double v, int precision) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  std::string s = buf;
  if (s.find_first_not_of("-0.") == std::string::npos) s = std::string(buf + (buf[0] == '-'));
  return s;
}

std::string format_decade(int e) {
  if (e >= -4 && e <= 4) return format_tick(std::pow(10.0, e), std::max(0, -e));
  return "10#u" + std::to_string(e) + "#d";
}

/// Ticks for the window [lo, hi]: 1-2-5 steps (whole decades on a log axis) and label widths.
void choose_ticks(Axis& a) {
  if (a.log) {
    a.step = 1;
    a.label_chars = 1;
    for (double e = std::ceil(a.lo); e <= a.hi + 1e-9; e += 1)
      a.label_chars = std::max(a.label_chars, format_decade(int(e)).size() * kDigitWidth);
    return;
  }
  const double raw = (a.hi - a.lo) / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  a.step = (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
  a.precision = std::max(0, -int(std::floor(std::log10(a.step) + 1e-9)));
  a.label_chars = 1;
  const double first = std::ceil(a.lo / a.step - 1e-9) * a.step;
  for (int k = 0; k < 100 && first + k * a.step <= a.hi + 1e-9 * a.step; ++k)
    a.label_chars = std::max(a.label_chars, format_tick(first + k * a.step, a.precision).size() * kDigitWidth);
}

/// Fits an axis to the data, or uses the given limits (data units). Throws on unusable limits.
Axis make_axis(const std::string& path, const std::string& what, bool have, double lo, double hi,
               const std::optional<std::pair<double, double>>& lim, bool log, bool pad) {
  Axis a;
  a.log = log;
  if (lim) {
    if (!std::isfinite(lim->first) || !std::isfinite(lim->second) || lim->first >= lim->second ||
        (log && lim->first <= 0))
      throw InputError(located(path, 0, what + " limits are not an increasing finite range"));
    a.lo = to_window(lim->first, log);
    a.hi = to_window(lim->second, log);
  } else if (!have) {
    a.lo = log ? -1 : 0;
    a.hi = log ? 0 : 1;
  } else if (log) {  // whole decades around the data
    a.lo = std::floor(lo + 1e-9);
    a.hi = std::ceil(hi - 1e-9);
    if (a.hi <= a.lo) a.hi = a.lo + 1;
  } else {
    if (!std::isfinite(hi - lo)) throw InputError(located(path, 0, what + " values are too large to plot"));
    if (hi - lo <= 1e-12 * std::max(1.0, std::abs(lo))) {  // constant: a span around the value
      const double d = std::max(std::abs(lo) * 0.1, 1.0);
      lo -= d, hi += d;
    } else if (pad) {
      const double m = 0.04 * (hi - lo);
      lo -= m, hi += m;
    }
    a.lo = lo, a.hi = hi;
  }
  choose_ticks(a);
  return a;
}

void check_series(const std::string& path, const Panel& p, const std::vector<Series>& series) {
  for (const Series& s : series) {
    if (s.x.size() != s.y.size())
      throw InputError(located(path, 0, "panel '" + p.title + "', series '" + s.label + "': " +
                                            std::to_string(s.x.size()) + " x values but " +
                                            std::to_string(s.y.size()) + " y values"));
    if (s.color < -1 || s.color >= color::count || s.style < 0 || s.style > 3 || !(s.width > 0))
      throw InputError(located(path, 0, "panel '" + p.title + "', series '" + s.label +
                                            "': colour, style or width out of range"));
  }
}

/// Expands the shorter side so that one data unit has the same length on the page in x and y.
void equalise_aspect(PanelLayout& L, int width_px, int height_px) {
  const double w = (L.vx1 - L.vx0) * width_px, h = (L.vy1 - L.vy0) * height_px;
  const double sx = (L.x.hi - L.x.lo) / w, sy = (L.y.hi - L.y.lo) / h;
  Axis& a = sx > sy ? L.y : L.x;
  const double half = 0.5 * (sx > sy ? sx * h : sy * w), mid = 0.5 * (a.lo + a.hi);
  a.lo = mid - half, a.hi = mid + half;
  choose_ticks(a);
}

/// Legend entries in PLplot's parallel-array form.
struct Legend {
  std::vector<std::string> text;
  std::vector<PLINT> opt, colour, style, symbol_number;
  std::vector<PLFLT> width, symbol_scale;
  std::vector<const char*> symbols;
  double max_chars = 0;  // longest label, in character heights
  bool row = false;      // all entries in one row

  size_t size() const { return text.size(); }
  double w(double cxf) const {  // size as a fraction of the viewport (cxf, cyf: one character)
    const double entry = (5.0 + max_chars) * cxf;
    return row ? entry * size() + 0.5 * cxf : entry + 0.5 * cxf;
  }
  double h(double cyf) const { return ((row ? 1 : size()) * 2.0 + 0.6) * cyf; }
};

bool has_finite(const Series& s, bool log_y) {
  for (size_t i = 0; i < s.x.size(); ++i)
    if (std::isfinite(s.x[i]) && usable(s.y[i], log_y)) return true;
  return false;
}

/// cmap0 index of every series of the panel (left axis first), cycling the palette for auto ones.
std::vector<int> colours(const Panel& p) {
  std::vector<int> out;
  int next = 0;
  for (const auto* list : {&p.series, &p.series_y2})
    for (const Series& s : *list) out.push_back(kFirstColour + (s.color >= 0 ? s.color : next++ % (color::count - 1)));
  return out;
}

Legend make_legend(const Panel& p, double base_width, bool with_empty) {
  Legend lg;
  const std::vector<int> col = colours(p);
  size_t k = 0;
  for (const auto* list : {&p.series, &p.series_y2})
    for (const Series& s : *list) {
      const int c = col[k++];
      if (s.label.empty() || (!with_empty && !has_finite(s, list == &p.series && p.log_y))) continue;
      const bool points = s.style == 3;
      lg.text.push_back(s.label);
      lg.opt.push_back(points ? PL_LEGEND_SYMBOL : PL_LEGEND_LINE);
      lg.colour.push_back(c);
      lg.style.push_back(kSeriesStyle[s.style]);
      lg.width.push_back(base_width * s.width);
      lg.symbol_number.push_back(points ? 1 : 0);
      lg.symbol_scale.push_back(1.0);
      lg.symbols.push_back(kPointSymbol);
      // Proportional font: about 0.62 character heights per glyph; escapes (#d, #u) print nothing.
      double chars = 0;
      for (size_t i = 0; i < s.label.size(); ++i) {
        if (s.label[i] == '#' && i + 1 < s.label.size()) {
          ++i;
          continue;
        }
        chars += (static_cast<unsigned char>(s.label[i]) & 0xC0) == 0x80 ? 0 : 0.62;
      }
      lg.max_chars = std::max(lg.max_chars, chars);
    }
  return lg;
}

void draw_legend(plstream& pls, Legend& lg, PLINT position, double offset, double line_frac, double base_width) {
  std::vector<const char*> text;
  for (const auto& t : lg.text) text.push_back(t.c_str());
  std::vector<PLINT> text_colour(text.size(), kAxes);
  PLFLT lw = 0, lh = 0;
  pls.width(base_width * 0.6);
  pls.lsty(1);
  pls.legend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX | (lg.row ? PL_LEGEND_ROW_MAJOR : 0),
             position | PL_POSITION_INSIDE | PL_POSITION_VIEWPORT, offset, offset, line_frac, kBackground, kGrid, 1,
             lg.row ? 1 : PLINT(text.size()), lg.row ? PLINT(text.size()) : 1, PLINT(text.size()), lg.opt.data(),
             1.0, 1.0, 2.0, 0.0, text_colour.data(), text.data(), nullptr, nullptr, nullptr, nullptr,
             lg.colour.data(), lg.style.data(), lg.width.data(), lg.colour.data(), lg.symbol_scale.data(),
             lg.symbol_number.data(), lg.symbols.data());
}

/// Number of sampled points (series resampled along their lines) inside a box given as
/// fractions of the viewport; used to find a legend corner that hides no data.
int points_in_box(const std::vector<Series>& series, const Axis& x, const Axis& y, double bx0,
                  double bx1, double by0, double by1) {
  int count = 0;
  auto inside = [&](double u, double v) { return u >= bx0 && u <= bx1 && v >= by0 && v <= by1; };
  for (const Series& s : series) {
    const bool resample = s.style != 3 && s.x.size() < 20000;  // long series are dense anyway
    bool have_prev = false;
    double pu = 0, pv = 0;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !usable(s.y[i], y.log)) {
        have_prev = false;
        continue;
      }
      const double u = (s.x[i] - x.lo) / (x.hi - x.lo);
      const double v = (to_window(s.y[i], y.log) - y.lo) / (y.hi - y.lo);
      if (have_prev && resample) {
        const int n = std::min(1000, int(std::hypot(u - pu, v - pv) / 0.005) + 1);
        for (int k = 1; k < n; ++k) count += inside(pu + (u - pu) * k / n, pv + (v - pv) * k / n);
      }
      count += inside(u, v);
      have_prev = true, pu = u, pv = v;
    }
  }
  return count;
}

/// Picks the legend corner that hides the fewest data; if every corner hides some and the y
/// limits are free, grows the y range(s) so that a band at the top is empty.
PLINT place_legend(const Panel& p, PanelLayout& L, const Legend& lg, double lw, double lh, int width_px,
                   int height_px) {
  constexpr double m = 0.02;  // legend offset from the box, fraction of the viewport
  const PLINT corners[4] = {PL_POSITION_TOP | PL_POSITION_RIGHT, PL_POSITION_TOP | PL_POSITION_LEFT,
                            PL_POSITION_BOTTOM | PL_POSITION_RIGHT, PL_POSITION_BOTTOM | PL_POSITION_LEFT};
  auto score = [&](PLINT c) {
    const double bx0 = (c & PL_POSITION_LEFT) ? m : 1 - m - lw;
    const double by0 = (c & PL_POSITION_BOTTOM) ? m : 1 - m - lh;
    const double x0 = bx0 - m, x1 = bx0 + lw + m, y0 = by0 - m, y1 = by0 + lh + m;
    return points_in_box(p.series, L.x, L.y, x0, x1, y0, y1) + points_in_box(p.series_y2, L.x, L.y2, x0, x1, y0, y1);
  };
  const int n_corners = lg.row ? 2 : 4;  // a row goes at the top
  PLINT best_corner = corners[0];
  int best = score(corners[0]);
  for (int k = 1; k < n_corners && best > 0; ++k) {
    const int s = score(corners[k]);
    if (s < best) best = s, best_corner = corners[k];
  }
  if (best == 0 || p.ylim || (L.has_y2 && p.y2lim) || lh > 0.5) return best_corner;
  const double grow = 1.0 / (1.0 - lh - 3 * m);
  for (Axis* a : {&L.y, &L.y2}) {
    a->hi = a->lo + (a->hi - a->lo) * grow;
    choose_ticks(*a);
  }
  if (p.equal_aspect) equalise_aspect(L, width_px, height_px);
  return score(corners[0]) <= score(corners[1]) ? corners[0] : corners[1];
}

void draw_series(plstream& pls, const Series& s, int colour, bool log_y, double base_width) {
  std::vector<PLFLT> xs, ys;
  auto flush = [&] {
    // An isolated finite sample of a line is drawn as a dot, so that no data silently vanishes.
    if ((s.style == 3 || xs.size() == 1) && !xs.empty()) pls.string(PLINT(xs.size()), xs.data(), ys.data(), kPointSymbol);
    else if (xs.size() >= 2) pls.line(PLINT(xs.size()), xs.data(), ys.data());
    xs.clear(), ys.clear();
  };
  pls.col0(colour);
  pls.lsty(kSeriesStyle[s.style]);
  pls.width(base_width * s.width);
  for (size_t i = 0; i < s.x.size(); ++i) {
    if (!std::isfinite(s.x[i]) || !usable(s.y[i], log_y)) {
      flush();
      continue;
    }
    xs.push_back(s.x[i]);
    ys.push_back(to_window(s.y[i], log_y));
  }
  flush();
  pls.lsty(1);
}

struct LabelFormat {
  bool log = false;
  int precision = 1;
};

void tick_label(PLINT, PLFLT value, char* label, PLINT length, PLPointer data) {
  const auto* f = static_cast<const LabelFormat*>(data);
  const std::string s = f->log ? format_decade(int(std::lround(value))) : format_tick(value, f->precision);
  std::snprintf(label, size_t(length), "%s", s.c_str());
}

}  // namespace

void write_png(const Figure& fig, const std::string& path) {
  // Everything is checked and laid out before the file is touched.
  if (fig.width_px < 100 || fig.height_px < 100 || fig.width_px > 20000 || fig.height_px > 20000)
    throw InputError(located(path, 0, "figure size must be 100..20000 pixels per side"));
  if (fig.rows < 1 || fig.cols < 1) throw InputError(located(path, 0, "figure needs rows, cols >= 1"));
  const int n_panels = std::max<int>(1, int(fig.panels.size()));
  const int cols = fig.cols;
  const int rows = std::max(fig.rows, (n_panels + cols - 1) / cols);

  const double page_w_mm = fig.width_px / kDpi * 25.4, page_h_mm = fig.height_px / kDpi * 25.4;
  const double ch_mm = kCharFraction * std::sqrt(page_w_mm * page_h_mm);
  const double cx = ch_mm / page_w_mm, cy = ch_mm / page_h_mm;  // one character height in NDC
  const double base_width = 1.6 * std::sqrt(double(fig.width_px) * fig.height_px) / 1385.0;

  std::vector<PanelLayout> layout(fig.panels.size());
  for (size_t i = 0; i < fig.panels.size(); ++i) {
    const Panel& p = fig.panels[i];
    check_series(path, p, p.series);
    check_series(path, p, p.series_y2);
    PanelLayout& L = layout[i];
    double xlo = 0, xhi = 0, ylo = 0, yhi = 0, x2lo = 0, x2hi = 0, y2lo = 0, y2hi = 0;
    const bool have1 = extent(p.series, true, p.log_y, xlo, xhi) && extent(p.series, false, p.log_y, ylo, yhi);
    const bool have2 = extent(p.series_y2, true, false, x2lo, x2hi) && extent(p.series_y2, false, false, y2lo, y2hi);
    if (have2 && !have1) xlo = x2lo, xhi = x2hi;
    if (have2 && have1) xlo = std::min(xlo, x2lo), xhi = std::max(xhi, x2hi);
    L.has_data = have1 || have2;
    L.has_y2 = !p.series_y2.empty();
    const std::string name = "panel '" + p.title + "'";
    L.x = make_axis(path, name + " x", L.has_data, xlo, xhi, p.xlim, false, !p.xlim);
    L.y = make_axis(path, name + " y", have1, ylo, yhi, p.ylim, p.log_y, true);
    L.y2 = make_axis(path, name + " right y", have2, y2lo, y2hi, p.y2lim, false, true);
  }

  // Margins per column (left, right) and row (top, bottom), so that boxes line up in the grid.
  const double top_band = fig.title.empty() ? 0.0 : 2.6 * cy;
  std::vector<double> left(cols, 1.5 * cx), right(cols, 1.5 * cx), top(rows, 1.0 * cy), bottom(rows, 2.6 * cy);
  auto ylabel_disp = [](const PanelLayout& L) { return L.has_data ? L.y.label_chars + 1.0 : 0.5; };
  for (size_t i = 0; i < fig.panels.size(); ++i) {
    const Panel& p = fig.panels[i];
    const PanelLayout& L = layout[i];
    const int r = int(i) / cols, c = int(i) % cols;
    if (p.legend_only) continue;
    left[c] = std::max(left[c], (ylabel_disp(L) + (p.ylabel.empty() ? 0.8 : 2.4)) * cx);
    if (L.has_y2) right[c] = std::max(right[c], (L.y2.label_chars + 1.0 + (p.y2label.empty() ? 0.8 : 2.4)) * cx);
    top[r] = std::max(top[r], (p.title.empty() ? 1.0 : 2.4) * cy);
    bottom[r] = std::max(bottom[r], (p.xlabel.empty() ? 2.6 : 4.4) * cy);
  }
  const double cell_w = 1.0 / cols, cell_h = (1.0 - top_band) / rows;
  std::vector<Legend> legends(fig.panels.size());
  std::vector<PLINT> legend_corner(fig.panels.size(), PL_POSITION_TOP | PL_POSITION_RIGHT);
  for (size_t i = 0; i < fig.panels.size(); ++i) {
    const Panel& p = fig.panels[i];
    const int r = int(i) / cols, c = int(i) % cols;
    PanelLayout& L = layout[i];
    L.vx0 = c * cell_w + left[c];
    L.vx1 = (c + 1) * cell_w - right[c];
    L.vy1 = 1.0 - top_band - r * cell_h - top[r];
    L.vy0 = 1.0 - top_band - (r + 1) * cell_h + bottom[r];
    if (L.vx1 - L.vx0 < 0.02 || L.vy1 - L.vy0 < 0.02)
      throw InputError(located(path, 0, "figure too small for " + std::to_string(rows) + "x" +
                                            std::to_string(cols) + " panels"));
    if (p.legend_only) {
      legends[i] = make_legend(p, base_width, true);
      continue;
    }
    if (p.equal_aspect && L.has_data) equalise_aspect(L, fig.width_px, fig.height_px);
    if (!p.legend || !L.has_data) continue;
    Legend& lg = legends[i];
    lg = make_legend(p, base_width, false);
    if (lg.size() == 0) continue;
    const double cxf = cx / (L.vx1 - L.vx0), cyf = cy / (L.vy1 - L.vy0);
    const double aspect = (L.vx1 - L.vx0) * fig.width_px / ((L.vy1 - L.vy0) * fig.height_px);
    lg.row = true;  // measured as a row first
    lg.row = lg.size() > 1 && aspect > 1.8 && lg.w(cxf) < 0.9;
    legend_corner[i] = place_legend(p, L, lg, lg.w(cxf), lg.h(cyf), fig.width_px, fig.height_px);
  }

  {  // Fail with a clear message now rather than inside the driver, which would exit the process.
    std::ofstream probe(path, std::ios::binary | std::ios::trunc);
    if (!probe) throw InputError(located(path, 0, "cannot write the figure file"));
  }

  {
    plstream pls;  // a private stream: no settings leak into other figures
    pls.sdev("pngcairo");
    pls.sfnam(path.c_str());
    pls.spage(kDpi, kDpi, fig.width_px, fig.height_px, 0, 0);
    std::vector<PLINT> r{255, 0, 225, 110}, g{255, 0, 225, 110}, b{255, 0, 225, 110};
    for (const auto& c : kPalette) r.push_back(c[0]), g.push_back(c[1]), b.push_back(c[2]);
    pls.scmap0(r.data(), g.data(), b.data(), PLINT(r.size()));
    pls.spause(false);
    pls.init();
    pls.adv(0);
    pls.schr(ch_mm, 1.0);
    pls.smaj(0.6 * ch_mm, 1.0);
    pls.smin(0.3 * ch_mm, 1.0);

    if (!fig.title.empty()) {
      pls.vpor(0, 1, 1 - top_band, 1);
      pls.wind(0, 1, 0, 1);
      pls.col0(kAxes);
      pls.schr(0, 1.15);
      pls.ptex(0.5, 0.45, 1, 0, 0.5, fig.title.c_str());
      pls.schr(0, 1.0);
    }

    for (size_t i = 0; i < fig.panels.size(); ++i) {
      const Panel& p = fig.panels[i];
      const PanelLayout& L = layout[i];
      pls.vpor(L.vx0, L.vx1, L.vy0, L.vy1);
      const double cxf = cx / (L.vx1 - L.vx0);
      if (p.legend_only) {
        if (legends[i].size() > 0) draw_legend(pls, legends[i], 0, 0.0, 4.0 * cxf, base_width);
        continue;
      }
      pls.width(base_width * 0.8);
      pls.col0(kAxes);
      if (!L.has_data) {
        pls.wind(0, 1, 0, 1);
        pls.box("bc", 0, 0, "bc", 0, 0);
        pls.col0(kMuted);
        pls.ptex(0.5, 0.5, 1, 0, 0.5, "no data");
      } else {
        LabelFormat fx{false, L.x.precision}, fy{L.y.log, L.y.precision}, fy2{false, L.y2.precision};
        pls.wind(L.x.lo, L.x.hi, L.y.lo, L.y.hi);
        pls.col0(kGrid);
        pls.box("g", L.x.step, 0, L.y.log ? "gl" : "g", L.y.step, 0);
        pls.col0(kAxes);
        pls.slabelfunc(tick_label, &fx);
        pls.box("bcnsto", L.x.step, 0, "", 0, 0);
        pls.slabelfunc(tick_label, &fy);
        pls.box("", 0, 0, (std::string(L.has_y2 ? "b" : "bc") + (L.y.log ? "l" : "") + "nstvo").c_str(), L.y.step, 0);
        const std::vector<int> col = colours(p);
        for (size_t k = 0; k < p.series.size(); ++k) draw_series(pls, p.series[k], col[k], L.y.log, base_width);
        if (L.has_y2) {
          pls.wind(L.x.lo, L.x.hi, L.y2.lo, L.y2.hi);
          pls.col0(kAxes);
          pls.width(base_width * 0.8);
          pls.slabelfunc(tick_label, &fy2);
          pls.box("", 0, 0, "cmstvo", L.y2.step, 0);
          for (size_t k = 0; k < p.series_y2.size(); ++k)
            draw_series(pls, p.series_y2[k], col[p.series.size() + k], false, base_width);
        }
        pls.slabelfunc(nullptr, nullptr);
        if (legends[i].size() > 0) draw_legend(pls, legends[i], legend_corner[i], 0.02, 3.5 * cxf, base_width);
      }
      pls.col0(kAxes);
      if (!p.title.empty()) pls.mtex("t", 0.9, 0.5, 0.5, p.title.c_str());
      if (!p.xlabel.empty()) pls.mtex("b", 3.0, 0.5, 0.5, p.xlabel.c_str());
      if (!p.ylabel.empty()) pls.mtex("l", ylabel_disp(L) + 0.5, 0.5, 0.5, p.ylabel.c_str());
      if (L.has_y2 && !p.y2label.empty()) pls.mtex("r", L.y2.label_chars + 2.4, 0.5, 0.5, p.y2label.c_str());
    }
  }  // the stream ends here and the driver writes the file

  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  if (!in.read(sig, 8) || sig[1] != 'P' || sig[2] != 'N' || sig[3] != 'G')
    throw InputError(located(path, 0, "the plot driver did not write a PNG"));
}

}  // namespace sram::app
