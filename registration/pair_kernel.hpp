// The estimator's pass kernel over two observations at a time: term_kernel.hpp's nominal-frame
// closed form (exact model, S^-1 = wS I) with observation i in lane 0 and i + 1 in lane 1 of one
// SSE2 register (the x86-64 baseline; no -march flag), split by feature kind (a pair of lines,
// a pair of circles / vertices; a mixed pair, or a pair with a degenerate point, goes one lane at a
// time). Each lane performs the scalar kernel's operations in its order, so one observation's
// terms are the scalar kernel's to the bit; what changes is the summation order: the sums are
// held per lane, lane k summing the observations of global index i with i % 2 == k, and the two
// lanes are added once at the end (LaneSums::add_to). Because a lane depends only on the global
// index, a pass resumed over new observations (first_index = how many were summed) equals one
// fresh pass to the bit, as with the scalar kernel. Against the scalar pass (one running sum) the
// results agree to round-off (tests/registration/test_pair_kernel.cpp).
#pragma once

#include <cstddef>

#include "registration/term_kernel.hpp"

namespace sram {

/// Nominal-frame sums split by observation parity: lane[k] holds the terms of the observations
/// whose global index i has i % 2 == k.
struct LaneSums {
  TermSums lane[2];
  /// lane[0] + lane[1], entry by entry, added to *sums.
  void add_to(TermSums* sums) const;
};

/// add_exact_terms_iso with two observations per register: the terms of observations [0, n)
/// (global indices first_index..first_index + n - 1) at x against their features, q[i] their query
/// points, S^-1 isotropic, into *nominal by lane; degenerate points through the reference (table
/// frame) into *table in index order. deflection_mm as add_exact_terms_iso (null: computed).
void add_exact_terms_iso_pairs(const Observation* obs, const Vec2* q, const Feature* features, size_t n,
                               size_t first_index, const StateFrame& x, const ToolModel& tool, const Mat2& S_inv,
                               LaneSums* nominal, TermSums* table, const double* deflection_mm = nullptr);

/// The line search's cost sum over observations [0, n) (global index = i: the line search sums
/// from 0), S^-1 isotropic, split by lane as above: lanes[k] = sum over i % 2 == k of
/// 1/2 e_i' S^-1 e_i in index order (exact_cost_term_nominal, the reference at degenerate points).
/// The cost is lanes[0] + lanes[1]. deflection_mm: tool.deflection_mm(obs[i].force_N), required.
void exact_costs_iso_pairs(const Observation* obs, const Vec2* q, const Feature* features, const double* deflection_mm,
                           size_t n, const StateFrame& x, const ToolModel& tool, const Mat2& S_inv, double lanes[2]);

}  // namespace sram
