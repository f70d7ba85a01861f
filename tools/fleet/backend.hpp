// One fleet bridge inside the plugin (DDS, MQTT or Foxglove). fleet_plugin.cpp runs each on a
// worker thread of its own behind a bounded queue, so a bridge may take its time in publish()
// (a broker that is down, a slow client) without ever blocking the robot.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "events.hpp"
#include "fleet_config.hpp"

namespace argonaut::fleet {

/// Hands a command from the fleet to the robot. Thread-safe; never blocks.
using CommandSink = std::function<void(const Command&)>;

class Backend {
 public:
  virtual ~Backend() = default;
  /// "dds", "mqtt" or "foxglove".
  [[nodiscard]] virtual const char* name() const noexcept = 0;
  /// Called on this bridge's worker thread only, one event at a time.
  virtual void publish(const Event& e) = 0;
  /// Called on the worker thread when the queue is empty (at most every 50 ms): reconnects,
  /// periodic state (e.g. MQTT's retained status), housekeeping.
  virtual void idle() {}
  /// Called on the worker thread before the bridge is destroyed: deliver what is pending,
  /// waiting at most linger_s.
  virtual void flush(double linger_s) { (void)linger_s; }
  /// Counters and the endpoint ("ws://127.0.0.1:8765", "mqtt://127.0.0.1:1883", "dds domain 7")
  /// as JSON. Called from any thread: the bridge makes it thread-safe (atomics).
  [[nodiscard]] virtual nlohmann::json counters() const = 0;
};

/// Each throws std::runtime_error when the bridge cannot start (a port taken, a bad Cyclone
/// config). A broker that is not there yet is not such an error: MQTT reconnects.
std::unique_ptr<Backend> make_dds_backend(const DdsConfig& c, const FleetConfig& fleet,
                                          CommandSink commands);
std::unique_ptr<Backend> make_mqtt_backend(const MqttConfig& c, const FleetConfig& fleet,
                                           CommandSink commands);
std::unique_ptr<Backend> make_foxglove_backend(const FoxgloveConfig& c, const FleetConfig& fleet,
                                               CommandSink commands);

}  // namespace argonaut::fleet
