// The estimator's ConsistencyTest (control/runtime/estimator_core.hpp) as the windowed innovation
// test of registration/innovation_monitor.hpp: every new observation's NIS at the estimate it is
// predicted from, summed over a window against a chi-square bound. Allocation-free per call (the
// closest-point query and a fixed ring). One thread (the estimator's) calls it.
#pragma once

#include <memory>

#include "control/runtime/estimator_core.hpp"
#include "registration/innovation_monitor.hpp"

namespace sram {

class InnovationConsistency final : public ConsistencyTest {
 public:
  InnovationConsistency(std::shared_ptr<const CadModel> nominal, const RegistrationConfig& config,
                        const InnovationMonitorConfig& monitor = {})
      : nominal_(std::move(nominal)), config_(config), monitor_(monitor) {}
  void observe(const Observation& obs, const Vec4& rho, const Mat4& P) override {
    monitor_.push(observation_innovation(*nominal_, config_, rho, P, obs));
  }
  bool consistent() const override { return monitor_.consistent(); }
  void reset() override { monitor_.reset(); }
  const InnovationMonitor& monitor() const { return monitor_; }

 private:
  std::shared_ptr<const CadModel> nominal_;
  RegistrationConfig config_;
  InnovationMonitor monitor_;
};

}  // namespace sram
