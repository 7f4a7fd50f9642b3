#include "control/feed_modulation.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <string>

#include "registration/error.hpp"

namespace sram {

void check(const FeedModulationConfig& c) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("modulation.feed." + what);
  };
  need(c.min_fraction > 0.0 && c.min_fraction <= 1.0, "min_fraction: must be in (0, 1]");
  need(c.sigma_ref_mm > 0.0 && std::isfinite(c.sigma_ref_mm), "sigma_ref_mm: must be > 0");
  need(c.corner_mm >= 0.0 && std::isfinite(c.corner_mm), "corner_mm: must be >= 0");
  need(c.lookahead_mm >= 0.0 && std::isfinite(c.lookahead_mm), "lookahead_mm: must be >= 0");
  need(c.force_threshold_N >= 0.0 && std::isfinite(c.force_threshold_N), "force_threshold_N: must be >= 0");
  need(c.force_gain_per_N >= 0.0 && std::isfinite(c.force_gain_per_N), "force_gain_per_N: must be >= 0");
  need(c.rate_down_per_s > 0.0 && std::isfinite(c.rate_down_per_s), "rate_down_per_s: must be > 0");
  need(c.rate_up_per_s > 0.0 && std::isfinite(c.rate_up_per_s), "rate_up_per_s: must be > 0");
}

double feed_target(const FeedModulationConfig& c, const FeedModulationInputs& in) {
  // An input that is not a number is not trusted: the slowest feed.
  if (!std::isfinite(in.sigma_a_mm) || !std::isfinite(in.force_error_N) || !std::isfinite(in.corner_factor))
    return c.min_fraction;
  const double s_sigma = 1.0 / (1.0 + std::max(0.0, in.sigma_a_mm) / c.sigma_ref_mm);
  const double excess = std::max(0.0, in.force_error_N - c.force_threshold_N);
  const double s_force = 1.0 / (1.0 + c.force_gain_per_N * excess);
  const double s = s_sigma * std::clamp(in.corner_factor, 0.0, 1.0) * s_force;
  return std::clamp(std::isfinite(s) ? s : c.min_fraction, c.min_fraction, 1.0);
}

double feed_step(const FeedModulationConfig& c, double scale, double target, double dt_s) {
  const double down = c.rate_down_per_s * dt_s, up = c.rate_up_per_s * dt_s;
  return std::clamp(scale + std::clamp(target - scale, -down, up), c.min_fraction, 1.0);
}

std::vector<double> corner_factors(const std::vector<PathSample>& path, const FeedModulationConfig& c) {
  check(c);
  const size_t n = path.size();
  std::vector<double> kappa(n, 0.0), out(n, 1.0);
  for (size_t k = 0; k + 1 < n; ++k) {
    const double ds = (path[k + 1].p - path[k].p).norm();
    const Vec2& a = path[k].u_n;
    const Vec2& b = path[k + 1].u_n;
    const double turn = std::atan2(std::abs(a.x() * b.y() - a.y() * b.x()), a.dot(b));
    if (ds > 1e-12) kappa[k] = turn / ds;
  }
  if (n > 1) kappa[n - 1] = kappa[n - 2];
  // Largest kappa within +- lookahead (in samples, from the path's spacing): sliding max.
  const double step = n > 1 ? std::max(1e-9, (path.back().s_mm - path.front().s_mm) / (n - 1)) : 1.0;
  const size_t w = static_cast<size_t>(std::ceil(c.lookahead_mm / step));
  std::deque<size_t> q;  // indices of decreasing kappa
  size_t next = 0;
  for (size_t k = 0; k < n; ++k) {
    while (next < n && next <= k + w) {
      while (!q.empty() && kappa[q.back()] <= kappa[next]) q.pop_back();
      q.push_back(next++);
    }
    while (q.front() + w < k) q.pop_front();
    out[k] = 1.0 / (1.0 + c.corner_mm * kappa[q.front()]);
  }
  return out;
}

}  // namespace sram
