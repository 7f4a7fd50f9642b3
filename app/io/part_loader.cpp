#include "app/io/part_loader.hpp"

#include <fstream>
#include <sstream>

#include "registration/error.hpp"

namespace sram::app {
namespace {
bool d_paper(const DxfDrawing& d) { return d.paper_space_entities > 0; }
}  // namespace

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(located(path, 0, "cannot open file"));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(located(path, 0, "cannot read file"));
  return ss.str();
}

LoadedDrawing load_drawing(const std::string& path, double tolerance_mm) {
  LoadedDrawing out;
  out.drawing = parse_dxf(read_text_file(path), path);
  if (out.drawing.primitives.empty()) {
    std::string seen;
    for (const auto& [type, count] : out.drawing.entity_counts)
      seen += (seen.empty() ? "" : ", ") + std::to_string(count) + " " + type;
    throw InputError(located(path, 0, "no LINE, ARC, CIRCLE, polyline, ELLIPSE or SPLINE in model space" +
                                          (seen.empty() ? std::string(" (model space is empty)") : " (found: " + seen + ")") +
                                          (d_paper(out.drawing) ? "; " + std::to_string(out.drawing.paper_space_entities) +
                                                                      " paper-space entities ignored"
                                                                : std::string())));
  }
  try {
    out.found = find_parts(out.drawing.primitives, tolerance_mm);
  } catch (const InputError& e) {
    throw InputError(located(path, 0, e.what()));
  }
  return out;
}

Part load_part(const std::string& path, int index, std::vector<std::string>* warnings, double tolerance_mm) {
  LoadedDrawing d = load_drawing(path, tolerance_mm);
  const int n = static_cast<int>(d.found.parts.size());
  if (index == -1) index = 0;
  if (index < 0 || index >= n)
    throw InputError(located(path, 0, "part.index " + std::to_string(index) + " is out of range: the drawing has " +
                                          std::to_string(n) + " part(s), indices 0.." + std::to_string(n - 1)));
  if (!d.found.problems[index].empty())
    throw InputError(located(path, 0, "part " + std::to_string(index) + " is not closed: " + d.found.problems[index].front()));
  if (warnings) {
    warnings->insert(warnings->end(), d.drawing.warnings.begin(), d.drawing.warnings.end());
    for (const auto& w : d.found.warnings) warnings->push_back(located(path, 0, w));
    for (int i = 0; i < n; ++i)
      if (i != index && !d.found.problems[i].empty())
        warnings->push_back(located(path, 0, "part " + std::to_string(i) + " (not selected) is not closed: " +
                                                 d.found.problems[i].front()));
  }
  return d.found.parts[index];
}

std::vector<Part> load_parts(const std::string& path, std::vector<std::string>* warnings, double tolerance_mm) {
  LoadedDrawing d = load_drawing(path, tolerance_mm);
  for (size_t i = 0; i < d.found.parts.size(); ++i)
    if (!d.found.problems[i].empty())
      throw InputError(located(path, 0, "part " + std::to_string(i) + " is not closed: " + d.found.problems[i].front()));
  if (warnings) {
    warnings->insert(warnings->end(), d.drawing.warnings.begin(), d.drawing.warnings.end());
    for (const auto& w : d.found.warnings) warnings->push_back(located(path, 0, w));
  }
  return d.found.parts;
}

}  // namespace sram::app
