// Reading and validating an image+force dataset (layout: EuRoC/ASL style, see the README):
//   dataset.yaml, cam0/{sensor.yaml, data.csv, data/<ns>.png}, ft0/data.csv, robot0/data.csv,
//   path/data.csv and optionally groundtruth/data.csv.
// Everything is read and checked into memory first; any problem throws one InputError naming the
// file, the line and what is wrong, before anything is computed or written.
//
// Stream CSV files:
//  - '#' lines are comments, anywhere. The header is the first '#' line whose first column is
//    "timestamp" (EuRoC: "#timestamp [ns],fx [N],..."); a header without '#' is accepted too.
//  - Every expected column must be there, in order, with its unit in brackets ("x [mm]"; a
//    dimensionless column may have none, "[]", "[1]" or "[-]"). Extra trailing columns (in the
//    header and in the rows) are ignored.
//  - LF or CRLF line ends; blank lines are skipped.
//  - Time stamps are integers in ns, strictly increasing; values must be finite numbers.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/io/scenario.hpp"
#include "registration/geometry.hpp"
#include "vision/camera_model.hpp"

namespace sram::app {

/// An expected column: its name (compared case-insensitively) and its unit ("" = dimensionless).
struct ColumnSpec {
  std::string name, unit;
};

/// One stream: time stamps, the expected numeric columns (values[c][row]) and, when asked, one
/// text column (cam0's filename). line[row] is the 1-based line of the row in the file.
struct StreamTable {
  std::string file;
  std::vector<long long> t_ns;
  std::vector<int> line;
  std::vector<std::vector<double>> values;
  std::vector<std::string> text;
};

/// Parses the text of a stream CSV. `columns` are the expected columns after the time stamp;
/// with `text_column` the first of them is kept as text (not parsed as a number).
/// Throws InputError(located(file, line, what)) on any problem, including an empty stream.
StreamTable parse_stream_csv(const std::string& text, const std::string& file, const std::vector<ColumnSpec>& columns,
                             bool text_column = false);

/// The dataset in memory, in the units of its files (mm, deg, N, ns) and frames: ft0 and robot0
/// in the table frame, path (and groundtruth) in the nominal part frame.
struct Dataset {
  std::string dir;
  std::string name;                       // folder name
  Scenario scenario;                      // dataset.yaml
  Part part;                              // the part of dataset.yaml's part.dxf
  CameraModel camera;                     // cam0/sensor.yaml
  std::vector<long long> image_t_ns;      // cam0/data.csv
  std::vector<std::string> image_files;   // absolute paths, every one checked to exist
  cv::Mat first_image;                    // cam0's first image, decoded (CV_8UC1)
  StreamTable ft;                         // fx fy fz [N], tx ty tz [N m]
  StreamTable robot;                      // x y z [mm], qw qx qy qz
  StreamTable path;                       // x y [mm], nx ny (unit, normalised on reading)
  std::optional<StreamTable> groundtruth; // dx dy [mm], theta [deg], dr [mm]
};

/// The expected columns of each stream (after the time stamp).
const std::vector<ColumnSpec>& ft_columns();
const std::vector<ColumnSpec>& robot_columns();
const std::vector<ColumnSpec>& path_columns();
const std::vector<ColumnSpec>& groundtruth_columns();

/// Reads and validates every file of the dataset folder (see the header comment).
Dataset read_dataset(const std::string& dir);

}  // namespace sram::app
