#include "app/web/event_hub.hpp"

#include <deque>

namespace sram::web {

using nlohmann::json;

struct EventHub::Client {
  std::mutex m;
  std::condition_variable cv;
  using Msg = std::pair<uint64_t, std::string>;  // seq, SSE text
  std::deque<Msg> state;           // never dropped (bounded: overflow drops the client)
  Msg telemetry, video;            // latest value wins (empty text: none)
  bool dropped = false, fresh = true;
};

namespace {
int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}
// The base64 of a JPEG for an SSE data line (data lines cannot carry binary).
std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    out += t[v >> 18], out += t[(v >> 12) & 63], out += t[(v >> 6) & 63], out += t[v & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t v = uint8_t(in[i]) << 16;
    out += t[v >> 18], out += t[(v >> 12) & 63], out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8);
    out += t[v >> 18], out += t[(v >> 12) & 63], out += t[(v >> 6) & 63], out += '=';
  }
  return out;
}
}  // namespace

EventHub::EventHub(CellService& cell, std::function<json()> snapshot, size_t max_state_queue)
    : cell_(cell), snapshot_(std::move(snapshot)), max_state_queue_(max_state_queue) {
  poller_ = std::thread([this] { poll_loop(); });
}

EventHub::~EventHub() { stop(); }

void EventHub::stop() {
  if (stop_.exchange(true)) return;
  {
    std::lock_guard<std::mutex> lock(m_);
    for (auto& c : clients_) {
      std::lock_guard<std::mutex> cl(c->m);
      c->dropped = true;
      c->cv.notify_all();
    }
  }
  if (poller_.joinable()) poller_.join();
}

std::string EventHub::frame_sse(const std::string& event, const json& data) {
  // A fault cause or a file name may quote bytes that are not UTF-8: replaced, never a throw on
  // the hub's thread (the same finding as send_json's).
  return with_seq(event, data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

// Numbers a message (m_ held by every caller, so that numbers follow the order of delivery).
std::string EventHub::with_seq(const std::string& event, const std::string& data_object) {
  const uint64_t seq = ++seq_;
  const std::string s = std::to_string(seq);
  const bool empty = data_object == "{}";
  return "id: " + s + "\nevent: " + event + "\ndata: {\"seq\":" + s + (empty ? "" : ",") + data_object.substr(1) + "\n\n";
}

namespace {
uint64_t seq_of(const std::string& sse) { return std::strtoull(sse.c_str() + 4, nullptr, 10); }  // "id: N"
}  // namespace

void EventHub::publish_state(const std::string& event, const json& data) {
  std::lock_guard<std::mutex> lock(m_);
  json d = data;
  d["state_seq"] = ++state_seq_;  // consecutive: a browser that sees a gap reconnects
  const std::string msg = frame_sse(event, d);
  ++stats_.messages;
  for (auto& c : clients_) {
    std::lock_guard<std::mutex> cl(c->m);
    if (c->dropped) continue;
    if (c->state.size() >= max_state_queue_) {
      c->dropped = true;  // it will reconnect and get a snapshot
      ++stats_.clients_dropped;
    } else {
      c->state.emplace_back(seq_of(msg), msg);
    }
    c->cv.notify_all();
  }
}

std::shared_ptr<EventHub::Client> EventHub::connect() {
  auto c = std::make_shared<Client>();
  const json snap = snapshot_();  // outside m_: it calls into the cell
  std::lock_guard<std::mutex> lock(m_);
  json d = snap;
  d["state_seq"] = state_seq_;   // deltas follow from state_seq_ + 1
  const std::string msg = frame_sse("snapshot", d);
  c->state.emplace_back(seq_of(msg), msg);
  clients_.push_back(c);
  ++stats_.clients;
  return c;
}

void EventHub::disconnect(const std::shared_ptr<Client>& c) {
  std::lock_guard<std::mutex> lock(m_);
  clients_.remove(c);
}

bool EventHub::next(const std::shared_ptr<Client>& c, std::string& out, std::chrono::milliseconds wait) {
  std::unique_lock<std::mutex> lock(c->m);
  c->cv.wait_for(lock, wait, [&] {
    return c->dropped || !c->state.empty() || !c->telemetry.second.empty() || !c->video.second.empty();
  });
  if (c->dropped || stop_) return false;
  // In sequence order: the state queue is in order; the two latest-value slots slot in by seq.
  out.clear();
  auto slot = [&](Client::Msg& m, uint64_t before) {
    if (!m.second.empty() && m.first < before) {
      out += m.second;
      m.second.clear();
    }
  };
  while (!c->state.empty()) {
    const uint64_t next_seq = c->state.front().first;
    if (c->telemetry.first < c->video.first) slot(c->telemetry, next_seq), slot(c->video, next_seq);
    else slot(c->video, next_seq), slot(c->telemetry, next_seq);
    out += c->state.front().second;
    c->state.pop_front();
  }
  if (c->telemetry.first < c->video.first) slot(c->telemetry, UINT64_MAX), slot(c->video, UINT64_MAX);
  else slot(c->video, UINT64_MAX), slot(c->telemetry, UINT64_MAX);
  return true;
}

HubStats EventHub::stats() const {
  std::lock_guard<std::mutex> lock(m_);
  HubStats s = stats_;
  s.clients = clients_.size();
  return s;
}

void EventHub::poll_loop() {
  uint64_t frame_seq = 0;
  auto next_beat = std::chrono::steady_clock::now();
  auto next_telemetry = next_beat;
  while (!stop_) {
    Telemetry t;
    std::string tele, video;
    // At most 50 telemetry messages a second: each is the newest snapshot when it is sent, so
    // its age is the loop's period at most; the plots need no more and a tablet is spared.
    const auto now0 = std::chrono::steady_clock::now();
    if (now0 >= next_telemetry && cell_.telemetry(t)) {
      next_telemetry = now0 + std::chrono::milliseconds(20);
      json d = {{"sample_seq", t.sample_seq}, {"sample_wall_ms", t.sample_wall_ns * 1e-6},
                {"sample_mono_ns", t.sample_mono_ns}, {"t_s", t.t_s},
                {"force_N", t.force_N}, {"force_desired_N", t.force_desired_N}, {"sigma_a_mm", t.sigma_a_mm},
                {"gamma_a", t.gamma_a}, {"rho", t.rho}, {"sigma", t.sigma}, {"correction_mm", t.correction_mm},
                {"tool", t.tool_xy}, {"command", t.command_xy}, {"path", t.path_xy}, {"progress", t.progress},
                {"time_left_s", t.time_left_s}, {"loop_compute_us", t.loop_compute_us}};
      tele = d.dump();
    }
    Frame f;
    if (cell_.frame(frame_seq, f)) {
      frame_seq = f.seq;
      video = json{{"frame", f.seq}, {"wall_ms", f.wall_ns * 1e-6}, {"width", f.width},
                   {"height", f.height}, {"jpeg", base64(*f.jpeg)}}.dump();
    }
    const auto now = std::chrono::steady_clock::now();
    const bool beat = now >= next_beat;
    std::string hb;
    if (beat) {
      next_beat = now + std::chrono::seconds(1);
      hb = json{{"wall_ms", wall_ns() * 1e-6}}.dump();
    }
    if (!tele.empty() || !video.empty() || beat) {
      std::lock_guard<std::mutex> lock(m_);
      if (!tele.empty()) tele = with_seq("telemetry", tele);
      if (!video.empty()) video = with_seq("video", video);
      if (beat) hb = with_seq("heartbeat", hb);
      for (auto& c : clients_) {
        std::lock_guard<std::mutex> cl(c->m);
        if (!tele.empty()) {
          if (!c->telemetry.second.empty()) ++stats_.telemetry_replaced;
          c->telemetry = {seq_of(tele), tele};
        }
        if (!video.empty()) {
          if (!c->video.second.empty()) ++stats_.video_replaced;
          c->video = {seq_of(video), video};
        }
        if (beat) c->state.emplace_back(seq_of(hb), hb);  // heartbeats are tiny and in order with the state
        c->cv.notify_all();
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace sram::web
