// ATI Net F/T driver (RDT over UDP): a receive thread decodes every datagram, keeps the counters
// and publishes the newest sample, converted to N / N m and into the tool frame, through a
// lock-free slot; read() never blocks. Counts per unit come from the configuration or from the
// sensor's netftapi2.xml over HTTP. Bias (tare) is the device's own software-bias command.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "contact/devices/force_sensor.hpp"
#include "control/runtime/latest_value.hpp"
#include "contact/devices/netft_rdt.hpp"
#include "contact/devices/udp_socket.hpp"

namespace sram {

struct NetFtConfig {
  std::string address = "192.168.1.1";   // the sensor (ATI's factory default)
  int port = rdt::kDevicePort;
  int http_port = 80;                    // for netftapi2.xml when the counts are not given
  double counts_per_force = 0;           // counts per N; 0: read cfgcpf from netftapi2.xml
  double counts_per_torque = 0;          // counts per N m; 0: read cfgcpt
  // Sensor frame to tool frame: x_tool = R x_sensor + origin_mm (the sensor origin in the tool
  // frame). Force F_tool = R F_s; torque about the tool origin T = R T_s + origin x F_tool.
  Eigen::Matrix3d sensor_to_tool_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d sensor_origin_in_tool_mm = Eigen::Vector3d::Zero();
  int timeout_ms = 500;                  // first record, HTTP
  int fifo_priority = 0;                 // the receive thread's SCHED_FIFO priority when permitted (0: normal)
  std::string local_address = "0.0.0.0"; // where the PC binds (port chosen by the OS)
};

/// Wrench of one record in the tool frame.
void rdt_to_tool(const rdt::Record& r, const NetFtConfig& c, Eigen::Vector3d& force_N, Eigen::Vector3d& torque_Nm);

class NetFtDriver final : public ForceSensor {
 public:
  explicit NetFtDriver(NetFtConfig config);
  ~NetFtDriver() override;

  /// Resolves the address, reads the counts (HTTP) when needed, starts streaming and waits for
  /// the first record. False with `error` and `key` (the NetFtConfig field at fault:
  /// address, port, http_port, counts_per_force, timeout_ms) otherwise.
  bool open(std::string& error, std::string& key);
  /// Sends the stop command and ends the receive thread.
  void close();

  bool read(ForceSample& out) override;
  void tare() override;
  ForceSensorCounters counters() const override;
  std::string name() const override;
  int64_t last_sample_ns() const { return last_ns_.load(std::memory_order_acquire); }
  const NetFtConfig& config() const { return config_; }

 private:
  void receive_loop();
  void accept(const rdt::Record& r);

  NetFtConfig config_;
  UdpSocket socket_;
  sockaddr_in device_{};
  std::thread thread_;
  std::atomic<bool> stop_{false};
  LatestValue<ForceSample> slot_;
  SequenceTracker tracker_;   // receive thread only
  std::atomic<int64_t> last_ns_{0};
  std::atomic<uint64_t> received_{0}, lost_{0}, dropped_{0}, faults_{0};
};

/// GET http://host:port/netftapi2.xml (cpp-httplib), false with `error` naming the URL.
bool fetch_netftapi2(const std::string& host, int port, int timeout_ms, std::string& body, std::string& error);

}  // namespace sram
