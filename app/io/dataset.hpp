// Image+force datasets (EuRoC/ASL-style layout of the contract): `sram simulate --record` writes
// them, `sram evaluate` reads them (app/dataset_reader.hpp).
//
// What a recorded simulation contains (one row per controller step, time stamps in ns):
//  - ft0: the force ON THE TOOL from the part, table frame: F = -(f + noise) u + c t, with
//    u = R_nom u_n the planned path normal in the table frame, f the contact force, noise the
//    spindle and white sensor noise, and a tangential cutting force c = 0.3 f along t, the unit
//    vector orthogonal to u pointing against the feed. So -F . u = f + noise exactly, the force the
//    live run's point accumulator was given. fz and the torques are 0.
//  - robot0: the tool centre the robot reports (robot.position_noise_mm on the actual one, as the
//    live run's estimator sees it), table frame (z = 0, tool axis vertical: q = 1).
//  - path: the planned path point and normal u_n, nominal part frame (what the estimator's
//    observations carry), then the commanded (SRAM-corrected) point and normal as extra columns
//    cmd_x [mm], cmd_y [mm], cmd_nx, cmd_ny.
//  - cam0: one image at the first stamp, rendered as the vision seed of the live run renders it
//    (the true part, the scenario's camera, render seed = scenario seed), PNG.
//  - groundtruth: truth.rho at the SRAM rate.
//  - dataset.yaml: the scenario with part.dxf -> part.dxf (a copy of the drawing) and
//    camera.file -> cam0/sensor.yaml.
#pragma once

#include <string>

#include "app/sim/simulate.hpp"

namespace sram::app {

/// Writes the SRAM run of the report as a dataset into `dir` (re-running it deterministically
/// with a recorder at the controller rate). Throws InputError naming the file it cannot write.
void record_dataset(const SimulationReport& report, const std::string& dir);


}  // namespace sram::app
