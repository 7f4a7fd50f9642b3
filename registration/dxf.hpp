// ASCII DXF reader (R12 .. R2018) for planar part outlines. Takes the file's text, returns exact
// primitives in mm; the caller (app/) reads the file.
//
// Read from the ENTITIES section (model space only): LINE, ARC, CIRCLE, LWPOLYLINE and
// POLYLINE/VERTEX/SEQEND (bulges become exact arcs: bulge = tan(sweep/4), > 0 counter-clockwise),
// ELLIPSE and SPLINE (NURBS from control points, knots and weights) as polylines with a chord
// error <= 1 um. Entities that are not outline geometry (TEXT, MTEXT, DIMENSION, POINT, HATCH,
// VIEWPORT, ...) are counted and ignored; INSERT (block references) is ignored with a warning:
// blocks are not expanded. Entities must lie in the xy plane (extrusion +z or -z).
// $INSUNITS: 0 or absent = mm, 1 inch, 4 mm, 5 cm, 6 m; any other value is refused.
// Errors throw sram::InputError("name:line: what").
#pragma once

#include <map>
#include <string>
#include <vector>

#include "registration/geometry.hpp"

namespace sram {

struct DxfDrawing {
  std::vector<Primitive> primitives;       // in mm; source_line = line of the entity's "0" code
  std::vector<std::string> layers;         // layer of each primitive (same index)
  std::vector<std::string> entity_types;   // DXF entity type each primitive came from ("LINE", ...)
  std::map<std::string, int> entity_counts;  // every entity type seen in model-space ENTITIES
  int paper_space_entities = 0;            // entities with group 67 = 1, not read
  std::vector<std::string> warnings;       // dropped or ignored entities, naming type and line
  int insunits = 0;                        // $INSUNITS as read (0 when absent)
  double mm_per_unit = 1.0;                // scale applied to the drawing's coordinates
};

/// Parses DXF text; `name_for_errors` (usually the file path) starts every error message.
DxfDrawing parse_dxf(const std::string& text, const std::string& name_for_errors);

}  // namespace sram
