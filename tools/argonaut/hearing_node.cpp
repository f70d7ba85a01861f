#include "hearing_node.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace argonaut::tools {

namespace {
std::uint16_t s16(double v) noexcept {
  const double c = std::clamp(std::round(v), -32768.0, 32767.0);
  return static_cast<std::uint16_t>(static_cast<std::int16_t>(c));
}
std::uint16_t u16(double v) noexcept {
  if (!(v > 0)) return 0;
  return static_cast<std::uint16_t>(std::min(std::round(v), 65535.0));
}
}  // namespace

void fill_hearing_registers(std::span<std::uint16_t> regs,
                            std::span<const direction::BearingEvent> latest,
                            const phonemes::HeardMessage* m, double now_s,
                            std::uint16_t bearing_count, std::uint16_t message_count) {
  using namespace hearing_map;
  if (regs.size() < kSize)
    throw std::invalid_argument("the hearing register map needs " + std::to_string(kSize) +
                                " registers, the bank has " + std::to_string(regs.size()));
  std::fill(regs.begin(), regs.begin() + kSize, std::uint16_t{0});
  regs[kVersion] = 1;
  regs[kBearingCount] = bearing_count;
  regs[kMessageCount] = message_count;
  const std::size_t n = std::min<std::size_t>(latest.size(), kSlots);
  regs[kSlotsValid] = static_cast<std::uint16_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    const direction::BearingEvent& e = latest[i];
    const std::size_t s = kSlot0 + i * kSlotSize;
    regs[s + kAzimuthRobot] = s16(direction::rad_to_deg(e.azimuth_robot_rad) * 100);
    regs[s + kAzimuthArray] = s16(direction::rad_to_deg(e.azimuth_array_rad) * 100);
    regs[s + kConfidence] = u16(static_cast<double>(e.confidence) * 1000);
    regs[s + kTrack] = e.track;
    regs[s + kAgeMs] = u16((now_s - e.time_s()) * 1000);
    regs[s + kFlags] = e.mirrored ? 1 : 0;
    regs[s + kLevel] = s16(static_cast<double>(e.level_db) * 100);
  }
  if (m) {
    regs[kMsgFlags] = static_cast<std::uint16_t>(1u | (m->ok ? 2u : 0u) | (m->segment.segmented() ? 4u : 0u));
    regs[kMsgFrom] = m->from;
    regs[kMsgTo] = m->to;
    regs[kMsgLength] = static_cast<std::uint16_t>(m->length);
    regs[kMsgSnr] = s16(static_cast<double>(m->snr_db) * 100);
    regs[kMsgAgeMs] = u16((now_s - m->end_s()) * 1000);
    const std::size_t bytes = std::min<std::size_t>(m->length, 2u * kMsgTextRegisters);
    for (std::size_t i = 0; i < bytes; ++i) {
      const auto b = static_cast<std::uint16_t>(static_cast<unsigned char>(m->text_bytes[i]));
      regs[kMsgText + i / 2] =
          static_cast<std::uint16_t>(regs[kMsgText + i / 2] | (i % 2 == 0 ? b << 8 : b));
    }
  }
}

HearingNode::HearingNode(const phonemes::Profile& profile, double rate_hz,
                         const direction::ArrayGeometry& geometry, std::uint8_t address,
                         SecondsClock clock)
    : pipeline_(profile, rate_hz, geometry,
                HearingConfig{.address = address, .locate = LocateFrames::addressed},
                std::move(clock)) {
  latest_.reserve(hearing_map::kSlots + 1);
  fill_hearing_registers(bank_.input(), {}, nullptr, 0, 0, 0);
  pipeline_.on_heard = [this](const HeardEvent& ev) { heard(ev); };
}

void HearingNode::attach_bus(sensornet::Node& node, sensornet::Address dst) {
  bus_ = &node;
  dst_ = dst;
}

void HearingNode::process(const audio::BlockView& block) {
  pipeline_.process(block);
}

void HearingNode::flush() {
  pipeline_.flush();
}

void HearingNode::update_registers(double now_s) {
  fill_hearing_registers(bank_.input(), latest_, last_message_ ? &*last_message_ : nullptr, now_s,
                         bearing_count_, message_count_);
}

void HearingNode::heard(const HeardEvent& ev) {
  const phonemes::Frame& f = ev.frame;
  HeardReport r;
  r.frame = f;
  r.for_us = ev.for_us;
  if (f.ok) {
    const std::size_t n = phonemes::encode(f, buf_);
    last_message_ = phonemes::decode(std::span<const std::byte>(buf_.data(), n));
    ++message_count_;
    if (bus_ && n > 0) {
      r.message_error = bus_->publish(kSubjectHeard, std::span<const std::byte>(buf_.data(), n),
                                      sensornet::PublishOptions{.dst = dst_});
      if (!r.message_error) r.message_bytes = n;
    }
  }
  if (ev.for_us) {
    r.bearing = ev.where.bearing;
    if (r.bearing) {
      latest_.insert(latest_.begin(), *r.bearing);
      if (latest_.size() > hearing_map::kSlots) latest_.pop_back();
      ++bearing_count_;
      if (bus_) {
        std::array<std::byte, direction::kBearingWireSize> b{};
        const std::size_t n = direction::encode(*r.bearing, b);
        r.bearing_error = bus_->publish(kSubjectBearing, std::span<const std::byte>(b.data(), n),
                                        sensornet::PublishOptions{.dst = dst_});
        if (!r.bearing_error) r.bearing_bytes = n;
      }
    }
  }
  update_registers(ev.heard_s);
  if (on_heard) on_heard(r);
}

}  // namespace argonaut::tools
