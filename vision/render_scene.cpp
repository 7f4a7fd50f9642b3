#include "vision/render_scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "registration/error.hpp"
#include "vision/render.hpp"
#include "vision/scanline_coverage.hpp"

namespace sram {
namespace {

using Intervals = std::vector<std::vector<double>>;  // per scanline: sorted [x0, x1) pairs


// Each convex polygon's own [min, max] crossing on each scanline (pairs may overlap).
Intervals scan_convex(const std::vector<std::vector<cv::Point2d>>& polys, int rows, int S) {
  const int lines = rows * S;
  Intervals xs(lines);
  auto line_y = [S](int l) { return (l + 0.5) / S - 0.5; };
  for (const auto& poly : polys) {
    double ylo = 1e300, yhi = -1e300;
    for (const auto& p : poly) ylo = std::min(ylo, p.y), yhi = std::max(yhi, p.y);
    const int l0 = std::max(0, static_cast<int>(std::ceil((ylo + 0.5) * S - 0.5)));
    for (int l = l0; l < lines && line_y(l) < yhi; ++l) {
      const double y = line_y(l);
      double x0 = 1e300, x1 = -1e300;
      for (size_t i = 0; i < poly.size(); ++i) {
        const cv::Point2d a = poly[i], b = poly[(i + 1) % poly.size()];
        if (a.y == b.y || y < std::min(a.y, b.y) || y >= std::max(a.y, b.y)) continue;
        const double x = a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y);
        x0 = std::min(x0, x), x1 = std::max(x1, x);
      }
      if (x1 > x0) xs[l].push_back(x0), xs[l].push_back(x1);
    }
  }
  return xs;
}

// Union of interval sets, scanline by scanline.
void unite(Intervals& into, const Intervals& add) {
  for (size_t l = 0; l < into.size(); ++l) {
    if (add[l].empty()) continue;
    std::vector<std::pair<double, double>> iv;
    for (size_t k = 0; k + 1 < into[l].size(); k += 2) iv.emplace_back(into[l][k], into[l][k + 1]);
    for (size_t k = 0; k + 1 < add[l].size(); k += 2) iv.emplace_back(add[l][k], add[l][k + 1]);
    std::sort(iv.begin(), iv.end());
    std::vector<double> out;
    for (const auto& [a, b] : iv) {
      if (!out.empty() && a <= out.back()) out.back() = std::max(out.back(), b);
      else out.push_back(a), out.push_back(b);
    }
    into[l] = std::move(out);
  }
}

// A zero-mean, unit-variance random function along a closed curve of length L (Gaussian
// correlation of length `corr`), sampled at `n` equally spaced points.
std::vector<double> smooth_noise(int n, double L, double corr, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  std::vector<double> w(n), out(n, 0.0);
  for (auto& v : w) v = g(rng);
  const double h = L / n, s = std::max(corr / h, 0.5);
  const int R = static_cast<int>(std::ceil(3 * s));
  std::vector<double> k(2 * R + 1);
  double kk = 0;
  for (int j = -R; j <= R; ++j) k[j + R] = std::exp(-0.5 * j * j / (s * s)), kk += k[j + R] * k[j + R];
  for (int i = 0; i < n; ++i) {
    double a = 0;
    for (int j = -R; j <= R; ++j) a += k[j + R] * w[((i + j) % n + n) % n];
    out[i] = a / std::sqrt(kk);
  }
  return out;
}

struct Outline {
  std::vector<Eigen::Vector2d> top, foot;  // part frame, mm, same sampling
};

// The loop sampled every `step` mm, its top edge moved by the rough cut, its foot also by burrs.
Outline rough_loop(const Loop& loop, double step, const SceneOptions& o, std::mt19937& rng) {
  const std::vector<Eigen::Vector2d> p = densify(loop, step);
  const int n = static_cast<int>(p.size());
  std::vector<double> s(n, 0.0);
  for (int i = 1; i < n; ++i) s[i] = s[i - 1] + (p[i] - p[i - 1]).norm();
  const double L = s[n - 1] + (p[0] - p[n - 1]).norm();
  const std::vector<double> rough = smooth_noise(n, L, o.roughness_length_mm, rng);
  std::vector<double> burr(n, 0.0);
  std::uniform_real_distribution<double> u01(0, 1);
  for (int b = 0; b < o.burrs; ++b) {
    const double at = L * u01(rng), width = 0.3 + 1.2 * u01(rng), h = o.burr_height_mm * (0.3 + 0.7 * u01(rng));
    for (int i = 0; i < n; ++i) {
      const double d = std::remainder(s[i] - at, L) / width;
      if (std::abs(d) < 4) burr[i] += h * std::exp(-d * d);
    }
  }
  Outline out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d t = (p[(i + 1) % n] - p[(i + n - 1) % n]).normalized();
    const Eigen::Vector2d away(t.y(), -t.x());  // right of travel: away from the material
    out.top.push_back(p[i] + away * (o.edge_roughness_mm * rough[i]));
    out.foot.push_back(p[i] + away * (o.edge_roughness_mm * rough[i] + burr[i]));
  }
  return out;
}

std::vector<cv::Point2d> to_image(const std::vector<Eigen::Vector2d>& part_pts, const Eigen::Vector3d& pose,
                                  const CameraModel& cam, double z) {
  const Eigen::Rotation2Dd R(pose.z() * M_PI / 180.0);
  std::vector<Eigen::Vector2d> t(part_pts.size());
  for (size_t i = 0; i < t.size(); ++i) t[i] = R * part_pts[i] + pose.head<2>();
  return project(cam, t, z);
}

// Smooth random field of unit amplitude: a coarse grid of uniform noise upsampled bicubically.
cv::Mat smooth_field(cv::Size size, int cells, cv::RNG& rng) {
  cv::Mat coarse(std::max(2, size.height * cells / std::max(size.width, 1)), cells, CV_32F);
  rng.fill(coarse, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::Mat out;
  cv::resize(coarse, out, size, 0, 0, cv::INTER_CUBIC);
  return out;
}

}  // namespace

cv::Mat render_scene(const Part& drawn, const Eigen::Vector3d& pose, const CameraModel& cam, const SceneOptions& o,
                     SceneTruth* truth) {
  validate_camera(cam);
  if (!(o.thickness_mm >= 0) || !std::isfinite(o.thickness_mm)) throw InputError("render: thickness must be >= 0");
  const Part part = o.upside_down ? mirrored(drawn) : drawn;
  std::mt19937 rng(o.seed);
  cv::RNG crng(0x5DEECE66Dull ^ (static_cast<uint64_t>(o.seed) * 0x9E3779B97F4A7C15ull));
  const cv::Size size(cam.width, cam.height);
  const int S = std::max(1, o.supersample);
  const double gsd = mm_per_px(cam, pose.head<2>());
  const double step = 0.5 * gsd;
  const double t = o.thickness_mm;

  // Geometry: top face (z = t), foot print (z = 0) and the wall quads between them.
  std::vector<std::vector<cv::Point2d>> top_polys, foot_polys;
  std::vector<std::vector<cv::Point2d>> quads;
  auto add_loop = [&](const Loop& loop) {
    const Outline ol = rough_loop(loop, step, o, rng);
    top_polys.push_back(to_image(ol.top, pose, cam, t));
    foot_polys.push_back(to_image(ol.foot, pose, cam, 0.0));
    const auto& a = top_polys.back();
    const auto& b = foot_polys.back();
    if (t > 0)
      for (size_t i = 0; i < a.size(); ++i) {
        const size_t j = (i + 1) % a.size();
        quads.push_back({b[i], b[j], a[j], a[i]});
      }
  };
  add_loop(part.outer);
  for (const Loop& h : part.holes) add_loop(h);
  const Intervals top_iv = scanline_crossings(top_polys, size.height, S);
  Intervals all_iv = top_iv;
  unite(all_iv, scanline_crossings(foot_polys, size.height, S));
  unite(all_iv, scan_convex(quads, size.height, S));
  const cv::Mat c_top = scanline_coverage(top_iv, size, S), c_all = scanline_coverage(all_iv, size, S);

  // Clutter: discs (washers, nuts) touching the part, and chips, screws and discs elsewhere.
  cv::Mat c_clutter(size, CV_32F, cv::Scalar(0)), clutter_level(size, CV_32F, cv::Scalar(0));
  std::uniform_real_distribution<double> u01(0, 1);
  const bool back = o.light == SceneOptions::Light::Back;
  std::vector<cv::Point> outer_px;
  for (const auto& p : foot_polys[0]) outer_px.emplace_back(cvRound(p.x), cvRound(p.y));
  auto draw = [&](const std::vector<cv::Point>& poly, double level, bool hole_ring, cv::Point2d c, double r_in) {
    // Only the object's bounding box is touched (points in 1/16 px).
    cv::Rect box = cv::boundingRect(poly);
    box = cv::Rect(box.x / 16 - 2, box.y / 16 - 2, box.width / 16 + 5, box.height / 16 + 5) & cv::Rect(0, 0, size.width, size.height);
    if (box.area() == 0) return;
    cv::Mat m(box.size(), CV_8U, cv::Scalar(0));
    const int shift = 4;
    std::vector<cv::Point> p16;
    for (const auto& q : poly) p16.emplace_back(q.x - box.x * 16, q.y - box.y * 16);
    cv::fillPoly(m, std::vector<std::vector<cv::Point>>{p16}, cv::Scalar(255), cv::LINE_AA, shift);
    if (hole_ring)
      cv::circle(m, cv::Point(cvRound((c.x - box.x) * 16), cvRound((c.y - box.y) * 16)), cvRound(r_in * 16), cv::Scalar(0),
                 cv::FILLED, cv::LINE_AA, shift);
    cv::Mat a;
    m.convertTo(a, CV_32F, 1.0 / 255);
    cv::Mat lv = clutter_level(box), cc = c_clutter(box);
    cv::Mat mixed = lv.mul(1 - a) + a * level;
    mixed.copyTo(lv);
    cv::max(cc, a, cc);
  };
  auto disc16 = [](cv::Point2d c, double r) {
    std::vector<cv::Point> p;
    for (int k = 0; k < 64; ++k)
      p.emplace_back(cvRound((c.x + r * std::cos(k * M_PI / 32)) * 16), cvRound((c.y + r * std::sin(k * M_PI / 32)) * 16));
    return p;
  };
  auto level_of = [&]() { return back ? 10 + 30 * u01(rng) : (u01(rng) < 0.5 ? 150 + 90 * u01(rng) : 45 + 60 * u01(rng)); };
  int touching = 0;
  for (int k = 0; k < o.clutter; ++k) {
    const bool touch = k < o.touching;
    const double r = (3.0 + 6.0 * u01(rng)) / gsd;  // 3-9 mm
    cv::Point2d c;
    bool ok = false;
    for (int attempt = 0; attempt < 50 && !ok; ++attempt) {
      if (touch) {
        // A disc resting against the outline: centre one radius out along the outline normal.
        const size_t n = foot_polys[0].size();
        const size_t i = static_cast<size_t>(u01(rng) * n) % n;
        const cv::Point2d a = foot_polys[0][(i + n - 2) % n], b = foot_polys[0][(i + 2) % n];
        cv::Point2d nrm(b.y - a.y, -(b.x - a.x));
        nrm /= std::max(1e-9, std::hypot(nrm.x, nrm.y));
        // Outward: away from the part's inside.
        const cv::Point2d p = foot_polys[0][i];
        if (cv::pointPolygonTest(outer_px, cv::Point2f(p + 3 * nrm), false) > 0) nrm = -nrm;
        c = p + nrm * (r + 0.2);
        const double d = cv::pointPolygonTest(outer_px, cv::Point2f(c), true);
        ok = d < -(r - 0.8) && d > -(r + 1.5);
      } else {
        c = cv::Point2d(u01(rng) * size.width, u01(rng) * size.height);
        ok = cv::pointPolygonTest(outer_px, cv::Point2f(c), true) < -(3 * r + 20);
      }
      // The clutter stays in view (a cut object is the table's business, not the test's).
      const double m = 2.7 * r + 3;  // a screw reaches 2.6 r from its centre
      ok = ok && c.x > m && c.y > m && c.x < size.width - m && c.y < size.height - m;
    }
    if (!ok) continue;
    const int kind = touch ? 0 : k % 3;
    if (kind == 0) {
      draw(disc16(c, r), level_of(), u01(rng) < 0.5, c, 0.4 * r);
    } else if (kind == 1) {  // a screw: a long thin rectangle
      const double a = M_PI * u01(rng), L = 2.5 * r, W = 0.5 * r;
      std::vector<cv::Point> p;
      for (auto [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}})
        p.emplace_back(cvRound((c.x + sx * L * std::cos(a) - sy * W * std::sin(a)) * 16),
                       cvRound((c.y + sx * L * std::sin(a) + sy * W * std::cos(a)) * 16));
      draw(p, level_of(), false, c, 0);
    } else {  // a chip: an irregular polygon
      std::vector<cv::Point> p;
      for (int j = 0; j < 7; ++j) {
        const double a = 2 * M_PI * j / 7, rr = r * (0.5 + 0.5 * u01(rng));
        p.emplace_back(cvRound((c.x + rr * std::cos(a)) * 16), cvRound((c.y + rr * std::sin(a)) * 16));
      }
      draw(p, level_of(), false, c, 0);
    }
    touching += touch;
  }

  // Shading of each surface, one pass over the pixels (no full-image temporaries: on a busy
  // machine their page faults cost more than the arithmetic).
  const cv::Mat low = smooth_field(size, 12, crng), low2 = smooth_field(size, 40, crng);
  cv::Mat grain(size, CV_32F);
  crng.fill(grain, cv::RNG::NORMAL, 0.0, 1.0);
  cv::GaussianBlur(grain, grain, cv::Size(0, 0), 0.8);
  // Scratches on the top face: thin lines, brighter (glints) or darker than the face.
  cv::Mat scratch(size, CV_32F, cv::Scalar(0));
  {
    std::vector<cv::Point> tp;
    for (const auto& p : top_polys[0]) tp.emplace_back(cvRound(p.x), cvRound(p.y));
    const cv::Rect box = cv::boundingRect(tp);
    for (int k = 0; k < o.scratches; ++k) {
      const cv::Point2d a(box.x + u01(rng) * box.width, box.y + u01(rng) * box.height);
      const double ang = M_PI * u01(rng), len = (0.2 + 0.6 * u01(rng)) * std::max(box.width, box.height);
      const cv::Point2d b = a + cv::Point2d(std::cos(ang), std::sin(ang)) * len;
      const double v = (u01(rng) < 0.5 ? -1 : 1) * (back ? 6 : 35 + 40 * u01(rng));
      cv::line(scratch, cv::Point(cvRound(a.x * 16), cvRound(a.y * 16)), cv::Point(cvRound(b.x * 16), cvRound(b.y * 16)),
               cv::Scalar(v), 1 + static_cast<int>(2 * u01(rng)), cv::LINE_AA, 4);
    }
  }
  // Front light from one side: the part's shadow falls beside it on the cloth.
  cv::Mat shadow;
  std::vector<float> gx(size.width, 0.f), gy(size.height, 0.f), wx(size.width), wy(size.height);
  if (!back) {
    const double ang = 2 * M_PI * u01(rng), len = (2.0 + 2.5 * t) / gsd;
    cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, len * std::cos(ang), 0, 1, len * std::sin(ang));
    cv::warpAffine(c_all, shadow, M, size);
    cv::GaussianBlur(shadow, shadow, cv::Size(0, 0), 2.5);
    // A specular hot spot on the top face (separable Gaussian) and the cloth's weave.
    const cv::Point2d hot(u01(rng) * size.width, u01(rng) * size.height);
    const double sh = 0.35 * std::max(size.width, size.height);
    for (int x = 0; x < size.width; ++x)
      gx[x] = static_cast<float>(std::exp(-0.5 * (x - hot.x) * (x - hot.x) / (sh * sh))), wx[x] = static_cast<float>(std::sin(2.1 * x));
    for (int y = 0; y < size.height; ++y)
      gy[y] = static_cast<float>(85 * std::exp(-0.5 * (y - hot.y) * (y - hot.y) / (sh * sh))), wy[y] = static_cast<float>(std::sin(1.9 * y));
  }
  cv::Mat rowsn(size.height, 1, CV_32F);
  crng.fill(rowsn, cv::RNG::NORMAL, 0.0, 1.0);
  cv::GaussianBlur(rowsn, rowsn, cv::Size(1, 0), 1.0, 3.0);
  cv::Mat img(size, CV_32F);
  for (int y = 0; y < size.height; ++y) {
    const float *ca = c_all.ptr<float>(y), *ct = c_top.ptr<float>(y), *cc = c_clutter.ptr<float>(y),
                *cl = clutter_level.ptr<float>(y), *l1 = low.ptr<float>(y), *l2 = low2.ptr<float>(y),
                *gr = grain.ptr<float>(y), *sc = scratch.ptr<float>(y);
    const float* sd = back ? nullptr : shadow.ptr<float>(y);
    const float rn = rowsn.at<float>(y);
    float* out = img.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      float table, wall, top;
      if (!back) {  // black cloth, grey striated cut walls, a specular brushed top face
        table = (26 + 7 * l1[x] + 4 * l2[x] + 3 * wx[x] * wy[y] + 2 * gr[x]) * (1 - 0.55f * sd[x]);
        wall = 62 + 10 * l2[x] + 6 * gr[x];
        top = 145 + gy[y] * gx[x] + 10 * l1[x] + 6 * rn + sc[x];
      } else {  // a bright uneven diffuser; the part dark (a little front ambient on the top)
        table = 232 + 14 * l1[x] + 3 * l2[x] + 1.5f * gr[x];
        wall = 14 + 3 * gr[x];
        top = 22 + 5 * l2[x] + 3 * gr[x] + sc[x];
      }
      table = table * (1 - cc[x]) + cl[x] * cc[x];
      out[x] = table * (1 - ca[x]) + wall * (ca[x] - ct[x]) + top * ct[x];
    }
  }

  // Optics: defocus, vignetting (the lens distortion is in the projection itself).
  if (o.defocus_px > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), o.defocus_px);
  // Vignetting and the sensor: electrons, shot noise (Poisson, as a Gaussian of variance =
  // signal) and read noise.
  {
    const double cx = cam.K(0, 2), cy = cam.K(1, 2);
    const double r2max = std::max({cx * cx + cy * cy, (size.width - cx) * (size.width - cx) + cy * cy,
                                   cx * cx + (size.height - cy) * (size.height - cy),
                                   (size.width - cx) * (size.width - cx) + (size.height - cy) * (size.height - cy)});
    const float kv = static_cast<float>(std::max(0.0, o.vignetting) / r2max), fx = static_cast<float>(cx);
    const float e_per = static_cast<float>(o.full_well_e / 255.0), r2 = static_cast<float>(o.read_noise_e * o.read_noise_e);
    cv::Mat z(size, CV_32F);
    crng.fill(z, cv::RNG::NORMAL, 0.0, 1.0);
    for (int y = 0; y < size.height; ++y) {
      float* p = img.ptr<float>(y);
      const float* zz = z.ptr<float>(y);
      const float dy2 = static_cast<float>((y - cy) * (y - cy));
      for (int x = 0; x < size.width; ++x) {
        float v = p[x] * (1.0f - kv * ((x - fx) * (x - fx) + dy2));
        if (o.full_well_e > 0) {
          const float e = std::max(v, 0.f) * e_per;
          v = (e + std::sqrt(e + r2) * zz[x]) / e_per;
        }
        p[x] = v;
      }
    }
  }
  cv::Mat out;
  img.convertTo(out, CV_8U);
  if (o.jpeg_quality > 0) {
    std::vector<uchar> buf;
    cv::imencode(".jpg", out, buf, {cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality});
    out = cv::imdecode(buf, cv::IMREAD_GRAYSCALE);
  }
  if (truth) {
    truth->edge_sigma_mm = o.edge_roughness_mm;
    truth->touching = touching;
  }
  return out;
}

}  // namespace sram
