// What `sram parts` says about a drawing, as JSON: the command line prints it (--json) or a table
// from it, and the operator app shows it next to the part's outline. One function for both.
#pragma once

#include <nlohmann/json.hpp>

#include "app/io/part_loader.hpp"

namespace sram::app {

/// {insunits, mm_per_unit, entities, parts: [{index, primitives, holes, bbox_min_mm, bbox_max_mm,
/// perimeter_mm, area_mm2 (enclosed by the outer loop), net_area_mm2, closed, problems}], warnings}.
nlohmann::json drawing_json(const LoadedDrawing& d);

}  // namespace sram::app
