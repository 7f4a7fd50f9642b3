// A six-axis force/torque sensor as the control loop sees it: read the newest sample once per
// cycle, never block. Implementations: the simulated twin (in-process contact physics) and the
// ATI Net F/T Raw Data Transfer driver (UDP). Units: N, N m, ns.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace sram {

/// One force/torque sample, already converted from counts and rotated into the tool frame by the
/// cell's sensor-to-tool transform.
struct ForceSample {
  int64_t stamp_ns = 0;                 // when the PC received it (steady clock) or virtual time
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();
  uint32_t status = 0;                  // device status word; non-zero is a fault
  uint32_t sequence = 0;                // rdt_sequence (or a running count in simulation)
};

/// Counters a driver keeps; every lost or dropped sample is counted, never silent.
struct ForceSensorCounters {
  uint64_t received = 0;    // samples accepted
  uint64_t lost = 0;        // gaps in the device's sequence numbers
  uint64_t dropped = 0;     // datagrams refused: wrong size, out of order, duplicated
  uint64_t faults = 0;      // samples with a non-zero status
};

class ForceSensor {
 public:
  virtual ~ForceSensor() = default;
  /// Newest sample received since the previous call; false when there is none. Never blocks.
  virtual bool read(ForceSample& out) = 0;
  /// Software bias (tare): subsequent samples are relative to the current load.
  virtual void tare() = 0;
  virtual ForceSensorCounters counters() const = 0;
  virtual std::string name() const = 0;   // "sim", "netft 127.0.0.1:49152", ...
};

}  // namespace sram
