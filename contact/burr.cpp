#include "contact/burr.hpp"

#include <algorithm>
#include <cmath>

#include "registration/error.hpp"

namespace sram {

BurrProfile::BurrProfile(double perimeter_mm, BurrConfig config) : perimeter_(perimeter_mm), config_(config) {
  if (!(perimeter_mm > 0.0) || !std::isfinite(perimeter_mm))
    throw InputError(located("burr profile", 0, "perimeter must be positive"));
  if (!(config_.cell_mm > 0.0) || !(config_.removal_mm_per_N_s >= 0.0))
    throw InputError(located("burr profile", 0, "cell must be > 0 mm and removal rate >= 0"));
  const size_t n = std::max<size_t>(1, static_cast<size_t>(std::ceil(perimeter_mm / config_.cell_mm)));
  h_.assign(n, 0.0);
  h0_.assign(n, 0.0);
}

size_t BurrProfile::cell(double s) const {
  double u = std::fmod(s, perimeter_);
  if (u < 0) u += perimeter_;
  return std::min(h_.size() - 1, static_cast<size_t>(u / config_.cell_mm));
}

void BurrProfile::add_burr(double start, double length, double height) {
  if (!(length > 0.0) || !(height >= 0.0) || !std::isfinite(start))
    throw InputError(located("burr profile", 0, "burr needs length > 0 and height >= 0"));
  const int cells = std::max(1, static_cast<int>(std::lround(length / config_.cell_mm)));
  for (int j = 0; j < cells; ++j) {
    const size_t c = cell(start + (j + 0.5) * config_.cell_mm);
    const double v = height * std::sin(M_PI * (j + 0.5) / cells);
    h_[c] = std::max(h_[c], v);
    h0_[c] = std::max(h0_[c], v);
  }
}

void BurrProfile::add_random(const BurrDistribution& d, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> start(0.0, perimeter_), hgt(d.height_min_mm, d.height_max_mm),
      len(d.length_min_mm, d.length_max_mm);
  const double target = std::clamp(d.density, 0.0, 1.0) * perimeter_;
  double covered = 0.0;
  for (int guard = 0; covered < target && guard < 100000; ++guard) {
    const double s0 = start(rng), l = std::min(len(rng), target - covered + config_.cell_mm), h = hgt(rng);
    bool free = true;
    for (double u = 0; u < l && free; u += config_.cell_mm) free = h0_[cell(s0 + u)] == 0.0;
    if (!free) continue;
    add_burr(s0, l, h);
    covered += l;
  }
}

double BurrProfile::height_mm(double s) const { return h_[cell(s)]; }

double BurrProfile::depth_mm(double s, double interference) const {
  return std::max(0.0, interference + height_mm(s));
}

double BurrProfile::cut(double s, double interference, double force, double dt) {
  const size_t c = cell(s);
  const double into = interference + h_[c];  // how far the tool reaches into the burr
  if (h_[c] <= 0.0 || into <= 0.0 || !(force > 0.0)) return 0.0;
  const double dh = std::min({into, h_[c], config_.removal_mm_per_N_s * force * dt});
  h_[c] -= dh;
  return dh;
}

double BurrProfile::volume_mm2() const {
  double v = 0;
  for (double x : h_) v += x;
  return v * config_.cell_mm;
}

double BurrProfile::initial_volume_mm2() const {
  double v = 0;
  for (double x : h0_) v += x;
  return v * config_.cell_mm;
}

double BurrProfile::removed_fraction() const {
  const double v0 = initial_volume_mm2();
  return v0 > 0.0 ? 1.0 - volume_mm2() / v0 : 1.0;
}

double BurrProfile::max_height_mm() const { return *std::max_element(h_.begin(), h_.end()); }

double tool_wear_mm(double machined_mm, double removed_mm2, double wear_mm_per_m, double wear_mm_per_mm2) {
  return wear_mm_per_m * std::max(0.0, machined_mm) / 1000.0 + wear_mm_per_mm2 * std::max(0.0, removed_mm2);
}

double hertz_force_N(double delta, double k, double delta_ref) {
  if (!(delta > 0.0)) return 0.0;
  return k * delta_ref / 1000.0 * std::pow(delta / delta_ref, 1.5);
}

}  // namespace sram
