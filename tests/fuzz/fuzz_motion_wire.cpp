// fuzz: motion
// Every motion decoder on every input: none may crash, and anything one accepts must re-encode to
// exactly the same bytes (decode accepts exactly the format). Seeds: tests/fuzz/seeds/
// fuzz_motion_wire/ (written by `motion_wire_test --gtest_filter=FuzzSeeds.*` with
// ARGONAUT_FUZZ_SEEDS_DIR set).
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "argonaut/motion/wire.hpp"

namespace {
template <class M>
void check(const M& m, const std::uint8_t* data, std::size_t size) {
  std::array<std::byte, argonaut::motion::kMotionWireMaxSize> out{};
  const std::size_t n = argonaut::motion::encode(m, out);
  if (n != size || std::memcmp(out.data(), data, n) != 0) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace argonaut::motion;
  const std::span<const std::byte> in(reinterpret_cast<const std::byte*>(data), size);
  if (auto m = decode_wheel_command(in)) check(*m, data, size);
  if (auto m = decode_odometry(in)) check(*m, data, size);
  if (auto m = decode_estop(in)) check(*m, data, size);
  if (auto m = decode_status(in)) check(*m, data, size);
  return 0;
}
