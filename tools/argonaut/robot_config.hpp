// robot.json: the one config file of `argonaut robot` (docs/ROBOT.md documents it field by
// field). Parsed strictly: every unknown key and every bad value is an error naming its key path
// ("robot.json: buses[1].baud: must be > 0"), so a typo never silently falls back to a default.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <argonaut/direction/geometry.hpp>
#include <argonaut/motion/seeking.hpp>
#include <argonaut/motion/types.hpp>

#include "fleet_config.hpp"

namespace argonaut::tools {

/// A bad robot.json: the message is "<file>: <key path>: <reason>".
class RobotConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// robot.json cannot be read (missing, unreadable, too large to be one): an input error.
class RobotConfigReadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class BusKind { serial, can, tcp, loopback };

/// One sensornet medium (sensornet's links: StreamLink, Rs485Link, CanLink, LoopbackLink).
struct BusConfig {
  std::string name;  ///< unique; nodes name the buses they attach to
  BusKind kind = BusKind::loopback;
  // serial (RS-232, a pty, RS-485 with "rs485": true)
  std::string path;
  std::uint32_t baud = 115200;
  std::uint32_t pace_baud = 0;  ///< emulate a line rate on a pty (0: unpaced)
  bool rs485 = false;           ///< the kernel's RS-485 mode (TIOCSRS485)
  // can
  std::string interface;  ///< SocketCAN interface, e.g. "can0"
  // tcp
  std::string host;
  std::uint16_t port = 0;
  bool listen = false;  ///< accept one peer on host:port instead of connecting
};

/// Where the hearing node's audio comes from.
enum class AudioSource { live, file, simulated };

/// A simulated caller for `"source": "simulated"`: its calls rendered through a shoebox room to
/// the robot's array at its start pose (open loop: the audio does not follow the robot).
struct SimulatedAudio {
  std::string text = "B, come to me";
  int from = 1;                               ///< the caller's phoneme address
  double caller_x_m = 1.5, caller_y_m = 4.5;  ///< in the room
  double robot_x_m = 5.5, robot_y_m = 2.0, robot_yaw_deg = 70;
  double room_x_m = 8, room_y_m = 6, room_z_m = 3;
  double rt60_s = 0.3;
  double snr_db = 30;
  int calls = 2;
  double first_call_s = 0.5;
  double period_s = 3.0;
  double tail_s = 1.0;  ///< silence after the last call
  std::uint64_t seed = 1;
};

struct AudioConfig {
  AudioSource source = AudioSource::simulated;
  std::string capture_device = "default";  ///< live: a PortAudio device name or index
  double rate_hz = 48000;
  int channels = 0;  ///< 0: the array's microphone count
  std::string speaker_device = "default";
  std::string file;      ///< source "file": a WAV/FLAC path, "-" for standard input
  bool realtime = true;  ///< feed a file or the simulation at the pace of a device
  SimulatedAudio simulated;
};

enum class MotorKind { sim, modbus };

struct MotorConfig {
  MotorKind driver = MotorKind::sim;
  std::string port;             ///< modbus: the RS-485 device
  std::uint32_t baud = 115200;  ///< modbus
  std::string map_json;         ///< modbus: the register map, kept as JSON for ModbusMotorMap
};

struct HearingNodeConfig {
  std::string address;  ///< sensornet address of the hearing node
  std::vector<std::string> buses;
  std::string publish_to;           ///< the motion node's address (events go there)
  double heartbeat_period_s = 0.1;  ///< its stream-clock heartbeat to the motion node
};

struct MotionNodeConfig {
  std::string address;
  std::vector<std::string> buses;
  std::string hearing;  ///< the hearing node's address (its heartbeats are watched)
};

struct CentralNodeConfig {
  int telemetry_port = -1;  ///< -1: no telemetry server; 0: an ephemeral port
  /// The telemetry server's address (numeric); any other than loopback needs telemetry_token.
  std::string telemetry_bind = "127.0.0.1";
  /// Non-empty (16..256 characters): every client sends it first (sensornet's
  /// TelemetryOptions::token), as `argonaut bus` has it.
  std::string telemetry_token;
  /// With buses, the central node is a sensornet node of its own (at `address`) that logs what
  /// the others broadcast (the motion node's status); without, it is the log of this process.
  std::string address;
  std::vector<std::string> buses;
};

/// "teleop": the wheels follow twist commands from the fleet (each held for twist_valid_s, then
/// the wheels stop); "seek" drives to the caller; "idle" keeps them stopped.
enum class BehaviourKind { seek, idle, teleop };

struct TeleopConfig {
  double twist_valid_s = 0.5;  ///< a twist moves the wheels this long unless renewed
};

/// phonemes.link: the acoustic link layer (phonemes::Link) on the robot's speaker and hearing
/// node: acknowledged messages ("say N text" on stdin, the fleet's say). Needs live audio.
/// The defaults suit live audio (docs/ROBOT.md, "Messages between robots"): a robot senses
/// another's frame only about 0.7 s after that one decided to speak (the speaker's 0.5 s buffer,
/// the capture's latency, the preamble), so back-off windows shorter than that (phonemes'
/// defaults, 0.3 to 2.4 s) let two robots that start together collide again on their retries.
struct LinkSettings {
  int max_attempts = 6;        ///< transmissions of one message (first and retries)
  double ack_timeout_s = 2.5;  ///< after a transmission ends, before a retry
  double backoff_min_s = 1.0;  ///< the first retry's back-off window (then doubling)
  double backoff_max_s = 4.0;  ///< the largest window
};

struct SafetyConfig {
  double bearing_stale_s = 6.0;    ///< moving without a fresh bearing for this long stops
  double heartbeat_stale_s = 0.5;  ///< the hearing node silent for this long stops
  double control_period_s = 0.02;  ///< the motion node's tick
  double command_valid_s = 0.2;    ///< each wheel command's valid-for (the motor's watchdog)
};

struct RobotConfig {
  std::string file = "robot.json";  ///< for messages
  std::string name;
  std::string address;  ///< the robot's sensornet address (the e-stop's source)
  std::optional<direction::ArrayGeometry> array;
  std::string array_json;  ///< the array as direction::ArrayGeometry::to_json()
  AudioConfig audio;
  std::string profile = "default";
  int phoneme_address = 2;
  motion::DriveGeometry wheels{};
  motion::WheelLimits limits{};
  double max_wheel_accel_rad_s2 = 40;
  std::vector<BusConfig> buses;
  MotorConfig motor;
  std::optional<HearingNodeConfig> hearing;
  std::optional<MotionNodeConfig> motion;
  std::optional<CentralNodeConfig> central;
  BehaviourKind behaviour = BehaviourKind::idle;
  motion::SeekingConfig seek;  ///< geometry, limits and control period filled from above
  TeleopConfig teleop;
  std::optional<LinkSettings> link;  ///< phonemes.link (absent: no speaker, no link)
  SafetyConfig safety;
  /// "fleet": the DDS, MQTT and Foxglove bridges (docs/FLEET.md), started from the fleet
  /// plugin (fleet_client.hpp). fleet_json is the section's text, as the plugin takes it.
  std::optional<fleet::FleetConfig> fleet;
  std::string fleet_json;

  [[nodiscard]] const BusConfig* bus(std::string_view name) const noexcept;
};

/// Parses robot.json text; `file` names it in messages. @throws RobotConfigError.
[[nodiscard]] RobotConfig parse_robot_config(std::string_view text,
                                             const std::string& file = "robot.json");
/// Reads and parses a file (relative paths inside stay as written). @throws
/// RobotConfigReadError when it cannot be read, RobotConfigError when it is wrong.
[[nodiscard]] RobotConfig load_robot_config(const std::string& path);

}  // namespace argonaut::tools
