// The estimator's two-observations-per-register pass (pair_kernel.hpp) against the scalar pass
// kernel (term_kernel.hpp's add_exact_term_nominal / add_exact_terms_iso): one observation's
// terms to the bit in either lane, each lane to the bit the scalar pass over the observations of
// its parity, the lanes together to round-off the scalar pass, a pass resumed at an odd index to
// the bit one fresh pass; every feature kind, both sides of the outline, mixed and degenerate
// pairs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "registration/pair_kernel.hpp"
#include "tests/registration/kernel_cases.hpp"

namespace sram {
namespace {

using kernel_cases::Case;
using kernel_cases::cases;
using kernel_cases::random_observation;
using kernel_cases::tool;

struct Sample {
  std::vector<Observation> obs;
  std::vector<Feature> features;
  std::vector<Vec2> q;
};

// n observations; case (first_case + i / run) % 4 for observation i (runs of one kind, so most
// pairs share a kind and some do not; run >= n: one case only); degenerate ones (the tool centre
// on the feature point) at `degenerate`.
Sample sample(const StateFrame& x, int n, int run, const std::vector<int>& degenerate, unsigned seed,
              int first_case = 0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const std::vector<Case> all = cases();
  Sample s;
  for (int i = 0; i < n; ++i) {
    const Case& c = all[size_t(first_case + i / run) % all.size()];
    Observation o = random_observation(c, x, U, rng);
    for (int d : degenerate)
      if (d == i) o.p_t = x.R * c.feature.p + x.rho.head<2>();
    s.obs.push_back(o);
    s.features.push_back(c.feature);
    s.q.push_back(x.R.transpose() * (o.p_t - x.rho.head<2>()));
  }
  return s;
}

// Every entry the nominal kernel writes (extra's row 3 stays zero in both), compared with ==.
void expect_bitwise(const TermSums& got, const TermSums& ref) {
  EXPECT_EQ(got.cost, ref.cost);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(got.gradient[i], ref.gradient[i]) << i;
    EXPECT_EQ(got.by_compliance[i], ref.by_compliance[i]) << i;
    for (int j = i; j < 4; ++j) {
      EXPECT_EQ(got.information[i][j], ref.information[i][j]) << i << j;
      EXPECT_EQ(got.extra[i][j], ref.extra[i][j]) << i << j;
    }
  }
}

bool all_zero(const TermSums& t) {
  bool z = t.cost == 0.0;
  for (int i = 0; i < 4; ++i) {
    z = z && t.gradient[i] == 0.0 && t.by_compliance[i] == 0.0;
    for (int j = 0; j < 4; ++j) z = z && t.information[i][j] == 0.0 && t.extra[i][j] == 0.0;
  }
  return z;
}

const Vec4 kState(0.4, -0.3, 0.02, -0.2);
const double kW = 100.0;

// One observation alone in lane 0 or lane 1, and two of one kind or of two kinds as a pair: each
// lane holds the scalar kernel's terms of its observation, to the bit.
TEST(PairKernel, EachLaneHoldsTheScalarKernelsTermsToTheBit) {
  const StateFrame x(kState);
  const Mat2 S_inv = Mat2::Identity() * kW;
  int checked = 0;
  for (int run : {1, 2, 3}) {  // run 2: pairs of one kind; 1 and 3: mixed pairs too
    const Sample s = sample(x, 200, run, {}, 31u + unsigned(run));
    for (size_t i = 0; i + 1 < s.obs.size(); i += 2) {
      SCOPED_TRACE("run " + std::to_string(run) + " observation " + std::to_string(i));
      TermSums ref[2], table;
      for (size_t k = 0; k < 2; ++k) {
        const double r_eff = tool().radius_mm + x.rho(kDr) - tool().deflection_mm(s.obs[i + k].force_N);
        ASSERT_TRUE(add_exact_term_nominal(s.obs[i + k], s.q[i + k], r_eff, s.features[i + k], kW, &ref[k]));
      }
      LaneSums pair;
      add_exact_terms_iso_pairs(&s.obs[i], &s.q[i], &s.features[i], 2, 0, x, tool(), S_inv, &pair, &table);
      expect_bitwise(pair.lane[0], ref[0]);
      expect_bitwise(pair.lane[1], ref[1]);
      EXPECT_TRUE(all_zero(table));
      for (size_t first : {size_t(0), size_t(1)}) {  // alone, in the lane of its global index
        LaneSums one;
        add_exact_terms_iso_pairs(&s.obs[i], &s.q[i], &s.features[i], 1, first, x, tool(), S_inv, &one, &table);
        expect_bitwise(one.lane[first], ref[0]);
        EXPECT_TRUE(all_zero(one.lane[1 - first]));
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 300);
}

// A long pass with degenerate points: lane k equals the scalar pass over the observations of
// parity k to the bit, the degenerate points' reference terms equal the scalar pass's, the lanes
// added equal the scalar pass to round-off, and a pass resumed at an odd index equals one pass.
TEST(PairKernel, PassEqualsTheScalarPass) {
  const StateFrame x(kState);
  const Mat2 S_inv = Mat2::Identity() * kW;
  const int n = 301;
  // Mixed kinds in runs of 5, then one kind alone (a line's large entries would hide a change of
  // order in a circle's sums): circles outside, circles inside, vertices.
  for (int first_case : {-1, 1, 2, 3}) {
    SCOPED_TRACE("case " + std::to_string(first_case));
    const Sample s = first_case < 0 ? sample(x, n, 5, {101, 150, 151, 202}, 43u)
                                    : sample(x, n, n, {101, 150, 151, 202}, 47u + unsigned(first_case), first_case);
    std::vector<double> defl;
    for (const Observation& o : s.obs) defl.push_back(tool().deflection_mm(o.force_N));

    LaneSums lanes;
    TermSums table;
    add_exact_terms_iso_pairs(s.obs.data(), s.q.data(), s.features.data(), n, 0, x, tool(), S_inv, &lanes, &table,
                              defl.data());
    TermSums scalar_nominal, scalar_table;
    add_exact_terms_iso(s.obs.data(), s.q.data(), s.features.data(), n, x, tool(), S_inv, &scalar_nominal,
                        &scalar_table, defl.data());
    EXPECT_NE(table.cost, 0.0);  // the degenerate points went to the reference
    expect_bitwise(table, scalar_table);

    for (int k = 0; k < 2; ++k) {
      SCOPED_TRACE("lane " + std::to_string(k));
      Sample part;
      for (int i = k; i < n; i += 2) {
        part.obs.push_back(s.obs[size_t(i)]);
        part.features.push_back(s.features[size_t(i)]);
        part.q.push_back(s.q[size_t(i)]);
      }
      TermSums nominal, ignored;
      add_exact_terms_iso(part.obs.data(), part.q.data(), part.features.data(), part.obs.size(), x, tool(), S_inv,
                          &nominal, &ignored);
      expect_bitwise(lanes.lane[k], nominal);
    }

    TermSums added;
    lanes.add_to(&added);
    const auto near = [](double a, double b, double scale) { EXPECT_NEAR(a, b, 1e-13 * scale); };
    near(added.cost, scalar_nominal.cost, std::abs(scalar_nominal.cost));
    double big = 0.0;
    for (int i = 0; i < 4; ++i)
      for (int j = i; j < 4; ++j) big = std::max(big, std::abs(scalar_nominal.information[i][j]));
    for (int i = 0; i < 4; ++i) {
      near(added.gradient[i], scalar_nominal.gradient[i], big);
      near(added.by_compliance[i], scalar_nominal.by_compliance[i], big);
      for (int j = i; j < 4; ++j) {
        near(added.information[i][j], scalar_nominal.information[i][j], big);
        near(added.extra[i][j], scalar_nominal.extra[i][j], big);
      }
    }

    for (size_t split : {size_t(120), size_t(151), size_t(1)}) {  // resumed as the estimator does
      SCOPED_TRACE("split " + std::to_string(split));
      LaneSums resumed;
      TermSums resumed_table;
      add_exact_terms_iso_pairs(s.obs.data(), s.q.data(), s.features.data(), split, 0, x, tool(), S_inv, &resumed,
                                &resumed_table, defl.data());
      add_exact_terms_iso_pairs(s.obs.data() + split, s.q.data() + split, s.features.data() + split, n - split, split,
                                x, tool(), S_inv, &resumed, &resumed_table, defl.data() + split);
      expect_bitwise(resumed.lane[0], lanes.lane[0]);
      expect_bitwise(resumed.lane[1], lanes.lane[1]);
      expect_bitwise(resumed_table, table);
    }
  }
}

// The line search's cost, two observations at a time: lane k equals the scalar cost sum over the
// observations of parity k to the bit (degenerate points through the reference), the lanes
// added equal the scalar sum to round-off.
TEST(PairKernel, CostLanesEqualTheScalarCostSums) {
  const StateFrame x(kState);
  const Mat2 S_inv = Mat2::Identity() * kW;
  for (int run : {1, 3, 5}) {
    SCOPED_TRACE("run " + std::to_string(run));
    const int n = 257;
    const Sample s = sample(x, n, run, {7, 100, 101, 256}, 59u + unsigned(run));
    std::vector<double> defl;
    for (const Observation& o : s.obs) defl.push_back(tool().deflection_mm(o.force_N));
    double lanes[2];
    exact_costs_iso_pairs(s.obs.data(), s.q.data(), s.features.data(), defl.data(), n, x, tool(), S_inv, lanes);
    for (int k = 0; k < 2; ++k) {
      Sample part;
      for (int i = k; i < n; i += 2) {
        part.obs.push_back(s.obs[size_t(i)]);
        part.features.push_back(s.features[size_t(i)]);
        part.q.push_back(s.q[size_t(i)]);
      }
      EXPECT_EQ(lanes[k], exact_costs_iso(part.obs.data(), part.q.data(), part.features.data(), part.obs.size(), x,
                                         tool(), S_inv))
          << "lane " << k;
    }
    const double scalar = exact_costs_iso(s.obs.data(), s.q.data(), s.features.data(), n, x, tool(), S_inv);
    EXPECT_GT(scalar, 0.0);
    EXPECT_NEAR(lanes[0] + lanes[1], scalar, 1e-13 * scalar);
  }
}

}  // namespace
}  // namespace sram
