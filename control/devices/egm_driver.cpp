#include "control/devices/egm_driver.hpp"

#include "contact/devices/thread_priority.hpp"

#include <chrono>
#include <cmath>

#include "registration/monotonic_clock.hpp"

namespace sram {
EgmDriver::EgmDriver(EgmConfig config) : config_(std::move(config)) {}

EgmDriver::~EgmDriver() { close(); }

std::string EgmDriver::name() const { return "egm " + config_.address + " -> :" + std::to_string(config_.port); }

bool EgmDriver::bind(std::string& error, std::string& key) {
  close();
  key = "address";
  if (!resolve_ipv4(config_.address, 0, controller_, error)) return false;
  key = "timeout_ms";
  if (config_.timeout_ms <= 0 || !(config_.cycle_ms > 0)) {
    error = "timeout_ms and cycle_ms must be positive";
    return false;
  }
  key = "port";
  if (config_.port < 0 || config_.port > 65535) {
    error = "port " + std::to_string(config_.port) + " is not in 0..65535";
    return false;
  }
  if (!socket_.bind(config_.local_address, config_.port, error)) {
    if (errno == EADDRINUSE) error = "port " + std::to_string(config_.port) + " is in use on this PC (" + error + ")";
    return false;
  }
  tracker_.reset();
  has_command_ = false;
  return true;
}

bool EgmDriver::wait_first(std::string& error, std::string& key) {
  auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(config_.timeout_ms);
  uint8_t buf[2048];
  std::string why;
  for (;;) {
    int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                    deadline - std::chrono::steady_clock::now()).count());
    if (left <= 0) {
      key = "timeout_ms";
      error = "no EgmRobot message from " + config_.address + " on port " + std::to_string(config_.port) +
              " within " + std::to_string(config_.timeout_ms) + " ms (is EGM running on the controller, sending to this PC?)";
      socket_.close();
      return false;
    }
    sockaddr_in from{};
    long n = socket_.receive(buf, sizeof buf, left, &from);
    if (n == 0 || n == -1) continue;
    if (from.sin_addr.s_addr != controller_.sin_addr.s_addr) continue;   // someone else: not our controller
    egm::RobotMessage m;
    if (n < 0 || n > static_cast<long>(sizeof buf) || !egm::decode_robot(buf, static_cast<size_t>(n), m, &why)) {
      key = "port";
      error = "the peer " + endpoint_text(from) + " sends datagrams that are not EGM: " + why;
      socket_.close();
      return false;
    }
    handle(buf, n, from);
    break;
  }
  stop_ = false;
  thread_ = std::thread([this] {
    set_fifo_priority(config_.fifo_priority);
    receive_loop();
  });
  return true;
}

void EgmDriver::close() {
  if (thread_.joinable()) {
    stop_ = true;
    thread_.join();
  }
  socket_.close();
}

void EgmDriver::handle(const uint8_t* data, long n, const sockaddr_in& from) {
  int64_t t_rx = monotonic_ns();
  egm::RobotMessage m;
  if (from.sin_addr.s_addr != controller_.sin_addr.s_addr || n <= 0 || n > 2048 ||
      !egm::decode_robot(data, static_cast<size_t>(n), m)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  uint64_t lost = 0;
  if (tracker_.check(m.seqno, lost) != SequenceVerdict::kAccept) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  lost_.fetch_add(lost, std::memory_order_relaxed);
  RobotPose fb;
  fb.stamp_ns = t_rx;
  fb.position_mm = m.feedback.position_mm;
  fb.orientation = m.feedback.orientation;
  fb.sequence = m.seqno;
  feedback_slot_.write(fb);
  received_.fetch_add(1, std::memory_order_relaxed);
  last_ns_.store(t_rx, std::memory_order_release);

  bool fresh = false;
  const RobotPose& cmd = command_slot_.read(&fresh);
  if (fresh) {
    command_ = cmd;
    has_command_ = true;
  }
  egm::SensorMessage reply;
  reply.seqno = ++reply_seq_;
  reply.tm_ms = static_cast<uint32_t>(t_rx / 1000000);
  reply.planned.position_mm = has_command_ ? command_.position_mm : fb.position_mm;
  reply.planned.orientation = has_command_ ? command_.orientation : fb.orientation;
  std::string bytes = egm::encode_sensor(reply);
  const double delay_ms = reply_delay_ms_.load(std::memory_order_relaxed);
  if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(delay_ms));
  // The controller's address and the port it sent from: EGM answers to the sender.
  if (socket_.send_to(bytes.data(), bytes.size(), from)) replies_.fetch_add(1, std::memory_order_relaxed);
  if (monotonic_ns() - t_rx > static_cast<int64_t>(config_.late_reply_ms * 1e6)) late_.fetch_add(1, std::memory_order_relaxed);
}

void EgmDriver::receive_loop() {
  uint8_t buf[2048];
  while (!stop_.load(std::memory_order_relaxed)) {
    sockaddr_in from{};
    long n = socket_.receive(buf, sizeof buf, 20, &from);
    if (n == 0 || n == -1) continue;
    handle(buf, n, from);
  }
}

bool EgmDriver::read(RobotPose& feedback) {
  bool fresh = false;
  const RobotPose& f = feedback_slot_.read(&fresh);
  if (fresh) feedback = f;
  return fresh;
}

void EgmDriver::write(const RobotPose& command) { command_slot_.write(command); }

RobotCounters EgmDriver::counters() const {
  RobotCounters c;
  c.received = received_.load(std::memory_order_relaxed);
  c.dropped = dropped_.load(std::memory_order_relaxed);
  c.replies = replies_.load(std::memory_order_relaxed);
  c.late_replies = late_.load(std::memory_order_relaxed);
  c.lost = lost_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace sram
