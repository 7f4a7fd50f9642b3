// ABB EGM driver on the PC side: the robot controller sends an EgmRobot every cycle (4 ms) to
// robot.port; the receive thread answers each accepted one at once with an EgmSensor whose
// planned pose is the newest command written by the loop (or, before any command, the robot's
// own feedback pose, so a probe never moves the robot). Feedback goes to the loop through a
// lock-free slot; duplicated, out-of-order and malformed messages are dropped and counted, replies
// later than late_reply_ms after their EgmRobot are counted as late.
#pragma once

#include <atomic>
#include <string>
#include <thread>

#include "control/runtime/latest_value.hpp"
#include "contact/devices/sequence.hpp"
#include "contact/devices/udp_socket.hpp"
#include "control/devices/egm_codec.hpp"
#include "control/devices/robot.hpp"

namespace sram {

struct EgmConfig {
  std::string address = "192.168.125.1";  // the controller; datagrams from elsewhere are dropped
  int port = 6510;                        // the PC's UDP port the controller sends to
  std::string local_address = "0.0.0.0"; // where the PC binds that port
  int timeout_ms = 100;                   // open(): first EgmRobot; the loop: robot silent
  double cycle_ms = 4;
  double late_reply_ms = 2;               // a reply later than this after its EgmRobot is late
  int fifo_priority = 0;                  // the receive thread's SCHED_FIFO priority when permitted (0: normal)
};

class EgmDriver final : public Robot {
 public:
  explicit EgmDriver(EgmConfig config);
  ~EgmDriver() override;

  /// Binds the port and waits for the first valid EgmRobot. False with `error` and `key`
  /// (address, port, timeout_ms) otherwise.
  bool open(std::string& error, std::string& key) { return bind(error, key) && wait_first(error, key); }
  /// The two halves of open(): bind (port 0: the OS chooses, see local_port()), then wait.
  bool bind(std::string& error, std::string& key);
  bool wait_first(std::string& error, std::string& key);
  void close();

  bool read(RobotPose& feedback) override;
  void write(const RobotPose& command) override;
  int64_t last_feedback_ns() const override { return last_ns_.load(std::memory_order_acquire); }
  RobotCounters counters() const override;
  std::string name() const override;
  int local_port() const { return socket_.local_port(); }
  /// Fault injection (tests): every reply is held back this long before it is sent, as on a PC
  /// too busy to answer in time (each then counts as late when above late_reply_ms). 0: none.
  void delay_replies_ms(double ms) { reply_delay_ms_.store(ms, std::memory_order_relaxed); }

 private:
  void receive_loop();
  void handle(const uint8_t* data, long n, const sockaddr_in& from);

  EgmConfig config_;
  UdpSocket socket_;
  sockaddr_in controller_{};
  std::thread thread_;
  std::atomic<bool> stop_{false};
  LatestValue<RobotPose> feedback_slot_;
  LatestValue<RobotPose> command_slot_;
  // receive thread only
  SequenceTracker tracker_;
  bool has_command_ = false;
  RobotPose command_;
  uint32_t reply_seq_ = 0;
  std::atomic<int64_t> last_ns_{0};
  std::atomic<double> reply_delay_ms_{0};
  std::atomic<uint64_t> received_{0}, dropped_{0}, replies_{0}, late_{0}, lost_{0};
};

}  // namespace sram
