#include "app/report/parts_report.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace sram::app {

nlohmann::json drawing_json(const LoadedDrawing& d) {
  nlohmann::json j;
  j["insunits"] = d.drawing.insunits;
  j["mm_per_unit"] = d.drawing.mm_per_unit;
  j["entities"] = d.drawing.entity_counts;
  j["parts"] = nlohmann::json::array();
  for (size_t i = 0; i < d.found.parts.size(); ++i) {
    const Part& p = d.found.parts[i];
    const auto [lo, hi] = bounding_box(p.outer);
    double holes_area = 0.0;
    for (const Loop& h : p.holes) holes_area += std::abs(signed_area(h));
    nlohmann::json pj;
    pj["index"] = i;
    pj["primitives"] = p.outer.size();
    pj["holes"] = p.holes.size();
    pj["bbox_min_mm"] = {lo.x(), lo.y()};
    pj["bbox_max_mm"] = {hi.x(), hi.y()};
    pj["perimeter_mm"] = perimeter(p.outer);
    pj["area_mm2"] = signed_area(p.outer);  // enclosed by the outer loop
    pj["net_area_mm2"] = signed_area(p.outer) - holes_area;
    pj["closed"] = d.found.problems[i].empty();
    pj["problems"] = d.found.problems[i];
    j["parts"].push_back(pj);
  }
  std::vector<std::string> warnings = d.drawing.warnings;
  warnings.insert(warnings.end(), d.found.warnings.begin(), d.found.warnings.end());
  j["warnings"] = warnings;
  return j;
}

}  // namespace sram::app
