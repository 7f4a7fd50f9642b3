#include "contact/compliance_probe.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "registration/error.hpp"

namespace sram {
namespace {

struct Moments {
  double mean = 0.0;
  double var_of_mean = 0.0;  // by batch means
};

// Mean and the variance of the mean from the scatter of block means: correct for white noise and
// for correlated or periodic noise alike (the spindle sinusoid averages out far faster than
// 1/sqrt(n), the admittance's response to it is correlated from sample to sample).
Moments moments(const std::vector<double>& v, int block, const char* what) {
  Moments m;
  for (double x : v) {
    if (!std::isfinite(x)) throw InputError(located("compliance probe", 0, std::string(what) + " is not finite"));
    m.mean += x;
  }
  m.mean /= v.size();
  const size_t nb = v.size() / block;
  if (nb < 2) {  // too few samples for blocks: white-noise formula
    for (double x : v) m.var_of_mean += (x - m.mean) * (x - m.mean);
    m.var_of_mean /= (v.size() - 1.0) * v.size();
    return m;
  }
  double sum = 0.0, sq = 0.0;
  for (size_t b = 0; b < nb; ++b) {
    double bm = 0.0;
    for (int i = 0; i < block; ++i) bm += v[b * block + i];
    bm /= block;
    sum += bm;
    sq += bm * bm;
  }
  const double mean_b = sum / nb;
  m.var_of_mean = std::max(0.0, (sq - nb * mean_b * mean_b) / (nb - 1.0)) / nb;
  return m;
}

}  // namespace

ComplianceFit fit_compliance_two_levels(const std::vector<double>& s_a, const std::vector<double>& f_a,
                                        const std::vector<double>& s_b, const std::vector<double>& f_b,
                                        int block_samples) {
  if (s_a.size() != f_a.size() || s_b.size() != f_b.size())
    throw InputError(located("compliance probe", 0, "positions and forces differ in count"));
  if (s_a.size() < 10 || s_b.size() < 10)
    throw InputError(located("compliance probe", 0, "needs at least 10 samples per force level"));
  if (block_samples < 1) throw InputError(located("compliance probe", 0, "block_samples must be >= 1"));
  const Moments sa = moments(s_a, block_samples, "position"), sb = moments(s_b, block_samples, "position");
  const Moments fa = moments(f_a, block_samples, "force"), fb = moments(f_b, block_samples, "force");
  const double df = fb.mean - fa.mean;
  if (!(std::abs(df) >= 0.1))
    throw InputError(located("compliance probe", 0, "force levels closer than 0.1 N: the slope is not observable"));
  ComplianceFit fit;
  fit.compliance_mm_per_N = (sb.mean - sa.mean) / df;
  if (!(fit.compliance_mm_per_N > 0.0))
    throw InputError(located("compliance probe", 0, "position does not increase with force: no contact spring"));
  const double na = s_a.size(), nb = s_b.size(), c = fit.compliance_mm_per_N;
  const double var_c = (sa.var_of_mean + sb.var_of_mean + c * c * (fa.var_of_mean + fb.var_of_mean)) / (df * df);
  fit.sigma_mm_per_N = std::sqrt(var_c);
  fit.stiffness_N_per_m = 1000.0 / c;
  fit.rel_sigma = fit.sigma_mm_per_N / c;
  fit.force_a_N = fa.mean;
  fit.force_b_N = fb.mean;
  fit.samples_a = static_cast<int>(na);
  fit.samples_b = static_cast<int>(nb);
  return fit;
}

double two_level_compliance_sigma(double position_sigma_mm, int n_a, int n_b, double force_a_N, double force_b_N) {
  return position_sigma_mm * std::sqrt(1.0 / n_a + 1.0 / n_b) / std::abs(force_b_N - force_a_N);
}

double dr_sigma_with_compliance(double sigma_dr_lap_mm, double force_mean_N, double sigma_c_mm_per_N) {
  return std::hypot(sigma_dr_lap_mm, force_mean_N * sigma_c_mm_per_N);
}

double dr_sigma_joint(double sigma_dr_lap_mm, double force_mean_N, double force_var_N2) {
  return sigma_dr_lap_mm * std::sqrt(1.0 + force_mean_N * force_mean_N / force_var_N2);
}

}  // namespace sram
