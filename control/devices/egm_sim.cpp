#include "control/devices/egm_sim.hpp"

#include "contact/devices/thread_priority.hpp"

#include <time.h>

#include <cmath>

#include "registration/monotonic_clock.hpp"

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
  int64_t next = monotonic_ns();
  uint32_t seq = 0;
  std::string previous;
  uint8_t buf[2048];
  auto take = [&](EgmFault f) {
    auto& p = pending_[static_cast<int>(f)];
    int v = p.load();
    while (v > 0 && !p.compare_exchange_weak(v, v - 1)) {}
    return v > 0;
  };
  while (!stop_.load()) {
    int64_t wait = next - monotonic_ns();
    if (wait > 0) {
      long n = socket_.receive(buf, sizeof buf, static_cast<int>(std::min<int64_t>(wait / 1000000, 20)));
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
      if (next - monotonic_ns() > 0) {
        timespec ts{0, static_cast<long>(std::max<int64_t>(0, next - monotonic_ns()))};
        if (ts.tv_nsec < 1000000) nanosleep(&ts, nullptr);
        if (next - monotonic_ns() > 0) continue;
      }
    }
    int64_t t = next;
    next += period_ns;
    if (monotonic_ns() - next > 100 * period_ns) next = monotonic_ns();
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
