#include "argonaut/sensornet/clock.hpp"

namespace argonaut::sensornet {

namespace {
class SteadyTime final : public TimeSource {
 public:
  [[nodiscard]] Clock::time_point now() const noexcept override { return Clock::now(); }
};
}  // namespace

const TimeSource& steady_time() noexcept {
  static const SteadyTime clock;  // function-local: usable from other static initialisers
  return clock;
}

}  // namespace argonaut::sensornet
