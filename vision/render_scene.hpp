// A realistic simulated camera image of a sheet-metal part on the table, for the tests: the part
// drawn as a prism of its thickness (top face at z = t, visible side walls under perspective),
// specular front light or back light, the part's shadow, a textured uneven background, scratches
// and burrs, rough cut edges, clutter (some of it touching the part), defocus blur, lens
// distortion (the camera's own), vignetting, shot and read noise, and JPEG compression.
// Deterministic from `seed`. Geometry is exact: every surface's pixel coverage comes from exact
// scanline intervals (union of top face, foot print and wall quads), S scanlines per pixel row.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "registration/geometry.hpp"
#include "vision/camera_model.hpp"
#include "vision/pose_fit.hpp"  // mirrored()

namespace sram {

struct SceneOptions {
  enum class Light { Front, Back };
  Light light = Light::Front;
  double thickness_mm = 3.0;
  bool upside_down = false;          // the part lies mirrored (its drawing flipped about part-frame x)
  // Edges: a rough cut (Gaussian along-edge correlated offset) and dross burrs on the bottom edge.
  double edge_roughness_mm = 0.015;  // 1-sigma of the cut edge's normal offset
  double roughness_length_mm = 0.6;  // its correlation length along the edge
  int burrs = 6;                     // bumps on the foot edge
  double burr_height_mm = 0.25;      // up to this far out
  int scratches = 8;                 // bright/dark scratches across the top face
  // Clutter on the table: `clutter` objects, `touching` of them against the part.
  int clutter = 6;
  int touching = 2;
  // Optics and sensor.
  double defocus_px = 1.0;           // Gaussian sigma of the defocus blur
  double vignetting = 0.25;          // relative light loss at the image corners
  double full_well_e = 6000;         // electrons at grey level 255 (shot noise)
  double read_noise_e = 12;          // read noise, electrons
  int jpeg_quality = 90;             // 0: no compression
  int supersample = 64;              // scanlines per pixel row: a horizontal edge is placed to 1/128 px (8: 1/16 px, a bias the fits took for noise)
  unsigned seed = 1;
};

/// What the scene holds, for the tests' ground truth.
struct SceneTruth {
  double edge_sigma_mm = 0;          // the edge noise the renderer put on the outline (roughness)
  int touching = 0;                  // clutter objects placed touching the part
};

/// Image (CV_8UC1, camera size) of `part` with its part frame at `pose_table` (x_mm, y_mm,
/// theta_deg). With upside_down the part frame lies at the pose but the outline is mirrored
/// (y -> -y in the part frame), as a part turned over about its x axis.
cv::Mat render_scene(const Part& part, const Eigen::Vector3d& pose_table, const CameraModel& cam,
                     const SceneOptions& options, SceneTruth* truth = nullptr);

}  // namespace sram
