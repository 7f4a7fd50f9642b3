#include "contact/devices/netft_driver.hpp"

#include <Eigen/Geometry>
#include <chrono>

#include "contact/devices/netft_xml.hpp"
#include "contact/devices/thread_priority.hpp"
#include "registration/monotonic_clock.hpp"

namespace sram {
void rdt_to_tool(const rdt::Record& r, const NetFtConfig& c, Eigen::Vector3d& force_N, Eigen::Vector3d& torque_Nm) {
  Eigen::Vector3d f(r.counts[0], r.counts[1], r.counts[2]);
  Eigen::Vector3d t(r.counts[3], r.counts[4], r.counts[5]);
  force_N = c.sensor_to_tool_R * (f / c.counts_per_force);
  torque_Nm = c.sensor_to_tool_R * (t / c.counts_per_torque) + (c.sensor_origin_in_tool_mm / 1000.0).cross(force_N);
}

NetFtDriver::NetFtDriver(NetFtConfig config) : config_(std::move(config)) {}

NetFtDriver::~NetFtDriver() { close(); }

std::string NetFtDriver::name() const { return "netft " + config_.address + ":" + std::to_string(config_.port); }

bool NetFtDriver::open(std::string& error, std::string& key) {
  close();
  if (!resolve_ipv4(config_.address, config_.port, device_, error)) {
    key = error.rfind("port", 0) == 0 ? "port" : "address";
    return false;
  }
  if (config_.port == 0) {
    key = "port";
    error = "port 0 is not a device port (49152 for a Net F/T)";
    return false;
  }
  if (config_.timeout_ms <= 0) {
    key = "timeout_ms";
    error = "must be positive";
    return false;
  }
  if (config_.counts_per_force <= 0 || config_.counts_per_torque <= 0) {
    std::string xml;
    if (!fetch_netftapi2(config_.address, config_.http_port, config_.timeout_ms, xml, error)) {
      key = "http_port";
      return false;
    }
    NetFtCalibration cal;
    if (!parse_netftapi2(xml, cal, error)) {
      key = "http_port";
      error = "the peer at " + config_.address + ":" + std::to_string(config_.http_port) +
              " is not a Net F/T: " + error;
      return false;
    }
    if (config_.counts_per_force <= 0) config_.counts_per_force = cal.counts_per_force;
    if (config_.counts_per_torque <= 0) config_.counts_per_torque = cal.counts_per_torque;
  }
  key = "port";
  if (!socket_.bind(config_.local_address, 0, error) || !socket_.connect(device_, error)) return false;
  tracker_.reset();
  auto start = rdt::encode_request({static_cast<uint16_t>(rdt::Command::kStartStreaming), 0});
  if (!socket_.send(start.data(), start.size())) {
    error = "cannot send the start-streaming request to " + endpoint_text(device_);
    return false;
  }
  // The first record proves that a Net F/T answers; anything else is named.
  auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(config_.timeout_ms);
  uint8_t buf[512];
  for (;;) {
    int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                    deadline - std::chrono::steady_clock::now()).count());
    if (left <= 0) {
      key = "timeout_ms";
      error = "no RDT record from " + endpoint_text(device_) + " within " + std::to_string(config_.timeout_ms) +
              " ms (is the sensor at this address and port, and RDT enabled?)";
      socket_.close();
      return false;
    }
    long n = socket_.receive(buf, sizeof buf, left);
    if (n == 0) continue;
    if (n == -1) {
      error = "nothing listens on " + endpoint_text(device_) + " (" + std::strerror(errno) + ")";
      socket_.close();
      return false;
    }
    rdt::Record r;
    if (n < 0 || !rdt::decode_record(buf, static_cast<size_t>(n), r)) {
      error = "the peer at " + endpoint_text(device_) + " answered with a " + std::to_string(n < 0 ? 0 : n) +
              "-byte datagram, not a 36-byte RDT record: another protocol?";
      socket_.close();
      return false;
    }
    accept(r);
    break;
  }
  stop_ = false;
  thread_ = std::thread([this] {
    set_fifo_priority(config_.fifo_priority);
    receive_loop();
  });
  return true;
}

void NetFtDriver::close() {
  if (thread_.joinable()) {
    stop_ = true;
    thread_.join();
  }
  if (socket_.is_open()) {
    auto stop = rdt::encode_request({static_cast<uint16_t>(rdt::Command::kStop), 0});
    socket_.send(stop.data(), stop.size());
    socket_.close();
  }
}

void NetFtDriver::accept(const rdt::Record& r) {
  uint64_t lost = 0;
  if (tracker_.check(r.rdt_sequence, lost) != SequenceVerdict::kAccept) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  lost_.fetch_add(lost, std::memory_order_relaxed);
  if (r.status != 0) faults_.fetch_add(1, std::memory_order_relaxed);
  ForceSample s;
  s.stamp_ns = monotonic_ns();
  s.status = r.status;
  s.sequence = r.rdt_sequence;
  rdt_to_tool(r, config_, s.force_N, s.torque_Nm);
  slot_.write(s);
  received_.fetch_add(1, std::memory_order_relaxed);
  last_ns_.store(s.stamp_ns, std::memory_order_release);
}

void NetFtDriver::receive_loop() {
  uint8_t buf[2048];
  while (!stop_.load(std::memory_order_relaxed)) {
    long n = socket_.receive(buf, sizeof buf, 20);
    if (n == 0 || n == -1) continue;   // timeout, or an ICMP error already reported by silence
    rdt::Record r;
    if (n == kEmptyDatagram || !rdt::decode_record(buf, static_cast<size_t>(n), r)) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    accept(r);
  }
}

bool NetFtDriver::read(ForceSample& out) {
  bool fresh = false;
  const ForceSample& s = slot_.read(&fresh);
  if (fresh) out = s;
  return fresh;
}

void NetFtDriver::tare() {
  auto bias = rdt::encode_request({static_cast<uint16_t>(rdt::Command::kSetSoftwareBias), 0});
  socket_.send(bias.data(), bias.size());
}

ForceSensorCounters NetFtDriver::counters() const {
  ForceSensorCounters c;
  c.received = received_.load(std::memory_order_relaxed);
  c.lost = lost_.load(std::memory_order_relaxed);
  c.dropped = dropped_.load(std::memory_order_relaxed);
  c.faults = faults_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace sram
