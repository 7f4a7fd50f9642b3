#include "control/runtime/estimator_core.hpp"

#include <chrono>

#include "registration/error.hpp"

namespace sram {

EstimatorCore::EstimatorCore(std::shared_ptr<const CadModel> nominal_outline, const EstimatorCoreConfig& config)
    : config_(config),
      nominal_(nominal_outline),
      accumulator_(config.accumulator),
      estimator_(std::move(nominal_outline), config.registration, config.bounded),
      gate_(config.gate) {
  wear_ = config_.bounded.models_wear();
  if (config_.samples_per_update < 1)
    throw InputError("estimator: samples_per_update must be >= 1, got " + std::to_string(config_.samples_per_update));
  snapshot_.rho = config_.registration.rho0;
  snapshot_.P = config_.registration.P0;
  snapshot_.P_eq17 = config_.registration.P0;
  snapshot_.sigma = snapshot_.P.diagonal().cwiseMax(0.0).cwiseSqrt();
  snapshot_.estimating = config_.estimate;
  // Enough for several periods of observations, so that a caller clearing once per period never
  // makes push() allocate.
  new_observations_.reserve(static_cast<size_t>(4 * config_.samples_per_update) + 16);
}

bool EstimatorCore::push(const ObservationSample& s) {
  ++since_update_;
  ++snapshot_.samples;
  snapshot_.t_s = s.t_s;
  const auto obs = accumulator_.push(s.t_s, s.tool_centre, s.path_normal, s.normal_force_N);
  if (!obs) return false;
  if (consistency_) consistency_->observe(obs->obs, estimator_.rho(), snapshot_.P_eq17);
  TimedObservation timed = *obs;
  if (config_.estimate && wear_) {
    // Machined length for the wear prediction: chords between contacts, less the position
    // noise's share (E|d + n|^2 = |d|^2 + 2 tr S). A chord is taken once it is at least 10
    // sigmas of that noise long (2 mm at S = 0.1^2 I): between consecutive contacts at 100 Hz
    // (0.2 mm apart) sqrt(max(0, |dp|^2 - 2 tr S)) is dominated by the noise and its sum 20%
    // short (8.5% at 50 Hz, 1.4% at 25 Hz; test_control MachinedLength.*); 2 mm chords of a
    // 5.6 mm-radius arc are ~1% short of it. A gap of more than 1.5 output periods is a
    // lift-off: no wear across it.
    const double period = 1.0 / config_.accumulator.output_rate_hz;
    const double noise2 = 2.0 * config_.registration.S.trace();
    if (have_last_ && timed.t_s - last_t_s_ <= 1.5 * period) {
      const double d2 = (timed.obs.p_t - last_p_).squaredNorm();
      if (d2 >= 100.0 * noise2) {
        estimator_.advance(std::sqrt(d2 - noise2));
        last_p_ = timed.obs.p_t;
      }
    } else {
      last_p_ = timed.obs.p_t;  // the chord starts at this contact
    }
    have_last_ = true;
    last_t_s_ = timed.t_s;
  }
  if (config_.estimate && config_.gate.enabled()) {
    const Innovation inn = observation_innovation(*nominal_, config_.registration, estimator_.rho(), snapshot_.P, timed.obs);
    timed.nis = inn.nis;
    timed.gate = static_cast<uint8_t>(gate_.judge(inn, gate_armed_));
    snapshot_.gate_rejected = gate_.stats().rejected;
    snapshot_.gate_readmitted = gate_.stats().readmitted;
  }
  if (config_.estimate && admitted(static_cast<GateVerdict>(timed.gate))) estimator_.add(timed.obs);
  ++accumulated_;
  snapshot_.last_force_N = timed.obs.force_N;
  new_observations_.push_back(timed);
  return true;
}

const EstimateSnapshot& EstimatorCore::update(int64_t now_ns, bool force_covariance) {
  since_update_ = 0;
  snapshot_.published_ns = now_ns;
  snapshot_.consistent = consistency_ ? consistency_->consistent() : true;
  if (!config_.estimate) {
    snapshot_.observations = accumulated_;
    ++snapshot_.updates;
    return snapshot_;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const UpdateReport report = estimator_.update();
  gate_armed_ = remaining_sigma2(report.step_fraction, report.predicted_decrease) <= config_.gate.arm_sigma2;
  bool full = true;
  const bool with_covariance = force_covariance || config_.covariance_every <= 1 ||
                               snapshot_.updates % static_cast<uint64_t>(config_.covariance_every) == 0;
  if (with_covariance) snapshot_.P_eq17 = estimator_.covariance(&full);
  const auto t1 = std::chrono::steady_clock::now();
  snapshot_.update_us = std::chrono::duration<double, std::micro>(t1 - t0).count();
  if (with_covariance) {
    snapshot_.P = estimator_.honest_covariance();
    snapshot_.sigma = snapshot_.P.diagonal().cwiseMax(0.0).cwiseSqrt();
  }
  snapshot_.rho = estimator_.rho();
  snapshot_.full_hessian = report.full_hessian && full;
  snapshot_.observations = estimator_.size();
  ++snapshot_.updates;
  return snapshot_;
}

}  // namespace sram
