// A simulated ATI Net F/T on 127.0.0.1 that speaks the real protocols: RDT over UDP (start, stop,
// software bias, threshold-latch reset) and netftapi2.xml over HTTP (cpp-httplib server). The
// wrench comes from a callback (the contact physics against the true part). Faults are injected
// on request: a status word, sequence gaps, malformed / short / long / empty / duplicated /
// out-of-order datagrams, silence. Both ports are chosen by the OS (port 0).
#pragma once

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "contact/devices/netft_rdt.hpp"
#include "contact/devices/udp_socket.hpp"

namespace httplib { class Server; }

namespace sram {

struct Wrench {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();
};

/// The load on the sensor (sensor frame) at steady-clock time t_ns. Called on the peer's thread.
using WrenchSource = std::function<Wrench(int64_t t_ns)>;

struct NetFtSimConfig {
  std::string address = "127.0.0.1";
  int port = 0;                    // RDT; 0: chosen by the OS
  int http_port = 0;               // netftapi2.xml; 0: chosen by the OS, -1: no HTTP server
  double rate_hz = 1000;           // RDT output rate
  double counts_per_force = 1e6;
  double counts_per_torque = 1e6;
  std::string http_body;           // served instead of netftapi2.xml when set (tests: another protocol)
  int fifo_priority = 0;           // the RDT thread's SCHED_FIFO priority when permitted (simulated hardware)
};

enum class NetFtFault {
  kGap,          // skip one rdt_sequence number (a lost record)
  kShort,        // an extra 20-byte datagram
  kLong,         // an extra 48-byte datagram
  kEmpty,        // an extra 0-byte datagram
  kDuplicate,    // the record sent twice
  kOutOfOrder,   // the previous record sent again after the current one
  kCount
};

class NetFtSim {
 public:
  explicit NetFtSim(NetFtSimConfig config, WrenchSource source = nullptr);
  ~NetFtSim();
  bool start(std::string& error);
  void stop();

  int port() const { return port_; }
  int http_port() const { return http_port_; }
  const NetFtSimConfig& config() const { return config_; }

  /// Queues `n` occurrences of a fault for the next records (one per record).
  void inject(NetFtFault fault, int n = 1);
  /// Status word of every record from now on (latched by the device until 0x0041 or set to 0).
  void set_status(uint32_t status) { status_.store(status); }
  /// Stops sending records (still answers requests) while true.
  void set_silent(bool silent) { silent_.store(silent); }
  uint64_t records_sent() const { return sent_.load(); }
  uint64_t requests() const { return requests_.load(); }
  uint64_t bias_requests() const { return bias_requests_.load(); }
  bool streaming() const { return streaming_.load(); }

 private:
  void run();
  void handle_request(const uint8_t* data, long n, const sockaddr_in& from, const std::array<int32_t, 6>& raw);
  std::array<int32_t, 6> raw_counts(int64_t t_ns) const;

  NetFtSimConfig config_;
  WrenchSource source_;
  UdpSocket socket_;
  int port_ = 0, http_port_ = -1;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_, http_thread_;
  std::atomic<bool> stop_{false}, silent_{false}, streaming_{false};
  std::atomic<uint32_t> status_{0};
  std::array<std::atomic<int>, static_cast<int>(NetFtFault::kCount)> pending_{};
  std::atomic<uint64_t> sent_{0}, requests_{0}, bias_requests_{0};
  // peer thread only
  sockaddr_in client_{};
  uint32_t remaining_ = 0;         // records left to send (0 with infinite = true)
  bool infinite_ = false;
  std::array<int32_t, 6> bias_{};
  uint32_t rdt_seq_ = 0, ft_seq_ = 0;
};

}  // namespace sram
