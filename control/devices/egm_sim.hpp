// A simulated ABB robot controller speaking EGM on 127.0.0.1: every cycle (4 ms) it moves its
// tool a first-order step of time constant lag_cycles cycles towards the newest planned pose it
// was sent, then sends an EgmRobot (feedback = where the tool is, planned = where it heads) to the
// PC's port; it reads the EgmSensor answers in between. Faults on request: silence, malformed,
// truncated, over-long, duplicated and out-of-order messages.
#pragma once

#include <array>
#include <atomic>
#include <mutex>
#include <random>
#include <string>
#include <thread>

#include "contact/devices/udp_socket.hpp"
#include "control/devices/egm_codec.hpp"

namespace sram {

struct EgmSimConfig {
  std::string address = "127.0.0.1";   // the controller's own socket (port chosen by the OS)
  std::string pc_address = "127.0.0.1";
  int pc_port = 0;                      // where the EGM driver listens (must be set)
  double cycle_ms = 4;
  double lag_cycles = 3;                // first-order tracking time constant, in cycles
  egm::Pose start;                      // where the tool is at power-on
  double feedback_noise_mm = 0;         // std of the reported x and y (the paper's S_i); 0: exact
  unsigned noise_seed = 1;
  int fifo_priority = 0;                // the peer thread's SCHED_FIFO priority when permitted (simulated hardware)
};

enum class EgmFault {
  kMalformed,    // an extra datagram of bytes that are not protobuf
  kTruncated,    // an extra datagram: the first half of the message
  kLong,         // an extra datagram: the message followed by junk
  kEmpty,        // an extra 0-byte datagram
  kDuplicate,    // the message sent twice
  kOutOfOrder,   // the previous message sent again after the current one
  kCount
};

class EgmSim {
 public:
  explicit EgmSim(EgmSimConfig config);
  ~EgmSim();
  bool start(std::string& error);
  void stop();

  void inject(EgmFault fault, int n = 1);
  void set_silent(bool silent) { silent_.store(silent); }
  /// Where the simulated tool is now (for the contact physics of the simulated Net F/T).
  egm::Pose actual() const;
  /// The newest planned pose received from the PC.
  egm::Pose target() const;
  uint64_t sent() const { return sent_.load(); }
  uint64_t replies() const { return replies_.load(); }
  uint64_t bad_replies() const { return bad_replies_.load(); }
  int port() const { return socket_.local_port(); }

 private:
  void run();

  EgmSimConfig config_;
  UdpSocket socket_;
  sockaddr_in pc_{};
  std::thread thread_;
  std::atomic<bool> stop_{false}, silent_{false};
  std::array<std::atomic<int>, static_cast<int>(EgmFault::kCount)> pending_{};
  std::atomic<uint64_t> sent_{0}, replies_{0}, bad_replies_{0};
  mutable std::mutex mutex_;            // guards actual_ / target_ (peer thread vs. observers)
  egm::Pose actual_, target_;
  std::mt19937_64 rng_;                 // peer thread only
};

}  // namespace sram
