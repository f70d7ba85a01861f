#include "live_link.hpp"

#include <thread>

namespace argonaut::tools {

struct LiveLink::Sink final : phonemes::FrameSink {
  LiveLink* self = nullptr;
  void on_frame(const phonemes::Frame& f) override { self->heard(f); }
};

LiveLink::LiveLink(const phonemes::Profile& profile, const phonemes::LinkConfig& config,
                   BlockSource& input, audio::LiveOutput& speaker,
                   std::function<void(const phonemes::Frame&)> others)
    : profile_(profile),
      link_(profile, config),
      input_(input),
      speaker_(speaker),
      others_(std::move(others)),
      receiver_(std::make_unique<phonemes::Receiver>(profile, input.sample_rate_hz())),
      sink_(std::make_unique<Sink>()),
      origin_(std::chrono::steady_clock::now()) {
  sink_->self = this;
}

LiveLink::~LiveLink() = default;

double LiveLink::now_s() const noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - origin_).count();
}

std::uint64_t LiveLink::underflows() const noexcept {
  const audio::LiveCounters c = speaker_.counters();
  return c.output_underflows + c.output_overflows;
}

void LiveLink::take(const audio::BlockView& block) {
  const double rate = block.sample_rate_hz;
  if (block.has_t0) {
    input_origin_s_ = std::chrono::duration<double>(block.t0 - origin_).count() -
                      static_cast<double>(block.first_frame) / rate;
    have_input_origin_ = true;
  } else if (!have_input_origin_) {
    // No ADC time: the block was captured just now (it is the newest in the ring).
    input_origin_s_ =
        now_s() -
        static_cast<double>(block.first_frame + static_cast<std::int64_t>(block.frames)) / rate;
    have_input_origin_ = true;
  }
  receiver_->process(block, *sink_);
}

void LiveLink::heard(const phonemes::Frame& frame) {
  const std::uint8_t self = link_.config().address;
  const bool ours = frame.from == self || frame.to == self || frame.to == phonemes::kBroadcast;
  if (frame.ok && ours && !frame.segment.segmented() && phonemes::parse_link_header(frame.text())) {
    link_.on_frame(frame, input_origin_s_ + frame.end_s());
  } else if (others_) {
    others_(frame);
  }
}

bool LiveLink::step() {
  bool busy_turn = false;
  while (!ended_ && input_.ready()) {
    const audio::BlockView* block = input_.next();
    if (block == nullptr) {
      ended_ = true;
      break;
    }
    take(*block);
    busy_turn = true;
  }
  const double now = now_s();
  link_.set_channel_busy(receiver_->in_reception(), now);
  if (!ended_) {
    if (auto message = link_.poll(now)) {
      const audio::Buffer sound =
          phonemes::synthesize(profile_, *message, speaker_.sample_rate_hz());
      speaker_.play(sound);  // returns once the device has played it
      const double end = now_s();
      link_.transmitted(end - sound.duration_s(), end);
      busy_turn = true;
    }
  }
  // Nothing was ready: a short nap instead of spinning (a hop is 21 ms at 48 kHz).
  if (!busy_turn && !ended_) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return !ended_;
}

void LiveLink::flush() {
  receiver_->flush(*sink_);
}

}  // namespace argonaut::tools
