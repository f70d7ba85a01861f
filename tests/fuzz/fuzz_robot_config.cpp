// fuzz: direction
// robot.json's parser (tools/argonaut/robot_config.cpp, built into this target by
// tests/fuzz/CMakeLists.txt) must only ever throw RobotConfigError, never crash or hang, and a
// config it accepts must be usable: the array it built has 2..16 microphones and the seeking
// config validates. Seeds: tests/fuzz/seeds/fuzz_robot_config/ (the shipped examples, written by
// `tools_robot_config_test --gtest_filter=FuzzSeeds.*` with ARGONAUT_FUZZ_SEEDS_DIR set).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "robot_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace argonaut::tools;
  try {
    const RobotConfig c =
        parse_robot_config(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
    if (c.array && (c.array->size() < 2 || c.array->size() > 16)) __builtin_trap();
    c.seek.validate();  // throws std::invalid_argument: not caught below, so a finding
  } catch (const RobotConfigError&) {
  }
  return 0;
}
