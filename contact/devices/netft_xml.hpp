// The Net F/T's configuration page netftapi2.xml (served over HTTP by the sensor): counts per
// force unit (cfgcpf), counts per torque unit (cfgcpt) and the unit names (scfgfu, scfgtu).
#pragma once

#include <string>

namespace sram {

struct NetFtCalibration {
  double counts_per_force = 0;    // counts per N (after unit check)
  double counts_per_torque = 0;   // counts per N m
  std::string force_unit, torque_unit;
};

/// Parses the XML (libxml2). False with `error` naming the element when the document is not XML,
/// an element is missing or not a positive number, or the units are not N / Nm (a sensor
/// configured for lbf or N-mm must be set to SI, or its counts given in the cell file).
bool parse_netftapi2(const std::string& xml, NetFtCalibration& out, std::string& error);

/// A netftapi2.xml like the sensor's, for the simulated peer.
std::string make_netftapi2(double counts_per_force, double counts_per_torque);

}  // namespace sram
