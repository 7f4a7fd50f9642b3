// The exact contact model uses the signed distance of the tool centre to the moved outline: when
// the current estimate puts the tool centre inside the part (a smaller tool on a part shifted
// towards it), the unsigned distance has a mirror-image minimum that the estimator would find.
#include <gtest/gtest.h>

#include <memory>

#include "registration/registration.hpp"
#include "synthetic_contact.hpp"

namespace sram {
namespace {

TEST(SignedContact, ToolCentresInsideTheNominalPartStillConvergeToTheTruth) {
  const Loop nominal = testing::rounded_rectangle(200.0, 120.0, 10.0);
  testing::SyntheticJob job;
  job.rho_true = Vec4(2.4, 3.6, -0.12 * M_PI / 180.0, -1.9);  // part up by 3.6, tool smaller by 1.9
  job.force_ripple_N = 0.5;
  job.force_noise_N = 0.0;
  job.position_noise_mm = 0.0;
  const auto obs = testing::synthetic_observations(nominal, job, 900);

  // On the bottom edge the tool centre is r_true - deflection = 3.5 mm below an edge that is 3.6 mm
  // above the nominal one: inside the nominal outline.
  size_t inside = 0;
  for (const Observation& o : obs) inside += contains(nominal, o.p_t) ? 1 : 0;
  ASSERT_GT(inside, 50u);

  RegistrationConfig c;
  c.tool.radius_mm = job.radius_nominal_mm;
  c.tool.stiffness_N_per_m = job.stiffness_true_N_per_m;
  c.contact_model = ContactModel::Exact;
  c.P0 = Vec4(9.0, 9.0, std::pow(3.0 * M_PI / 180.0, 2), 4.0).asDiagonal();
  c.S = Mat2::Identity() * 0.01;
  Registration online(std::make_shared<CadModel>(nominal), c);
  for (size_t i = 0; i < obs.size(); ++i) {
    online.add(obs[i]);
    if (i % 4 == 3) online.update();  // the way the live loop feeds it, starting on the bottom edge
    if (i == 200) {
      // Bottom edge only: the admittance axis (dy - dr, normal (0, 1)) is known, and it is the
      // truth's, not the mirror image's (dy - dr = -2.0 with the unsigned distance).
      const Vec4& r = online.rho();
      EXPECT_NEAR(r[kDy] - r[kDr], job.rho_true[kDy] - job.rho_true[kDr], 0.01);
    }
  }
  online.solve();
  const Vec4 err = online.rho() - job.rho_true;
  EXPECT_LT(err.head<2>().norm(), 1e-3) << err.transpose();
  EXPECT_LT(std::abs(err[kTheta]), 1e-5);
  EXPECT_LT(std::abs(err[kDr]), 1e-3);
}

}  // namespace
}  // namespace sram
