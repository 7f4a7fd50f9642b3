// Fan-out of cell events to the browsers over Server-Sent Events. Per client:
//  - state messages (state changes, alarms, job results) queue in order and are never dropped; a
//    client that lets more than `max_state_queue` pile up is disconnected, and its reconnect
//    starts with a full snapshot (so nothing is lost, only replaced by the newer whole);
//  - telemetry and video are single latest-value slots: a slow reader skips to the newest;
//  - every message carries a sequence number (SSE id), and a heartbeat goes out every second.
// The control loop never sees any of this: it publishes snapshots, the hub's own thread polls them.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "app/web/cell_service.hpp"

namespace sram::web {

struct HubStats {
  uint64_t clients = 0, telemetry_replaced = 0, video_replaced = 0, clients_dropped = 0, messages = 0;
};

class EventHub {
 public:
  struct Client;
  /// `snapshot` builds the full state a (re)connecting client starts with.
  EventHub(CellService& cell, std::function<nlohmann::json()> snapshot, size_t max_state_queue = 4096);
  ~EventHub();

  /// A state message for every client (from any thread).
  void publish_state(const std::string& event, const nlohmann::json& data);

  std::shared_ptr<Client> connect();
  void disconnect(const std::shared_ptr<Client>& c);
  /// Blocks up to `wait` for messages and returns them as SSE text ("" on timeout); false when the
  /// client was dropped or the hub stops.
  bool next(const std::shared_ptr<Client>& c, std::string& out, std::chrono::milliseconds wait);

  HubStats stats() const;
  void stop();

 private:
  void poll_loop();
  std::string frame_sse(const std::string& event, const nlohmann::json& data);  // assigns seq; m_ held
  std::string with_seq(const std::string& event, const std::string& data_object);  // m_ held

  CellService& cell_;
  std::function<nlohmann::json()> snapshot_;
  size_t max_state_queue_;
  mutable std::mutex m_;
  std::list<std::shared_ptr<Client>> clients_;
  std::atomic<uint64_t> seq_{0};
  uint64_t state_seq_ = 0;   // m_
  HubStats stats_;           // m_
  std::atomic<bool> stop_{false};
  std::thread poller_;
};

}  // namespace sram::web
