// The program's side of the fleet plugin (tools/fleet/fleet_abi.h): finds and loads
// libargonaut_fleet.so when a config has a "fleet" section, and starts its bridges. Events go in
// as the runtime's JSON log lines; commands come out as JSON objects (tools/fleet/events.hpp).
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

struct argonaut_fleet;

namespace argonaut::tools {

class FleetClient {
 public:
  /// Called on a bridge's thread with {"command": "twist" | "goal" | "estop" | "say", ...,
  /// "via": "dds" | "mqtt" | "foxglove"}: thread-safe, never blocking (post it to your loop).
  using OnCommand = std::function<void(const nlohmann::json& command)>;

  /// Loads the plugin (ARGONAUT_FLEET_PLUGIN, else next to the program, else the install's
  /// lib/argonaut) and starts the bridges `fleet_json` names. @throws InputError saying why
  /// (no plugin, a bridge that cannot start).
  static std::unique_ptr<FleetClient> open(const std::string& fleet_json,
                                           const std::string& robot, OnCommand on_command);
  ~FleetClient();
  FleetClient(const FleetClient&) = delete;
  FleetClient& operator=(const FleetClient&) = delete;

  /// Queues a log line for every bridge; never blocks. false when a bridge's queue was full
  /// (dropped there and counted in its counters). Lines that are no fleet event are ignored.
  bool publish(const nlohmann::json& event);
  /// {"dds": {...}, "mqtt": {...}, "foxglove": {...}}: each bridge's counters and endpoint
  /// (after close(): the final ones).
  [[nodiscard]] nlohmann::json counters() const;
  /// Delivers what is queued (at most linger_s) and stops the bridges; idempotent.
  void close(double linger_s = 1.0);
  /// The plugin file that was loaded.
  [[nodiscard]] const std::string& plugin_path() const noexcept { return path_; }

  struct Api;  // the plugin's entry points

 private:
  FleetClient() = default;
  static void trampoline(void* user, const char* command_json);

  const Api* api_ = nullptr;
  argonaut_fleet* fleet_ = nullptr;
  OnCommand on_command_;
  nlohmann::json final_ = nlohmann::json::object();  ///< the counters at close()
  std::string path_;
};

}  // namespace argonaut::tools
