// Loading a part outline from a DXF file: reads the file, parses it (registration/dxf), chains
// the pieces into parts (registration/loops). Every error names the file.
#pragma once

#include <string>
#include <vector>

#include "registration/dxf.hpp"
#include "registration/geometry.hpp"
#include "registration/loops.hpp"

namespace sram::app {

/// Endpoints closer than this are joined (mm). Real CAD files gap by far less; the error for an
/// open contour tells the gap so a larger --tolerance can be chosen knowingly.
constexpr double kDefaultToleranceMm = 0.01;

/// The file's text; InputError naming the file if it cannot be read.
std::string read_text_file(const std::string& path);

/// The drawing and what was found in it, for `sram parts`.
struct LoadedDrawing {
  DxfDrawing drawing;
  PartsFound found;
};
LoadedDrawing load_drawing(const std::string& dxf_path, double tolerance_mm = kDefaultToleranceMm);

/// Part `index` (0 = largest; -1 = the largest). Errors: unreadable file, bad DXF, index out of
/// range (names part.index and how many parts there are), or the selected part touched by an
/// open contour. Warnings (ignored entities and open chains elsewhere) are appended to *warnings.
Part load_part(const std::string& dxf_path, int index, std::vector<std::string>* warnings = nullptr,
               double tolerance_mm = kDefaultToleranceMm);

/// Every part, largest first; an open contour touching any of them is an error.
std::vector<Part> load_parts(const std::string& dxf_path, std::vector<std::string>* warnings = nullptr,
                             double tolerance_mm = kDefaultToleranceMm);

}  // namespace sram::app
