// Error codes of sensornet (STYLE.md section 3: std::error_code from a per-module enum class).
#pragma once

#include <system_error>

namespace argonaut::sensornet {

/// Steady-state errors. "Would block" is not a failure of the link: the caller tries again later
/// (libcyphal `IMedia::push` returning false).
enum class errc : int {
  ok = 0,
  would_block = 1,  ///< queue full; try again later
  link_down = 2,    ///< no usable link towards the destination
  payload_too_large = 3,
  bad_address = 4,  ///< malformed or out-of-range address
  bad_frame = 5,    ///< too short, wrong length or malformed header
  bad_crc = 6,
  bad_version = 7,  ///< unknown wire-format version
  bad_config = 8,
  timeout = 9,
  delivery_failed = 10,  ///< retries exhausted, or the frame was cut by a link failure
  modbus_illegal_function = 11,
  modbus_illegal_address = 12,
  modbus_illegal_value = 13,
  modbus_device_failure = 14,
  modbus_bad_response = 15,
  busy = 16,         ///< an operation is already in flight
  bus_off = 17,      ///< CAN controller in bus-off
  unsupported = 18,  ///< the port or kernel does not support the requested feature
  eof = 19,          ///< end of file: the port's other side closed (unplugged, socat gone)
};

const std::error_category& sensornet_category() noexcept;
inline std::error_code make_error_code(errc e) noexcept {
  return {static_cast<int>(e), sensornet_category()};
}

}  // namespace argonaut::sensornet

template <>
struct std::is_error_code_enum<argonaut::sensornet::errc> : std::true_type {};
