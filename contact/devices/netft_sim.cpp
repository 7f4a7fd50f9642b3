#include "contact/devices/netft_sim.hpp"   // Eigen before httplib (resolv.h's _res macro)

#include <httplib.h>

#include <chrono>
#include <cmath>

#include "contact/devices/netft_xml.hpp"
#include "contact/devices/thread_priority.hpp"
#include "registration/fixed_rate_ticker.hpp"

namespace sram {
namespace {

int32_t to_counts(double v, double per_unit) {
  double c = std::round(v * per_unit);
  if (!std::isfinite(c)) return 0;
  return static_cast<int32_t>(std::fmax(-2147483647.0, std::fmin(2147483647.0, c)));  // saturate like an ADC
}

}  // namespace

NetFtSim::NetFtSim(NetFtSimConfig config, WrenchSource source) : config_(std::move(config)), source_(std::move(source)) {}

NetFtSim::~NetFtSim() { stop(); }

bool NetFtSim::start(std::string& error) {
  stop();
  if (!(config_.rate_hz > 0 && config_.rate_hz <= 10000)) {
    error = "simulated Net F/T: rate_hz must be in (0, 10000]";
    return false;
  }
  if (!socket_.bind(config_.address, config_.port, error)) return false;
  port_ = socket_.local_port();
  if (config_.http_port >= 0) {
    http_ = std::make_unique<httplib::Server>();
    std::string body = config_.http_body.empty() ? make_netftapi2(config_.counts_per_force, config_.counts_per_torque)
                                                 : config_.http_body;
    http_->Get("/netftapi2.xml", [body](const httplib::Request&, httplib::Response& res) {
      res.set_content(body, "text/xml");
    });
    http_port_ = config_.http_port == 0 ? http_->bind_to_any_port(config_.address)
                                        : (http_->bind_to_port(config_.address, config_.http_port) ? config_.http_port : -1);
    if (http_port_ <= 0) {
      error = "simulated Net F/T: cannot bind HTTP on " + config_.address + ":" + std::to_string(config_.http_port);
      http_.reset();
      socket_.close();
      return false;
    }
    http_thread_ = std::thread([this] { http_->listen_after_bind(); });
    // Serving before start() returns, so that a driver opened next is answered (bounded: 2 s).
    for (int i = 0; i < 400 && !http_->is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  stop_ = false;
  thread_ = std::thread([this] {
    set_fifo_priority(config_.fifo_priority);
    run();
  });
  return true;
}

void NetFtSim::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (http_) {
    http_->stop();
    if (http_thread_.joinable()) http_thread_.join();
    http_.reset();
  }
  socket_.close();
  streaming_ = false;
}

void NetFtSim::inject(NetFtFault fault, int n) { pending_[static_cast<int>(fault)].fetch_add(n); }

std::array<int32_t, 6> NetFtSim::raw_counts(int64_t t_ns) const {
  Wrench w = source_ ? source_(t_ns) : Wrench{};
  std::array<int32_t, 6> c{};
  for (int i = 0; i < 3; ++i) {
    c[i] = to_counts(w.force_N[i], config_.counts_per_force);
    c[3 + i] = to_counts(w.torque_Nm[i], config_.counts_per_torque);
  }
  return c;
}

void NetFtSim::handle_request(const uint8_t* data, long n, const sockaddr_in& from, const std::array<int32_t, 6>& raw) {
  rdt::Request req;
  if (n <= 0 || !rdt::decode_request(data, static_cast<size_t>(n), req)) return;  // not RDT: ignored, as the device does
  requests_.fetch_add(1);
  switch (static_cast<rdt::Command>(req.command)) {
    case rdt::Command::kStartStreaming:
      client_ = from;
      infinite_ = req.sample_count == 0;
      remaining_ = req.sample_count;
      streaming_ = true;
      break;
    case rdt::Command::kStop:
      streaming_ = false;
      break;
    case rdt::Command::kSetSoftwareBias:
      bias_ = raw;
      bias_requests_.fetch_add(1);
      break;
    case rdt::Command::kResetThresholdLatch:
      status_.store(0);
      break;
  }
}

void NetFtSim::run() {
  const int64_t period_ns = static_cast<int64_t>(std::llround(1e9 / config_.rate_hz));
  FixedRateTicker ticker(period_ns);
  uint8_t buf[256];
  std::array<uint8_t, rdt::kRecordSize> previous{};
  bool have_previous = false;
  std::array<int32_t, 6> raw = raw_counts(monotonic_ns());
  while (!stop_.load()) {
    // Serve requests until the next tick (registration/fixed_rate_ticker.hpp).
    if (ticker.remaining_ns() > 0) {
      sockaddr_in from{};
      long n = socket_.receive(buf, sizeof buf, ticker.receive_timeout_ms(), &from);
      if (n != 0) {
        handle_request(buf, n, from, raw);
        continue;
      }
      if (!ticker.wait_rest()) continue;
    }
    const int64_t t = ticker.take();  // after a long stall the grid restarts: no burst
    raw = raw_counts(t);
    if (!streaming_.load() || silent_.load()) continue;
    auto take = [&](NetFtFault f) { return take_one(pending_[static_cast<int>(f)]); };
    rdt::Record r;
    if (take(NetFtFault::kGap)) ++rdt_seq_;
    r.rdt_sequence = ++rdt_seq_;
    r.ft_sequence = ++ft_seq_;
    r.status = status_.load();
    for (int i = 0; i < 6; ++i) r.counts[i] = raw[i] - bias_[i];
    auto bytes = rdt::encode_record(r);
    uint8_t junk[48];
    for (int i = 0; i < 48; ++i) junk[i] = static_cast<uint8_t>(0xA5 ^ i);
    if (take(NetFtFault::kShort)) socket_.send_to(junk, 20, client_);
    if (take(NetFtFault::kLong)) socket_.send_to(junk, 48, client_);
    if (take(NetFtFault::kEmpty)) socket_.send_to(junk, 0, client_);
    socket_.send_to(bytes.data(), bytes.size(), client_);
    if (take(NetFtFault::kDuplicate)) socket_.send_to(bytes.data(), bytes.size(), client_);
    if (take(NetFtFault::kOutOfOrder) && have_previous) socket_.send_to(previous.data(), previous.size(), client_);
    previous = bytes;
    have_previous = true;
    sent_.fetch_add(1);
    if (!infinite_ && --remaining_ == 0) streaming_ = false;
  }
}

}  // namespace sram
