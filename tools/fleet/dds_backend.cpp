// The dds bridge: not built yet (helper "dds" owns this file).
#include <stdexcept>

#include "backend.hpp"

namespace argonaut::fleet {

std::unique_ptr<Backend> make_dds_backend(const DdsConfig&, const FleetConfig&,
                                           CommandSink) {
  throw std::runtime_error("fleet.dds: this build has no dds bridge yet");
}

}  // namespace argonaut::fleet
