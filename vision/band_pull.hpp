// How far a band next to a blurred edge moves the edge detector's half-level crossing. The
// detector (edge_points) reads the levels at both ends of its window, about e from the edge, and
// takes the crossing half-way between them; a band of width p at a level of its own beside the
// edge pulls that crossing towards the band, and once the band reaches past e the detector reads
// the band as the level beyond the edge and the pull is gone. Same unit for p, s, e, B and the
// results (mm on the table in pose_fit).
#pragma once

#include <cmath>

namespace sram {

/// The standard normal's distribution function.
inline double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

/// The share of the far end's reading that a band of width p covers under a blur of sigma s:
/// Phi(e/s) - Phi((e - p)/s) (Phi = normal_cdf); 0 for p << e, 1 for p >> e.
inline double band_window(double p, double s, double e) { return normal_cdf(e / s) - normal_cdf((e - p) / s); }

/// Outward shift, per unit of the band's level share beta, of a silhouette's half-level crossing
/// on a wall that faces the camera (back light). Outward from the foot (the silhouette's bound)
/// lies the table, level T; inward a band of width p (the wall, level W), then the top face,
/// level D; beta = (D - W) / (T - D). Linear in beta (the walls are dark like the top, beta ~
/// 0.04), the crossing moves outward by
///   beta * s / phi(0) * [1/2 - Phi(-p/s) - band_window(p, s, e) / 2]
/// (phi the standard normal's density): beta p for p << s, saturating at 1.25 beta s, and back to
/// 0 once the band reaches past e. s <= 0: beta p (no blur known).
inline double band_pull(double p, double s, double e) {
  if (!(s > 0)) return p;
  const double phi0 = 1.0 / std::sqrt(2.0 * M_PI);
  return s / phi0 * (0.5 - normal_cdf(-p / s) - 0.5 * band_window(p, s, e));
}

/// The same for a bright face's lit wall band (front light), per unit of the band's share b =
/// (wall - table) / (top - table), which is not small (0.2-0.3): B tanh(p / B) (B about 1.8 blur
/// sigmas, fitted to the half-level crossing's saturation at that share), less the saturated
/// pull B times the far end's share band_window(p, s, e). B <= 0: p; s <= 0: no window.
inline double lit_band_pull(double p, double B, double s, double e) {
  if (!(B > 0)) return p;
  const double saturating = B * std::tanh(p / B);
  return s > 0 ? saturating - B * band_window(p, s, e) : saturating;
}

}  // namespace sram
