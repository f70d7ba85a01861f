#include "hearing_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace argonaut::tools {

namespace {

std::size_t history_frames(const HearingConfig& c, double rate_hz) {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz))
    throw std::invalid_argument("the hearing pipeline needs a sample rate > 0, got " +
                                std::to_string(rate_hz));
  const double want = std::ceil(c.history_s * rate_hz);
  if (!(want >= 1) || !std::isfinite(want))
    throw std::invalid_argument("the hearing pipeline's history must hold at least one sample");
  auto frames = static_cast<std::size_t>(want);
  const auto known = static_cast<std::size_t>(std::max<std::int64_t>(c.frames_hint, 0));
  if (known > 0 && known < frames) frames = known;  // a short file fits whole
  return frames;
}

}  // namespace

direction::EstimatorConfig hearing_locator_config(double rate_hz, double temperature_c) {
  direction::EstimatorConfig cfg = direction::CueLocator::default_config(rate_hz);
  cfg.temperature_c = temperature_c;
  if (rate_hz < 24000) cfg.frame_samples = 512;
  return cfg;
}

HearingPipeline::HearingPipeline(double rate_hz, const direction::ArrayGeometry& geometry,
                                 const HearingConfig& config, SecondsClock clock)
    : config_(config),
      rate_hz_(rate_hz),
      clock_(std::move(clock)),
      locator_(std::make_unique<direction::CueLocator>(
          geometry, hearing_locator_config(rate_hz, config.temperature_c), config.estimator)),
      history_(geometry.size(), history_frames(config, rate_hz)) {
  for (std::size_t c = 0; c < geometry.size(); ++c) {
    span_.push_back(std::make_unique_for_overwrite<float[]>(history_.capacity()));
    span_out_.push_back(span_.back().get());
    span_in_.push_back(span_.back().get());
  }
}

HearingPipeline::HearingPipeline(const phonemes::Profile& profile, double rate_hz,
                                 const direction::ArrayGeometry& geometry,
                                 const HearingConfig& config, SecondsClock clock)
    : HearingPipeline(rate_hz, geometry, config, std::move(clock)) {
  if (config.receiver_channel >= geometry.size())
    throw std::invalid_argument("the receiver's channel " +
                                std::to_string(config.receiver_channel) + " is not one of the " +
                                std::to_string(geometry.size()) + " microphones");
  phonemes::ReceiverOptions ro;
  ro.channel = config.receiver_channel;
  receiver_ = std::make_unique<phonemes::Receiver>(profile, rate_hz, ro);
}

HearingPipeline::~HearingPipeline() = default;

void HearingPipeline::process(const audio::BlockView& block) {
  if (block.channels() != history_.channels())
    throw std::invalid_argument("the audio has " + std::to_string(block.channels()) +
                                " channel(s) but the array has " +
                                std::to_string(history_.channels()) + " microphones");
  if (std::abs(block.sample_rate_hz - rate_hz_) > 1e-6 * rate_hz_)
    throw std::invalid_argument("the audio is at " + std::to_string(block.sample_rate_hz) +
                                " Hz but the hearing pipeline at " + std::to_string(rate_hz_) +
                                " Hz");
  history_.write(block.channel.data(), block.frames, block.first_frame);
  stream_end_ = block.first_frame + static_cast<std::int64_t>(block.frames);
  if (receiver_) receiver_->process(block, *this);
}

void HearingPipeline::flush() {
  if (receiver_) receiver_->flush(*this);
}

std::int64_t HearingPipeline::run(BlockSource& source) {
  if (source.channels() != history_.channels())
    throw std::invalid_argument("the audio has " + std::to_string(source.channels()) +
                                " channel(s) but the array describes " +
                                std::to_string(history_.channels()) +
                                " microphones (one channel per microphone, in the same order)");
  if (std::abs(source.sample_rate_hz() - rate_hz_) > 1e-6 * rate_hz_)
    throw std::invalid_argument("the audio is at " + std::to_string(source.sample_rate_hz()) +
                                " Hz but the hearing pipeline at " + std::to_string(rate_hz_) +
                                " Hz");
  std::int64_t frames = 0;
  while (const audio::BlockView* block = source.next()) {
    process(*block);
    frames += static_cast<std::int64_t>(block->frames);
  }
  flush();
  return frames;
}

Located HearingPipeline::locate(const phonemes::Frame& frame) {
  const direction::Cue cue = cue_from_frame(frame, rate_hz_);
  Located out;
  const std::int64_t b = std::max(cue.first_frame, history_.begin_frame());
  const std::int64_t e = std::min(cue.end_frame, history_.end_frame());
  if (e <= b || !history_.read(b, e, span_out_.data())) return out;
  audio::BlockView view;
  view.channel = std::span<const float* const>(span_in_.data(), span_in_.size());
  view.frames = static_cast<std::size_t>(e - b);
  view.sample_rate_hz = rate_hz_;
  view.first_frame = b;
  out.bearing = locator_->locate(view, cue);
  out.partial = b > cue.first_frame;
  if (out.bearing) out.bearing->track = frame.from;  // one track per sender address
  return out;
}

void HearingPipeline::on_frame(const phonemes::Frame& f) {
  HeardEvent ev;
  ev.frame = f;
  ev.cue = cue_from_frame(f, rate_hz_);
  ev.for_us = f.ok && (f.to == config_.address || f.to == phonemes::kBroadcast);
  ev.located = config_.locate == LocateFrames::every || ev.for_us;
  if (ev.located) ev.where = locate(f);
  ev.heard_s = now_s();
  if (on_heard) on_heard(ev);
}

double HearingPipeline::now_s() const {
  if (clock_) return clock_();
  return static_cast<double>(stream_end_) / rate_hz_;
}

}  // namespace argonaut::tools
