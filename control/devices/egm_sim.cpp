#include "control/devices/egm_sim.hpp"

#include "contact/devices/thread_priority.hpp"


#include <cmath>

#include "registration/fixed_rate_ticker.hpp"

namespace sram {
EgmSim::EgmSim(EgmSimConfig config) : config_(std::move(config)), rng_(config_.noise_seed) {
  actual_ = config_.start;
  target_ = config_.start;
}

EgmSim::~EgmSim() { stop(); }

bool EgmSim::start(std::string& error) {
  stop();
  if (!(config_.cycle_ms > 0) || !(config_.lag_cycles > 0)) {
    error = "simulated EGM controller: cycle_ms and lag_cycles must be positive";
    return false;
  }
  if (!resolve_ipv4(config_.pc_address, config_.pc_port, pc_, error)) return false;
  if (config_.pc_port == 0) {
    error = "simulated EGM controller: pc_port is not set";
    return false;
  }
  if (!socket_.bind(config_.address, 0, error)) return false;
  stop_ = false;
  thread_ = std::thread([this] {
    set_fifo_priority(config_.fifo_priority);
    run();
  });
  return true;
}

void EgmSim::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  socket_.close();
}

void EgmSim::inject(EgmFault fault, int n) { pending_[static_cast<int>(fault)].fetch_add(n); }

egm::Pose EgmSim::actual() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return actual_;
}

egm::Pose EgmSim::target() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return target_;
}

void EgmSim::run() {
  const int64_t period_ns = static_cast<int64_t>(std::llround(config_.cycle_ms * 1e6));
  const double alpha = 1.0 - std::exp(-1.0 / config_.lag_cycles);
  std::normal_distribution<double> noise(0.0, config_.feedback_noise_mm > 0 ? config_.feedback_noise_mm : 1.0);
  FixedRateTicker ticker(period_ns);
  uint32_t seq = 0;
  std::string previous;
  uint8_t buf[2048];
  auto take = [&](EgmFault f) { return take_one(pending_[static_cast<int>(f)]); };
  while (!stop_.load()) {
    if (ticker.remaining_ns() > 0) {
      long n = socket_.receive(buf, sizeof buf, ticker.receive_timeout_ms());
      if (n != 0) {
        egm::SensorMessage s;
        if (n > 0 && n <= static_cast<long>(sizeof buf) && egm::decode_sensor(buf, static_cast<size_t>(n), s)) {
          std::lock_guard<std::mutex> lock(mutex_);
          target_ = s.planned;
          replies_.fetch_add(1);
        } else {
          bad_replies_.fetch_add(1);
        }
        continue;
      }
      if (!ticker.wait_rest()) continue;
    }
    const int64_t t = ticker.take();
    egm::RobotMessage m;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      actual_.position_mm += alpha * (target_.position_mm - actual_.position_mm);
      actual_.orientation = actual_.orientation.slerp(alpha, target_.orientation).normalized();
      m.feedback = actual_;
      m.planned = target_;
    }
    if (config_.feedback_noise_mm > 0) {  // the reported position, not where the tool is
      m.feedback.position_mm.x() += noise(rng_);
      m.feedback.position_mm.y() += noise(rng_);
    }
    if (silent_.load()) continue;
    m.seqno = ++seq;
    m.tm_ms = static_cast<uint32_t>(t / 1000000);
    m.has_planned = true;
    m.motors_on = true;
    m.mci_running = true;
    std::string bytes = egm::encode_robot(m);
    if (take(EgmFault::kMalformed)) {
      uint8_t junk[24];
      for (auto& j : junk) j = 0xff;
      socket_.send_to(junk, sizeof junk, pc_);
    }
    if (take(EgmFault::kTruncated)) socket_.send_to(bytes.data(), bytes.size() / 2, pc_);
    if (take(EgmFault::kLong)) {
      std::string longer = bytes + std::string(16, '\xff');
      socket_.send_to(longer.data(), longer.size(), pc_);
    }
    if (take(EgmFault::kEmpty)) socket_.send_to(buf, 0, pc_);
    socket_.send_to(bytes.data(), bytes.size(), pc_);
    if (take(EgmFault::kDuplicate)) socket_.send_to(bytes.data(), bytes.size(), pc_);
    if (take(EgmFault::kOutOfOrder) && !previous.empty()) socket_.send_to(previous.data(), previous.size(), pc_);
    previous = bytes;
    sent_.fetch_add(1);
  }
}

}  // namespace sram
