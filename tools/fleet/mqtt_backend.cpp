// The mqtt bridge: not built yet (helper "mqtt" owns this file).
#include <stdexcept>

#include "backend.hpp"

namespace argonaut::fleet {

std::unique_ptr<Backend> make_mqtt_backend(const MqttConfig&, const FleetConfig&,
                                           CommandSink) {
  throw std::runtime_error("fleet.mqtt: this build has no mqtt bridge yet");
}

}  // namespace argonaut::fleet
