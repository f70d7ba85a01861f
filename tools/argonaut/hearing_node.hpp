// The hearing node of a robot (DESIGN.md section 2, composed in tools/): microphone-array audio
// into the hearing pipeline (hearing_pipeline.hpp: phonemes' streaming receiver decodes
// messages, direction's CueLocator finds each sender's bearing over exactly the message's span
// and tones, as listen --array does); both events go out on the sensor network encoded by their
// module's wire.hpp, and the hearing module's Modbus register map is kept up to date
// (docs/DEMO.md lists it register by register).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <system_error>
#include <vector>

#include <argonaut/audio/block.hpp>
#include <argonaut/direction.hpp>
#include <argonaut/phonemes.hpp>
#include <argonaut/phonemes/wire.hpp>
#include <argonaut/sensornet/modbus.hpp>
#include <argonaut/sensornet/node.hpp>

#include "hearing_pipeline.hpp"

namespace argonaut::tools {

/// Sensor-network subjects of the hearing node's events.
inline constexpr std::uint16_t kSubjectBearing = 0x0201;  ///< direction::encode(BearingEvent)
inline constexpr std::uint16_t kSubjectHeard = 0x0202;    ///< phonemes::encode(Frame)

// ---------------------------------------------------------------------------------------------
// The hearing module's Modbus register map (input registers, function 0x04), version 1.
// ---------------------------------------------------------------------------------------------
namespace hearing_map {
inline constexpr std::uint16_t kVersion = 0;       ///< map version (1)
inline constexpr std::uint16_t kBearingCount = 1;  ///< bearing events so far (mod 65536)
inline constexpr std::uint16_t kMessageCount = 2;  ///< messages decoded so far (mod 65536)
inline constexpr std::uint16_t kSlotsValid = 3;    ///< bearing slots in use (0..kSlots)
inline constexpr std::uint16_t kSlot0 = 4;         ///< first bearing slot
inline constexpr std::uint16_t kSlots = 4;         ///< slot 0 the latest event, then older ones
inline constexpr std::uint16_t kSlotSize = 8;
// offsets inside a slot
inline constexpr std::uint16_t kAzimuthRobot = 0;  ///< int16, deg x 100, robot frame
inline constexpr std::uint16_t kAzimuthArray = 1;  ///< int16, deg x 100, array frame
inline constexpr std::uint16_t kConfidence = 2;    ///< 0..1000
inline constexpr std::uint16_t kTrack = 3;         ///< track id
inline constexpr std::uint16_t kAgeMs = 4;         ///< ms since the event (saturates at 65535)
inline constexpr std::uint16_t kFlags = 5;         ///< bit 0 mirrored
inline constexpr std::uint16_t kLevel = 6;         ///< int16, dBFS x 100
inline constexpr std::uint16_t kMessage = kSlot0 + kSlots * kSlotSize;  ///< 36
inline constexpr std::uint16_t kMsgFlags = kMessage + 0;  ///< bit 0 valid, 1 ok, 2 more follows
inline constexpr std::uint16_t kMsgFrom = kMessage + 1;
inline constexpr std::uint16_t kMsgTo = kMessage + 2;
inline constexpr std::uint16_t kMsgLength = kMessage + 3;  ///< text bytes (all, even if cut)
inline constexpr std::uint16_t kMsgSnr = kMessage + 4;     ///< int16, dB x 100
inline constexpr std::uint16_t kMsgAgeMs = kMessage + 5;   ///< ms since the message ended
inline constexpr std::uint16_t kMsgText = kMessage + 6;    ///< 42: text, 2 bytes per register
inline constexpr std::uint16_t kMsgTextRegisters = 32;     ///< 64 bytes; high byte first
inline constexpr std::uint16_t kSize = kMsgText + kMsgTextRegisters;  ///< 74 registers
}  // namespace hearing_map

/// Fills `regs` (at least hearing_map::kSize registers) from the latest bearing events (newest
/// first, at most kSlots used) and the last decoded message, with ages against `now_s` on the
/// stream clock. @throws std::invalid_argument if regs is too small.
void fill_hearing_registers(std::span<std::uint16_t> regs,
                            std::span<const direction::BearingEvent> latest_first,
                            const phonemes::HeardMessage* message, double now_s,
                            std::uint16_t bearing_count, std::uint16_t message_count);

/// What the hearing node reports for each decoded frame (for printing and logs).
struct HeardReport {
  phonemes::Frame frame;
  bool for_us = false;
  std::optional<direction::BearingEvent> bearing;
  std::size_t bearing_bytes = 0, message_bytes = 0;  ///< payloads published (0: not sent)
  std::error_code bearing_error, message_error;
};

class HearingNode final : public phonemes::FrameSink {
 public:
  /// `address`: this robot's phoneme address; frames to it or to broadcast are acted on.
  /// `clock`: the robot's clock for register ages (HearingPipeline; default the stream clock).
  HearingNode(const phonemes::Profile& profile, double rate_hz,
              const direction::ArrayGeometry& geometry, std::uint8_t address,
              SecondsClock clock = {});
  /// Events go out on this node to `dst` (setup-time; optional).
  void attach_bus(sensornet::Node& node, sensornet::Address dst);
  /// One block of the array's audio (every channel; the receiver listens to channel 0).
  void process(const audio::BlockView& block);
  void flush();
  /// Refreshes the register bank's input registers (ages against now_s).
  void update_registers(double now_s);
  [[nodiscard]] sensornet::RegisterBank& registers() noexcept { return bank_; }
  [[nodiscard]] const phonemes::Receiver& receiver() const noexcept {
    return *pipeline_.receiver();
  }
  [[nodiscard]] HearingPipeline& pipeline() noexcept { return pipeline_; }

  std::function<void(const HeardReport&)> on_heard;

  /// A frame decoded elsewhere on the same stream: handled as the node's own receiver's.
  void on_frame(const phonemes::Frame& frame) override { pipeline_.on_frame(frame); }

 private:
  void heard(const HeardEvent& ev);

  HearingPipeline pipeline_;
  sensornet::Node* bus_ = nullptr;
  sensornet::Address dst_{};
  sensornet::RegisterBank bank_{0, hearing_map::kSize};
  std::vector<direction::BearingEvent> latest_;  // newest first
  std::optional<phonemes::HeardMessage> last_message_;
  std::uint16_t bearing_count_ = 0, message_count_ = 0;
  std::array<std::byte, phonemes::kHeardWireMaxSize> buf_{};
};

}  // namespace argonaut::tools
