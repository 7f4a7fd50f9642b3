// The part as it was cut (issue 12), for the simulated world: the drawing's outer loop with a
// uniform tolerance offset and one feature that differs from the drawing. Nominal part frame, mm.
//
//  - feature offset: primitive `feature` of the loop (its index in the outer loop, as `sram parts`
//    and the unreachable report number them) moved outward by feature_offset_mm (< 0: inward): a
//    segment shifted along its outward normal, an arc keeping its centre with radius + d when
//    convex and radius - d when concave (a fillet of another radius, a hole edge further out).
//    Short connector segments along the normals join it to its unchanged neighbours, so the loop
//    stays closed and the feature stands proud of them by exactly d (a step of d at each end).
//  - uniform offset: then the whole outline is moved outward by offset_mm >= 0 as the exact outer
//    level set {q : distance(q, outline) = offset} (control/path_planner's offset_path: convex
//    vertices become arcs of radius offset), the oversize of a part cut with too small a kerf.
// The distance from every point of the nominal outline (away from the feature) to the as-made one
// is offset_mm; on the feature it is offset_mm + feature_offset_mm (tests check both).
#pragma once

#include "registration/geometry.hpp"

namespace sram {

struct AsMadeConfig {
  double offset_mm = 0.0;          // uniform, outward, >= 0
  int feature = -1;                // primitive index in the outer loop (-1: none)
  double feature_offset_mm = 0.0;  // that primitive's own offset, outward > 0
};

/// The as-made outer loop (counter-clockwise). Throws InputError for a feature index outside the
/// loop, a negative uniform offset, or an arc the offset would turn inside out.
Loop as_made_outline(const Loop& nominal, const AsMadeConfig& c);

}  // namespace sram
