#include "registration/innovation_monitor.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include "registration/error.hpp"
#include "registration/residual.hpp"

namespace sram {

Innovation observation_innovation(const CadModel& model, const RegistrationConfig& config, const Vec4& rho,
                                  const Mat4& P, const Observation& obs) {
  Innovation out;
  const StateFrame x(rho);
  const Vec2 q = query_point(obs, x, config.tool, config.contact_model);
  const ClosestPoint cp = model.closest_point(q);
  ResidualDerivatives r;
  residual(obs, x, config.tool, config.contact_model, cp.feature, false, &r);
  if (!r.e.allFinite() || !r.J.allFinite() || !P.allFinite()) return out;
  if (config.contact_model == ContactModel::Exact) {
    // The contact normal in the nominal part frame: from the outline's closest point towards the
    // tool centre, rotated with the part (e lies along it).
    Vec2 g = q - cp.point;
    if (g.norm() < 1e-9) g = -obs.u_n;
    const Vec2 n = x.R * g.normalized();
    const Eigen::Matrix<double, 1, 4> H = n.transpose() * r.J;
    const double c = n.dot(config.S * n) + (H * P * H.transpose())(0, 0);
    if (!(c > 0)) return out;
    out.nu_mm = n.dot(r.e);
    out.nis = out.nu_mm * out.nu_mm / c;
    out.dof = 1;
  } else {
    const Mat2 C = config.S + r.J * P * r.J.transpose();
    const Eigen::LDLT<Mat2> ldlt(C);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return out;
    out.nis = r.e.dot(ldlt.solve(r.e));
    out.nu_mm = r.e.norm();
    out.dof = 2;
  }
  if (!std::isfinite(out.nis)) out = Innovation{};
  return out;
}

double normal_quantile(double p) {
  // P. J. Acklam's algorithm.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  if (!(p > 0 && p < 1)) return std::nan("");
  const double p_low = 0.02425;
  auto tail = [&](double q) {
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  };
  if (p < p_low) return tail(std::sqrt(-2 * std::log(p)));
  if (p > 1 - p_low) return -tail(std::sqrt(-2 * std::log(1 - p)));
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

double chi_square_quantile(double p, double dof) {
  if (!(dof > 0)) return std::nan("");
  // Exact where the distribution has a closed form: chi2(1) is a squared normal, chi2(2) exponential.
  if (dof == 1.0) {
    const double z1 = normal_quantile(0.5 + 0.5 * p);
    return z1 * z1;
  }
  if (dof == 2.0) return -2.0 * std::log(1.0 - p);
  const double z = normal_quantile(p);
  const double h = 2.0 / (9.0 * dof);
  const double base = std::max(0.0, 1.0 - h + z * std::sqrt(h));
  return dof * base * base * base;
}

InnovationMonitor::InnovationMonitor(const InnovationMonitorConfig& config) : config_(config) {
  if (config.window < 1 || config.window > kMaxWindow)
    throw InputError("innovation monitor: window must be 1.." + std::to_string(kMaxWindow) + " observations, got " +
                     std::to_string(config.window));
  if (config.min_samples < 0 || config.min_samples > config.window)
    throw InputError("innovation monitor: min_samples must be 0..window");
  if (!(config.confidence > 0.5 && config.confidence < 1.0))
    throw InputError("innovation monitor: confidence must be in (0.5, 1)");
  if (!(config.sample_cap > 0.5 && config.sample_cap < 1.0))
    throw InputError("innovation monitor: sample_cap must be in (0.5, 1)");
  cap_[1] = chi_square_quantile(config.sample_cap, 1);
  cap_[2] = chi_square_quantile(config.sample_cap, 2);
}

void InnovationMonitor::reset() {
  head_ = count_ = dof_sum_ = 0;
  sum_nis_ = 0;
}

void InnovationMonitor::push(const Innovation& raw) {
  if (raw.dof <= 0 || raw.dof > 2 || !std::isfinite(raw.nis)) return;
  Innovation inn = raw;
  inn.nis = std::min(inn.nis, cap_[inn.dof]);
  if (count_ == config_.window) {  // drop the oldest
    const Innovation& old = ring_[(head_ + kMaxWindow - count_) % kMaxWindow];
    sum_nis_ -= old.nis;
    dof_sum_ -= old.dof;
    --count_;
  }
  ring_[head_] = inn;
  head_ = (head_ + 1) % kMaxWindow;
  ++count_;
  sum_nis_ += inn.nis;
  dof_sum_ += inn.dof;
  // Re-add from scratch now and then so that rounding of the running sum cannot drift.
  if (head_ == 0) {
    sum_nis_ = 0;
    for (int i = 0; i < count_; ++i) sum_nis_ += ring_[(kMaxWindow - 1 - i) % kMaxWindow].nis;
  }
}

double InnovationMonitor::bound() const {
  return dof_sum_ > 0 ? chi_square_quantile(config_.confidence, dof_sum_) : 0.0;
}

bool InnovationMonitor::consistent() const {
  if (count_ < config_.min_samples || count_ == 0) return true;
  return sum_nis_ <= bound();
}

}  // namespace sram
