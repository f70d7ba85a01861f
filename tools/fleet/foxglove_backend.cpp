// The foxglove bridge: not built yet (helper "foxglove" owns this file).
#include <stdexcept>

#include "backend.hpp"

namespace argonaut::fleet {

std::unique_ptr<Backend> make_foxglove_backend(const FoxgloveConfig&, const FleetConfig&,
                                           CommandSink) {
  throw std::runtime_error("fleet.foxglove: this build has no foxglove bridge yet");
}

}  // namespace argonaut::fleet
