// Checksums used on the wire. Both are table-driven, O(n), RT-safe (no allocation).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace argonaut::sensornet {

/// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78, init 0xFFFFFFFF, final xor 0xFFFFFFFF).
/// crc32c("123456789") == 0xE3069283. `seed` continues a previous result.
[[nodiscard]] std::uint32_t crc32c(std::span<const std::byte> data,
                                   std::uint32_t seed = 0) noexcept;

/// CRC-16/MODBUS (reflected 0xA001, init 0xFFFF, no final xor); sent low byte first.
/// crc16_modbus("123456789") == 0x4B37.
[[nodiscard]] std::uint16_t crc16_modbus(std::span<const std::byte> data) noexcept;

}  // namespace argonaut::sensornet
