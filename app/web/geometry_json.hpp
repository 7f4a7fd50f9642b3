// JSON views of geometry for the browser: a drawing's parts (what `sram parts --json` prints plus
// each outline as polylines), and a located pose drawn over the camera image (outline, candidates
// and the covariance ellipse projected into the reduced image). mm, deg, px.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "registration/geometry.hpp"
#include "vision/camera_model.hpp"
#include "vision/locate.hpp"

namespace sram::web {

/// Loops of the part as polylines (outer first, then holes) in the part frame, ~1 mm apart.
nlohmann::json part_polylines(const Part& part);

/// The drawing's parts as `sram parts --json` lists them, each with "outline" polylines.
/// Throws InputError naming the file.
nlohmann::json parts_json(const std::string& dxf_path);

/// Adds pose, P, sigma, score, ambiguous, candidates, diagnostics, warnings and "overlay"
/// (pixel polylines in an image scaled by `scale`) of a locate result to `j`.
nlohmann::json merge_locate_json(nlohmann::json j, const LocateResult& r, const Part& part, const CameraModel& cam,
                                 double scale);

}  // namespace sram::web
