// Consumer of argonaut::direction alone: an array geometry from JSON (nlohmann_json), an
// SRP-PHAT estimator (FFTW) and the wire codec.
#include <argonaut/direction.hpp>

#include <array>
#include <cstddef>
#include <cstdio>
#include <vector>

int main() {
  using namespace argonaut::direction;
  const ArrayGeometry geo = ArrayGeometry::square(0.15);
  auto estimator = make_estimator("SRP-PHAT", geo, EstimatorConfig{});
  if (!estimator) return 1;
  BearingEvent e;
  e.first_frame = 7;
  e.sample_rate_hz = 48000;
  e.azimuth_array_rad = 0.5f;
  std::array<std::byte, 256> wire{};
  const std::size_t n = encode(e, wire);
  const auto back = decode(std::span<const std::byte>(wire.data(), n));
  if (n == 0 || !back || back->first_frame != 7 || back->azimuth_array_rad != 0.5f) return 1;
  std::puts("consumer_direction: ok");
  return 0;
}
