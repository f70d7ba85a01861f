// fuzz: direction
// decode() must never crash and anything it accepts must re-encode to the same bytes; the array
// JSON parser must only ever throw std::invalid_argument.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string_view>

#include "argonaut/direction/geometry.hpp"
#include "argonaut/direction/wire.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace argonaut::direction;
  const auto* bytes = reinterpret_cast<const std::byte*>(data);
  if (auto e = decode(std::span<const std::byte>(bytes, size))) {
    std::byte out[kBearingWireSize];
    if (encode(*e, out) != kBearingWireSize || std::memcmp(out, data, kBearingWireSize) != 0)
      __builtin_trap();
  }
  try {
    (void)ArrayGeometry::from_json(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
