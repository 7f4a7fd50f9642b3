// The observations file of `sram estimate` (contract: OBS.csv): header x_mm,y_mm,nx,ny,force_N,
// optionally led by t_s; one contact per row: tool centre p_t (mm) and unit path normal u_n
// (towards the part edge) in the nominal part frame, measured normal force f (N).
// Lines starting with '#' and blank lines are skipped; CRLF or LF.
#pragma once

#include <string>
#include <vector>

#include "registration/observation.hpp"

namespace sram::app {

/// Parses the text of an observations file; `name` (the file) is used in errors, which name the
/// line: wrong header, too few / too many columns, a non-numeric or non-finite value, a normal
/// whose length is off 1 by more than 1e-3, a negative force, or no observation at all.
/// Normals are returned normalised to unit length.
std::vector<Observation> read_observations_csv(const std::string& text, const std::string& name);

}  // namespace sram::app
