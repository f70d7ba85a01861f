// What `argonaut robot` plugs into its runtime (robot_runtime.hpp RuntimeHooks): the motor
// drivers of robot.json's "motor" (sim: SimMotorDriver, modbus: ModbusMotorDriver with the
// register map parsed here) and the live capture source of "audio": {"source": "live"}.
#pragma once

#include <string>

#include "motor_modbus.hpp"
#include "robot_config.hpp"
#include "robot_runtime.hpp"

namespace argonaut::tools {

/// robot.json's motor.map, strictly: every unknown key and bad value names its path
/// ("robot.json: motor.map.right.unit: ..."). @throws RobotConfigError.
[[nodiscard]] ModbusMotorMap parse_modbus_motor_map(const std::string& map_json,
                                                    const std::string& file);

/// Checks what the runtime will build from the config but robot_config does not parse itself
/// (the Modbus map): --check runs it. @throws RobotConfigError.
void check_robot_drivers(const RobotConfig& config);

/// The hooks for the drivers and devices of this build.
[[nodiscard]] RuntimeHooks robot_hooks();

}  // namespace argonaut::tools
