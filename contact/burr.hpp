// Burrs along the edge (issue 12): material outside the nominal edge, which the tool removes as it
// passes. The edge is parameterised by arc length s along the outline (mm, [0, perimeter)); the
// burr profile holds the remaining height h(s) >= 0 (mm, outward from the nominal edge) in cells
// of cell_mm. A tool whose interference with the nominal edge is delta (mm, < 0: a gap) at s
// meets material of depth delta + h(s): the contact force is k_t (delta + h)+ / 1000 (N), so a
// burr shows as a force spike.
// Cutting model (removal-rate limited): while the tool presses into burr material the height at s
// drops by min(delta + h, h, kappa f_n dt) per step, kappa = removal_mm_per_N_s (how deep a cut
// one newton of normal force makes per second); the tool never cuts below the nominal edge.
// Burr volume per unit thickness is the area sum h cell_mm (mm^2).
#pragma once

#include <random>
#include <vector>

namespace sram {

struct BurrDistribution {
  double density = 0.2;            // fraction of the edge length covered by burrs
  double height_min_mm = 0.1, height_max_mm = 0.5;   // uniform per burr (peak height)
  double length_min_mm = 2.0, length_max_mm = 10.0;  // uniform per burr
};

struct BurrConfig {
  double cell_mm = 0.1;
  double removal_mm_per_N_s = 0.2;  // kappa
};

class BurrProfile {
 public:
  /// A clean edge of `perimeter_mm`.
  BurrProfile(double perimeter_mm, BurrConfig config = {});
  /// Adds one burr: a half-sine bump of peak `height_mm` over [start, start + length) (wraps).
  void add_burr(double start_mm, double length_mm, double height_mm);
  /// Burrs drawn from the distribution until `density` of the edge is covered (non-overlapping
  /// starts drawn uniformly; deterministic for a given rng state).
  void add_random(const BurrDistribution& d, std::mt19937_64& rng);

  /// Remaining height at s (mm).
  double height_mm(double s_mm) const;
  /// Contact depth delta + h(s) clipped at 0 (mm), delta the interference with the nominal edge.
  double depth_mm(double s_mm, double interference_mm) const;
  /// One step of the tool at s with nominal-edge interference delta and normal force f: removes
  /// burr material as the cutting model allows. Returns the height removed (mm).
  double cut(double s_mm, double interference_mm, double normal_force_N, double dt_s);

  double volume_mm2() const;          // remaining
  double initial_volume_mm2() const;  // as made
  /// Fraction of the initial burr volume removed (1 with no burrs).
  double removed_fraction() const;
  double max_height_mm() const;
  const std::vector<double>& heights_mm() const { return h_; }
  const std::vector<double>& initial_heights_mm() const { return h0_; }
  double cell_mm() const { return config_.cell_mm; }
  double perimeter_mm() const { return perimeter_; }

 private:
  size_t cell(double s_mm) const;
  double perimeter_;
  BurrConfig config_;
  std::vector<double> h_, h0_;
};

/// Tool wear: radius lost after machining `machined_mm` of edge and removing `removed_mm2` of burr
/// area: wear_mm_per_m * machined_mm / 1000 + wear_mm_per_mm2 * removed_mm2 (mm).
double tool_wear_mm(double machined_mm, double removed_mm2, double wear_mm_per_m, double wear_mm_per_mm2 = 0.0);

/// Hertz-like (nonlinear) normal force, f = f_ref (delta / delta_ref)^1.5 with f_ref = k delta_ref
/// / 1000: the linear spring's force at delta_ref, stiffer beyond, softer below. N, mm, N/m.
double hertz_force_N(double interference_mm, double stiffness_N_per_m, double reference_interference_mm);

}  // namespace sram
