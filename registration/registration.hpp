// The SRAM estimator (paper III-B to III-F): accumulates observations, minimises
// L(rho) = (rho - rho0)' P0^-1 (rho - rho0) + sum_i e_i' S_i^-1 e_i   (Eq. 7)
// with one Newton step per update() (Eq. 8, 9) or to convergence with solve(), and gives the
// covariance of Eq. 17. Internally rho = [mm, mm, rad, mm].
#pragma once

#include <memory>
#include <vector>

#include "registration/cad_model.hpp"
#include "registration/observation.hpp"

namespace sram {

struct RegistrationConfig {
  ToolModel tool;
  ContactModel contact_model = ContactModel::Exact;
  Vec4 rho0 = Vec4::Zero();
  Mat4 P0 = Mat4::Identity();               // mm^2, rad^2
  Mat2 S = Mat2::Identity() * 0.01;         // S_i, mm^2
  /// Relative 1-sigma uncertainty of the assumed stiffness, used as a consider parameter in
  /// honest_covariance() (the stiffness error moves contacts along the normal exactly as dr does).
  double stiffness_rel_sigma = 0.2;
  double max_step_mm = 2.0;                 // step limit on dx, dy, dr
  double max_step_rad = 2.0 * M_PI / 180.0; // step limit on theta
};

struct UpdateReport {
  double cost = 0.0;          // L after the step
  Vec4 step = Vec4::Zero();   // accepted change of rho
  bool full_hessian = true;   // false: the full Hessian was not positive definite, Gauss-Newton used
  int halvings = 0;           // step halvings needed to decrease L
};

struct SolveReport {
  int iterations = 0;
  bool converged = false;
  double cost = 0.0;
};

class Registration {
 public:
  Registration(std::shared_ptr<const CadModel> model, RegistrationConfig config);

  void add(const Observation& obs);
  /// One safeguarded Newton step on all observations held (the paper's online update).
  UpdateReport update();
  /// Newton steps until the step is below tolerance (batch).
  SolveReport solve(int max_iterations = 50, double tolerance = 1e-9);

  const Vec4& rho() const { return rho_; }
  void set_rho(const Vec4& rho) { rho_ = rho; }
  /// Eq. 17 at the current rho with the full Hessian (mm^2, rad^2).
  Mat4 covariance() const;
  /// Eq. 17 plus the stiffness consider term: what to compare the true error with.
  Mat4 honest_covariance() const;
  double cost() const;
  size_t size() const { return observations_.size(); }
  const std::vector<Observation>& observations() const { return observations_; }
  const RegistrationConfig& config() const { return config_; }
  const CadModel& model() const { return *model_; }

 private:
  std::shared_ptr<const CadModel> model_;
  RegistrationConfig config_;
  Vec4 rho_;
  std::vector<Observation> observations_;
};

}  // namespace sram
