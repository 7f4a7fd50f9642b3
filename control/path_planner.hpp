// The contouring path (paper Fig. 3): the tool-centre path around a part's outer loop at a fixed
// distance, sampled at the controller rate, with normals u_n pointing from the tool centre to
// the part edge. Units: mm, s.
//
// Geometry: the path is the outer level set {q : distance(q, outline) = offset} of a CCW loop
// (part on the left, tool on the right, outside). It is built from the raw offsets of the
// primitives (segments shifted along their outward normal, arcs with radius r + offset when
// convex and r - offset when concave), arcs of radius offset about convex vertices (u_n points at
// the vertex), and then trimmed: every part of a raw offset that is closer than offset to some
// other part of the outline is cut away (found by sampling and bisection on the exact distance),
// so the offsets of neighbours at concave vertices, and around concave arcs tighter than the tool
// (r <= offset: that arc is left untouched), join at their intersection, and the path never cuts
// into the part. On each remaining piece u_n comes from the piece's own generating feature (at a
// join both are at the same distance; the piece's geometry decides).
//
// When the tool cannot follow (InputError, naming the feature and its DXF line):
//  - a straight segment or convex arc longer than min_feature_mm is nowhere touched by the path
//    AND some point of it is more than max_uncut_depth_mm (default: one tool radius, the offset)
//    clear of the tool: it lies in a notch, slot or gap narrower than the tool diameter;
//  - the trimmed offset does not close into one curve (the same cause, elsewhere).
// Not errors: concave vertices and concave arcs tighter than the tool (a round tool always leaves
// them), and short or shallow features in an inside corner, e.g. a 2 mm step whose 1.5 mm ledge the
// tool passes over (common in real drawings; the tool leaves less than its radius there).
// Warnings (OffsetPath::unreached): every outline piece longer than min_feature_mm that the path
// never touches and that the tool passes more than warn_uncut_depth_mm clear of (a notch or bite
// the tool bridges, a concave arc tighter than the tool, a ledge it passes over), as the stretch
// of the outline where it stays that far clear. A sharp inside corner between two touched pieces
// is not reported (every round tool leaves one).
#pragma once

#include <string>
#include <vector>

#include "registration/geometry.hpp"

namespace sram {

struct PathSample {
  double t_s = 0.0;
  Vec2 p = Vec2::Zero();     // tool centre
  Vec2 u_n = Vec2::UnitX();  // unit, tool centre -> part edge
  bool lead_in = false;
  double s_mm = 0.0;         // arc length travelled along the planned path (lead-in included)
};

struct PlannerConfig {
  double offset_mm = 0.0;           // r_t - 1000 f_d / k_t (the caller computes it)
  double feed_mm_per_s = 20.0;
  double rate_hz = 1000.0;
  double lead_in_mm = 8.0;          // approach along u_n from offset + lead_in to the start
  double overlap_mm = 30.0;         // path beyond one full lap
  double start_fraction = 0.0;      // [0, 1) of the lap length of the tool path: where to start
  double min_feature_mm = 0.5;      // shorter segments / convex arcs may be left unreached
  double max_uncut_depth_mm = 0.0;  // unreached features may lie this far from the tool (0: offset)
  double warn_uncut_depth_mm = 0.5; // untouched features this far from the tool are reported
};

/// One piece of the offset curve and how its normal is found.
struct OffsetPiece {
  enum class Normal { Constant, ToCentre, FromCentre };
  Primitive curve;                  // the tool-centre curve (segment or arc)
  Normal normal = Normal::Constant;
  Vec2 u_n = Vec2::UnitX();         // Constant: the normal
  int source = -1;                  // outline primitive it offsets (a vertex arc: the one ending there)
  bool vertex = false;              // an arc about the vertex at the end of `source`
};

/// A stretch of the outline the tool cannot reach (see the header comment).
struct UnreachedStretch {
  int primitive = -1;         // first outline piece of the stretch
  int dxf_line = 0;           // line of its DXF entity (0: not from a file)
  double from_mm = 0.0;       // arc length along the outline (loop order, from the start point of
  double to_mm = 0.0;         //   piece 0) where the stretch begins and ends
  Vec2 from = Vec2::Zero();   // its end points, part frame
  Vec2 to = Vec2::Zero();
  double depth_mm = 0.0;      // how far the tool stays clear of it at most (material left)
};

struct OffsetPath {
  std::vector<OffsetPiece> pieces;  // in order, end of each = start of the next (to 1e-9 mm)
  double length_mm = 0.0;
  std::vector<UnreachedStretch> unreached;  // in outline order
};

/// One line for the user: where (DXF line, mm along the outline, coordinates) and how deep.
std::string describe(const UnreachedStretch& u, double tool_diameter_mm);

/// > 0 outside the loop, < 0 inside, |.| = exact distance to the outline. mm.
double signed_distance(const Loop& outer, const Vec2& q);

/// The closed tool-centre curve at `offset_mm` outside `outer` (see the header comment).
OffsetPath offset_path(const Loop& outer, double offset_mm, double min_feature_mm = 0.5,
                       double max_uncut_depth_mm = 0.0, double warn_uncut_depth_mm = 0.5);

/// Point and unit normal u_n of a piece at arc length `s_mm` from its start.
void evaluate(const OffsetPiece& piece, double s_mm, Vec2* p, Vec2* u_n);

/// The sampled path: lead-in, a full lap from the start point, then overlap_mm more; one sample
/// every 1 / rate_hz s, feed / rate_hz mm apart along the path. Throws InputError on bad config
/// or an outline the tool cannot follow.
std::vector<PathSample> plan_path(const Loop& outer, const PlannerConfig& c);

}  // namespace sram
