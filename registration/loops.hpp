// Chaining loose primitives (as read from a drawing, in any order and direction) into closed
// loops, and loops into parts (outer contour + holes).
//
// Endpoints closer than `tolerance_mm` are one vertex (clustered transitively); the pieces meeting
// there are snapped to the mean so each loop closes exactly (arcs keep centre and radius; their end
// point moves by at most the tolerance). A full circle is a loop by itself. Nesting depth by
// containment: even = outer contour of a part, odd = hole of the loop directly around it (an island
// in a hole is a new part). Outer loops are made counter-clockwise, holes clockwise. Parts are
// sorted by the area enclosed by their outer loop, largest first; Part index = position.
//
// Policy for extra geometry (construction lines, broken contours):
//  - a vertex where more than two pieces meet (T-junction, duplicate line) is an error;
//  - an open chain (dangling ends) that lies outside every part is ignored with a warning naming
//    its pieces, DXF lines and the gap at its ends;
//  - an open chain whose bounding box overlaps a part's bounding box makes that part unusable: its
//    problem is recorded per part (find_parts), build_parts throws for it, load_part throws only
//    if the selected part is affected;
//  - no closed loop at all: error naming the first open chain and its gap;
//  - a self-intersecting loop is an error naming the two crossing pieces and their DXF lines.
#pragma once

#include <string>
#include <vector>

#include "registration/geometry.hpp"

namespace sram {

struct PartsFound {
  std::vector<Part> parts;                          // largest first
  std::vector<std::vector<std::string>> problems;   // per part: open chains that touch it
  std::vector<std::string> warnings;                // ignored open chains, dropped tiny pieces
};

/// Chains and nests; throws sram::InputError (message without a file name: the caller prefixes
/// it) for branching vertices, self-intersections, or when nothing closes.
PartsFound find_parts(const std::vector<Primitive>& primitives, double tolerance_mm);

/// All parts; throws if any part is affected by an open chain (see find_parts for the rest).
std::vector<Part> build_parts(const std::vector<Primitive>& primitives, double tolerance_mm,
                              std::vector<std::string>* warnings = nullptr);

/// Positions where two pieces of a loop cross or overlap (adjacent pieces may share their common
/// vertex). Returns the first offending pair (i, j), or (-1, -1).
/// A sweep over the pieces' bounding boxes: O(n log n) for an outline.
std::pair<int, int> find_self_intersection(const Loop& loop, double tolerance_mm);
/// The same answer from every pair, O(n^2): the reference for tests.
std::pair<int, int> find_self_intersection_exhaustive(const Loop& loop, double tolerance_mm);

/// First pair (i, j) of a piece A[i] and a piece B[j] of two loops that touch or cross, or
/// (-1, -1). The same sweep over the pieces' bounding boxes: O((n + m) log(n + m)) for outlines.
std::pair<int, int> find_crossing(const Loop& A, const Loop& B);
/// The same answer from every pair, O(n m): the reference for tests.
std::pair<int, int> find_crossing_exhaustive(const Loop& A, const Loop& B);

/// "segment (DXF line 12)" / "arc (DXF line 40)", for messages.
std::string describe(const Primitive& p);

}  // namespace sram
