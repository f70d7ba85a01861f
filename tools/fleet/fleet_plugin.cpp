// The plugin's C interface (fleet_abi.h) over the bridges: one worker thread and one bounded
// queue per bridge, so that publishing never blocks the robot and a slow bridge (a broker that
// is down, a stalled WebSocket client) delays nothing but itself.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "backend.hpp"
#include "fleet_abi.h"

namespace argonaut::fleet {
namespace {

using json = nlohmann::json;

void copy_text(const std::string& s, char* out, std::size_t len) {
  if (!out || len == 0) return;
  const std::size_t n = std::min(s.size(), len - 1);
  std::memcpy(out, s.data(), n);
  out[n] = '\0';
}

/// A bridge, its queue and its worker.
class Worker {
 public:
  Worker(std::unique_ptr<Backend> b, std::size_t capacity)
      : backend_(std::move(b)), capacity_(capacity), thread_([this] { run(); }) {}
  ~Worker() { stop(0); }

  /// false when the queue is full (the event is dropped and counted).
  bool push(const Event& e) {
    {
      const std::lock_guard lock(mutex_);
      if (queue_.size() >= capacity_) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
      queue_.push_back(e);
    }
    wake_.notify_one();
    return true;
  }

  void stop(double linger_s) {
    {
      const std::lock_guard lock(mutex_);
      if (stopping_) return;
      stopping_ = true;
      linger_s_ = linger_s;
    }
    wake_.notify_one();
    if (thread_.joinable()) thread_.join();
  }

  json counters() const {
    json c = backend_->counters();
    c["queue_dropped"] = dropped_.load(std::memory_order_relaxed);
    c["publish_errors"] = errors_.load(std::memory_order_relaxed);
    if (const std::lock_guard lock(error_mutex_); !last_error_.empty())
      c["last_error"] = last_error_;
    return c;
  }
  const char* name() const noexcept { return backend_->name(); }

 private:
  void run() {
    std::unique_lock lock(mutex_);
    for (;;) {
      wake_.wait_for(lock, std::chrono::milliseconds(50),
                     [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) {
        if (stopping_) break;
        lock.unlock();
        guarded([this] { backend_->idle(); });
        lock.lock();
        continue;
      }
      Event e = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      guarded([&] { backend_->publish(e); });
      lock.lock();
    }
    const double linger = linger_s_;
    lock.unlock();
    guarded([&] { backend_->flush(linger); });
  }
  template <class F>
  void guarded(F&& f) {
    try {
      f();
    } catch (const std::exception& ex) {
      errors_.fetch_add(1, std::memory_order_relaxed);
      const std::lock_guard lock(error_mutex_);
      last_error_ = ex.what();
    }
  }

  std::unique_ptr<Backend> backend_;
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Event> queue_;
  bool stopping_ = false;
  double linger_s_ = 0;
  std::atomic<std::uint64_t> dropped_{0}, errors_{0};
  mutable std::mutex error_mutex_;
  std::string last_error_;
  std::thread thread_;  // last: started once everything above exists
};

}  // namespace
}  // namespace argonaut::fleet

struct argonaut_fleet {
  std::vector<std::unique_ptr<argonaut::fleet::Worker>> workers;
};

extern "C" {

int argonaut_fleet_abi_version(void) {
  return ARGONAUT_FLEET_ABI_VERSION;
}

argonaut_fleet* argonaut_fleet_open(const char* fleet_json, const char* robot,
                                    argonaut_fleet_command_fn on_command, void* user, char* err,
                                    size_t err_len) {
  using namespace argonaut::fleet;
  try {
    const json j = json::parse(fleet_json ? fleet_json : "");
    const FleetConfig c = parse_fleet_config(j, robot ? robot : "");
    auto via = [&](const char* name) {
      return [on_command, user, name](const Command& cmd) {
        if (!on_command) return;
        const json cj = command_to_json(cmd, name);
        on_command(user, cj.dump(-1, ' ', false, json::error_handler_t::replace).c_str());
      };
    };
    auto f = std::make_unique<argonaut_fleet>();
    const auto cap = static_cast<std::size_t>(c.queue_events);
    // Each bridge starts fully or the open fails (and the ones started are stopped again).
    if (c.dds)
      f->workers.push_back(std::make_unique<Worker>(make_dds_backend(*c.dds, c, via("dds")), cap));
    if (c.mqtt)
      f->workers.push_back(
          std::make_unique<Worker>(make_mqtt_backend(*c.mqtt, c, via("mqtt")), cap));
    if (c.foxglove)
      f->workers.push_back(
          std::make_unique<Worker>(make_foxglove_backend(*c.foxglove, c, via("foxglove")), cap));
    return f.release();
  } catch (const std::exception& e) {
    copy_text(e.what(), err, err_len);
    return nullptr;
  } catch (...) {
    copy_text("fleet: unknown error", err, err_len);
    return nullptr;
  }
}

int argonaut_fleet_publish(argonaut_fleet* fleet, const char* event_json) {
  using namespace argonaut::fleet;
  if (!fleet || !event_json) return 0;
  try {
    const json j = json::parse(event_json, nullptr, false);
    if (j.is_discarded()) return 0;
    const auto e = event_from_json(j);
    if (!e) return 0;
    int rc = 1;
    for (auto& w : fleet->workers)
      if (!w->push(*e)) rc = -1;
    return rc;
  } catch (...) {
    return -1;  // out of memory: nothing queued
  }
}

size_t argonaut_fleet_counters(const argonaut_fleet* fleet, char* out, size_t out_len) {
  using namespace argonaut::fleet;
  try {
    json c = json::object();
    if (fleet)
      for (const auto& w : fleet->workers) c[w->name()] = w->counters();
    const std::string s = c.dump(-1, ' ', false, json::error_handler_t::replace);
    copy_text(s, out, out_len);
    return s.size();
  } catch (...) {
    copy_text("{}", out, out_len);
    return 2;
  }
}

void argonaut_fleet_stop(argonaut_fleet* fleet, double linger_s) {
  if (!fleet) return;
  for (auto& w : fleet->workers) w->stop(linger_s);
}

void argonaut_fleet_close(argonaut_fleet* fleet, double linger_s) {
  if (!fleet) return;
  for (auto& w : fleet->workers) w->stop(linger_s);
  delete fleet;
}

}  // extern "C"
