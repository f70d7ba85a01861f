// The MQTT bridge (docs/FLEET.md, "MQTT"): the robot's events as JSON on
// <prefix>/<robot>/<kind> at QoS 1, commands from <prefix>/<robot>/cmd/<kind>, a retained
// "online" topic with a last will, over libmosquitto.
//
// Nothing is lost silently. libmosquitto keeps every QoS 1 message it was handed in its own
// out-queue until the broker's PUBACK, also while the broker is down, and sends it again after
// a reconnect (lib/messages_mosq.c, message__reconnect_reset and message__retry_check in
// 2.0.11). That queue has no bound of its own, so this bridge bounds it: at most max_queued
// messages published and not yet acknowledged; past that a new event is dropped and counted.
// A broker acknowledges before it saves (mosquitto writes its persistence file every
// autosave_interval s), so a broker killed outright loses what it acknowledged since its last
// save. The bridge therefore keeps what was acknowledged in the last resend_window_s and, after a
// lost connection, sends it again: at least once across a broker crash, with the duplicates
// QoS 1 allows (subscribers tell them apart by kind and t_s).
// The session is persistent (clean session off, a stable client id), so the broker keeps the
// robot's command subscription and the messages it owes the robot across the robot's restarts.
//
// Threads: the fleet worker calls publish()/flush(); a network thread of this bridge runs
// mosquitto_loop() (connect, reconnect with back-off, read, write) and the callbacks. With
// mosquitto_threaded_set, libmosquitto's calls are safe from both (its own mutexes).
#include <mosquitto.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>

#include "backend.hpp"

namespace argonaut::fleet {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string dump(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

/// mosquitto's error text; for MOSQ_ERR_ERRNO the system's (e.g. "Connection refused").
std::string error_text(int rc) {
  if (rc == MOSQ_ERR_ERRNO) return std::strerror(errno);
  return mosquitto_strerror(rc);
}

class MqttBackend final : public Backend {
 public:
  MqttBackend(const MqttConfig& c, const FleetConfig& fleet, CommandSink commands)
      : c_(c), commands_(std::move(commands)) {
    static std::once_flag init;
    std::call_once(init, [] { mosquitto_lib_init(); });  // process-wide; never cleaned up
    robot_ = fleet.robot;
    base_ = c_.topic_prefix + "/" + fleet.robot + "/";
    client_id_ = c_.client_id.empty() ? "argonaut-" + fleet.robot : c_.client_id;
    endpoint_ =
        std::string(uses_tls() ? "mqtts://" : "mqtt://") + c_.host + ":" + std::to_string(c_.port);
    // clean_session false: the broker keeps this client's session (subscriptions, messages
    // owed to it) while it is away; it is found again by its client id.
    m_ = mosquitto_new(client_id_.c_str(), false, this);
    if (!m_) throw std::runtime_error("fleet.mqtt: cannot create a client: " + error_text(errno));
    try {
      setup();
    } catch (...) {
      mosquitto_destroy(m_);
      throw;
    }
    net_ = std::thread([this] { net_loop(); });
  }

  ~MqttBackend() override {
    stop_network();
    mosquitto_destroy(m_);
  }

  const char* name() const noexcept override { return "mqtt"; }

  void publish(const Event& e) override {
    const char* kind = event_kind(e);
    // Status is retained: a dashboard that subscribes later sees the robot's last state.
    const bool retain = std::holds_alternative<Status>(e);
    if (unacked() >= static_cast<std::uint64_t>(c_.max_queued)) {
      dropped_.fetch_add(1);  // the broker has been away too long: counted, never blocking
      return;
    }
    send(base_ + kind, dump(event_to_json(e)), retain);
  }

  void flush(double linger_s) override {
    // Say goodbye on the online topic (a clean disconnect suppresses the will), then wait for
    // the broker to acknowledge what is queued.
    send(base_ + "online", dump(online(false, "closed")), true);
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(linger_s));
    std::unique_lock lock(wait_mutex_);
    acked_cv_.wait_until(lock, until, [this] { return acked_.load() >= sent(); });
    lock.unlock();
    unacked_at_close_ = unacked();
    stop_network();
  }

  json counters() const override {
    const std::uint64_t ack = acked_.load();  // first: acked <= published + resent at any time
    const std::uint64_t pub = published_.load(), resent = resent_.load();
    json j{{"endpoint", endpoint_},
           {"client_id", client_id_},
           {"connected", connected_.load()},
           {"published", pub},
           {"resent", resent},
           {"acked", ack},
           {"queued", pub + resent - ack},
           {"resend_window_evicted", window_evicted_.load()},
           {"dropped", dropped_.load()},
           {"publish_failed", publish_failed_.load()},
           {"connects", connects_.load()},
           {"reconnects", connects_.load() > 0 ? connects_.load() - 1 : 0},
           {"connect_attempts", attempts_.load()},
           {"disconnects", disconnects_.load()},
           {"commands", commands_in_.load()},
           {"bad_commands", bad_commands_.load()}};
    if (stopped_.load()) j["unacked_at_close"] = unacked_at_close_.load();
    const std::lock_guard lock(error_mutex_);
    if (!last_error_.empty()) j["last_error"] = last_error_;
    return j;
  }

 private:
  /// Messages handed to libmosquitto: new ones and those sent again after a reconnect.
  std::uint64_t sent() const { return published_.load() + resent_.load(); }
  /// Sent and not yet acknowledged. acked_ is read first: published_ and resent_ grow under
  /// messages_mutex_ before the PUBACK of the same message can be counted, so this never wraps.
  std::uint64_t unacked() const {
    const std::uint64_t ack = acked_.load();
    return sent() - ack;
  }

  bool uses_tls() const { return !c_.cafile.empty() || !c_.capath.empty(); }

  json online(bool on, const char* reason) const {
    return json{{"online", on}, {"robot", robot_}, {"reason", reason}};
  }

  void check(int rc, const char* what) {
    if (rc != MOSQ_ERR_SUCCESS)
      throw std::runtime_error(std::string("fleet.mqtt: ") + what + ": " + error_text(rc));
  }

  void setup() {
    check(mosquitto_int_option(m_, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311),
          "protocol version");
    check(mosquitto_threaded_set(m_, true), "threads");
    check(mosquitto_max_inflight_messages_set(m_, static_cast<unsigned>(c_.max_inflight)),
          "max_inflight");
    if (!c_.username.empty())
      check(mosquitto_username_pw_set(m_, c_.username.c_str(),
                                      c_.password.empty() ? nullptr : c_.password.c_str()),
            "username");
    const std::string will = dump(online(false, "lost"));
    check(mosquitto_will_set(m_, (base_ + "online").c_str(), static_cast<int>(will.size()),
                             will.data(), 1, true),
          "last will");
    if (uses_tls()) {
      auto opt = [](const std::string& s) { return s.empty() ? nullptr : s.c_str(); };
      const int rc = mosquitto_tls_set(m_, opt(c_.cafile), opt(c_.capath), opt(c_.certfile),
                                       opt(c_.keyfile), nullptr);
      if (rc != MOSQ_ERR_SUCCESS)
        throw std::runtime_error(
            "fleet.mqtt: TLS: " + error_text(rc) +
            " (cafile, capath, certfile and keyfile must name readable PEM files or a folder)");
    }
    mosquitto_connect_callback_set(m_, [](mosquitto*, void* self, int rc) {
      static_cast<MqttBackend*>(self)->on_connect(rc);
    });
    mosquitto_disconnect_callback_set(m_, [](mosquitto*, void* self, int rc) {
      static_cast<MqttBackend*>(self)->on_disconnect(rc);
    });
    mosquitto_publish_callback_set(m_, [](mosquitto*, void* self, int mid) {
      static_cast<MqttBackend*>(self)->on_publish(mid);
    });
    mosquitto_message_callback_set(m_, [](mosquitto*, void* self, const mosquitto_message* msg) {
      static_cast<MqttBackend*>(self)->on_message(*msg);
    });
  }

  /// Hands one message to libmosquitto's queue. MOSQ_ERR_NO_CONN at QoS 1 still queues it
  /// (message__queue runs before the send that fails): it goes out after the reconnect.
  /// Kept until its PUBACK (pending_), then for resend_window_s (recent_).
  struct Message {
    std::string topic, payload;
    bool retain = false;
    Clock::time_point acked_at{};
  };

  void send(const std::string& topic, const std::string& payload, bool retain) {
    const std::lock_guard lock(messages_mutex_);
    if (enqueue(Message{topic, payload, retain, {}})) published_.fetch_add(1);
  }

  /// messages_mutex_ held. The lock is held across mosquitto_publish so that the PUBACK
  /// callback (on the network thread) finds the message under its id.
  bool enqueue(Message msg) {
    int mid = 0;
    const int rc =
        mosquitto_publish(m_, &mid, msg.topic.c_str(), static_cast<int>(msg.payload.size()),
                          msg.payload.data(), 1, msg.retain);
    if (rc == MOSQ_ERR_SUCCESS || rc == MOSQ_ERR_NO_CONN) {
      pending_[mid] = std::move(msg);
      return true;
    }
    const std::string& topic = msg.topic;
    publish_failed_.fetch_add(1);  // oversize, bad UTF-8, out of memory: never queued
    set_error("publish " + topic + ": " + error_text(rc));
    return false;
  }

  /// After a reconnect that followed a lost connection: what the broker acknowledged in the
  /// window before the loss goes out again. Network thread (in on_connect).
  void resend_recent() {
    const std::lock_guard lock(messages_mutex_);
    const auto window = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(c_.resend_window_s));
    std::deque<Message> again;
    again.swap(recent_);
    for (Message& msg : again)
      if (msg.acked_at + window >= lost_at_ && enqueue(std::move(msg))) resent_.fetch_add(1);
  }

  void set_error(std::string e) {
    const std::lock_guard lock(error_mutex_);
    last_error_ = std::move(e);
  }

  // --- network thread ---

  void net_loop() {
    bool have_socket = false, first = true;
    double delay_s = c_.reconnect_min_s;
    auto back_off = [&] {
      std::unique_lock lock(stop_mutex_);
      stop_cv_.wait_for(lock, std::chrono::duration<double>(delay_s), [this] { return stop_; });
      delay_s = std::min(delay_s * 2, c_.reconnect_max_s);
    };
    while (!stopping()) {
      if (!have_socket) {
        attempts_.fetch_add(1);
        // Non-blocking connects, so that a host that never answers cannot hold up the stop.
        // mosquitto_connect_async stores host and port even when it fails; reconnect reuses
        // them.
        const int rc = first ? mosquitto_connect_async(m_, c_.host.c_str(), c_.port, c_.keepalive_s)
                             : mosquitto_reconnect_async(m_);
        first = false;
        if (rc != MOSQ_ERR_SUCCESS) {
          set_error("connect " + endpoint_ + ": " + error_text(rc));
          back_off();
          continue;
        }
        have_socket = true;
      }
      if (reset_delay_) {
        delay_s = c_.reconnect_min_s;
        reset_delay_ = false;
      }
      const int rc = mosquitto_loop(m_, 100, 1);
      if (rc != MOSQ_ERR_SUCCESS && !stopping()) {
        if (connected_.load()) lost_at_ = Clock::now();
        have_socket = false;
        connected_.store(false);
        // A refusal's reason (bad credentials...) was set by on_connect from the CONNACK.
        if (rc != MOSQ_ERR_CONN_REFUSED)
          set_error("connection to " + endpoint_ + ": " + error_text(rc));
        back_off();
      }
    }
    if (have_socket && connected_.load()) {
      mosquitto_disconnect(m_);
      for (int i = 0; i < 10 && mosquitto_loop(m_, 10, 1) == MOSQ_ERR_SUCCESS; ++i) {
      }
    }
  }

  void on_connect(int rc) {
    if (rc != 0) {  // refused: bad credentials, an id the broker does not take
      set_error("broker " + endpoint_ + " refused the connection: " + mosquitto_connack_string(rc));
      return;  // the broker closes the socket; the loop backs off and retries
    }
    const bool again = connects_.fetch_add(1) > 0;
    connected_.store(true);
    reset_delay_ = true;
    // Commands that steer (twist, goal, say) at QoS 0: the broker does not keep them for a robot
    // that is away, so none is obeyed late. An e-stop at QoS 1: one that arrives late still stops.
    const std::string t = base_ + "cmd/";
    mosquitto_subscribe(m_, nullptr, (t + "twist").c_str(), 0);
    mosquitto_subscribe(m_, nullptr, (t + "goal").c_str(), 0);
    mosquitto_subscribe(m_, nullptr, (t + "say").c_str(), 0);
    mosquitto_subscribe(m_, nullptr, (t + "estop").c_str(), 1);
    if (again && c_.resend_window_s > 0) resend_recent();
    send(base_ + "online", dump(online(true, "connected")), true);
  }

  void on_disconnect(int rc) {
    if (connected_.load()) lost_at_ = Clock::now();
    connected_.store(false);
    disconnects_.fetch_add(1);
    if (rc != 0 && rc != MOSQ_ERR_CONN_REFUSED)  // a refusal's reason is on_connect's
      set_error("disconnected from " + endpoint_ + ": " + error_text(rc));
  }

  void on_publish(int mid) {
    {
      const std::lock_guard lock(messages_mutex_);
      const auto it = pending_.find(mid);
      if (it != pending_.end()) {
        if (c_.resend_window_s > 0) {
          const Clock::time_point now = Clock::now();
          const auto window = std::chrono::duration_cast<Clock::duration>(
              std::chrono::duration<double>(c_.resend_window_s));
          it->second.acked_at = now;
          recent_.push_back(std::move(it->second));
          while (!recent_.empty() && recent_.front().acked_at + window < now) recent_.pop_front();
          // Bounded like the queue: past max_queued, the oldest leaves the window early.
          while (recent_.size() > static_cast<std::size_t>(c_.max_queued)) {
            recent_.pop_front();
            window_evicted_.fetch_add(1);
          }
        }
        pending_.erase(it);
      }
    }
    acked_.fetch_add(1);
    if (acked_.load() >= sent()) {
      const std::lock_guard lock(wait_mutex_);
      acked_cv_.notify_all();
    }
  }

  void on_message(const mosquitto_message& msg) {
    commands_in_.fetch_add(1);
    const std::string topic = msg.topic ? msg.topic : "";
    const std::string prefix = base_ + "cmd/";
    const std::string kind =
        topic.compare(0, prefix.size(), prefix) == 0 ? topic.substr(prefix.size()) : "";
    const char* bytes = static_cast<const char*>(msg.payload);
    json j = json::parse(bytes, bytes + (msg.payloadlen > 0 ? msg.payloadlen : 0), nullptr, false);
    // The topic names the command; a body may repeat it but not contradict it.
    if (kind.empty()) j = json();  // not a command topic of this robot
    if (j.is_object()) {
      const auto it = j.find("command");
      if (it == j.end())
        j["command"] = kind;
      else if (!it->is_string() || it->get<std::string>() != kind)
        j = json();
    }
    const auto cmd = j.is_object() ? command_from_json(j) : std::nullopt;
    if (!cmd) {
      bad_commands_.fetch_add(1);
      set_error("bad command on " + topic + " (" + std::to_string(msg.payloadlen) + " bytes)");
      return;
    }
    if (commands_) commands_(*cmd);
  }

  bool stopping() {
    const std::lock_guard lock(stop_mutex_);
    return stop_;
  }

  void stop_network() {
    {
      const std::lock_guard lock(stop_mutex_);
      stop_ = true;
    }
    stop_cv_.notify_all();
    if (net_.joinable()) net_.join();
    stopped_.store(true);
  }

  MqttConfig c_;
  CommandSink commands_;
  std::string robot_, base_, client_id_, endpoint_;
  mosquitto* m_ = nullptr;

  std::atomic<std::uint64_t> published_{0}, acked_{0}, dropped_{0}, publish_failed_{0},
      connects_{0}, attempts_{0}, disconnects_{0}, commands_in_{0}, bad_commands_{0},
      unacked_at_close_{0}, resent_{0}, window_evicted_{0};
  std::atomic<bool> connected_{false}, stopped_{false};
  bool reset_delay_ = false;     // network thread only
  Clock::time_point lost_at_{};  // network thread only: when the connection was last lost
  std::mutex messages_mutex_;    // pending_ and recent_
  std::unordered_map<int, Message> pending_;  ///< by message id, until the broker's PUBACK
  std::deque<Message> recent_;                ///< acknowledged within resend_window_s
  mutable std::mutex error_mutex_;
  std::string last_error_;
  std::mutex wait_mutex_;
  std::condition_variable acked_cv_;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::thread net_;  // last: started once everything above exists
};

}  // namespace

std::unique_ptr<Backend> make_mqtt_backend(const MqttConfig& c, const FleetConfig& fleet,
                                           CommandSink commands) {
  return std::make_unique<MqttBackend>(c, fleet, std::move(commands));
}

}  // namespace argonaut::fleet
