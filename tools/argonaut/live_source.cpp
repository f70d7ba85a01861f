#include "live_source.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "command.hpp"
#include "interrupt.hpp"

namespace argonaut::tools {

void add_live_options(CLI::App& cmd, LiveOptions& o) {
  cmd.add_flag("--live", o.live,
               "Read from an audio device (PortAudio) instead of files, until Ctrl-C or "
               "--seconds");
  cmd.add_option("--device", o.device,
                 "With --live: the device, by index or by name (a case-insensitive substring, "
                 "an exact name first); default: the default input. `argonaut devices` lists them");
  cmd.add_option("--rate", o.rate_hz, "With --live: sample rate, Hz")
      ->check(finite_range(8000, 384000, "Hz"))
      ->capture_default_str();
  cmd.add_option("--channels", o.channels,
                 "With --live: channels to capture (default 1, or one per microphone of --array)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{64}));
  cmd.add_option("--seconds", o.seconds,
                 "With --live: stop after this many seconds of audio (default: run until Ctrl-C)")
      ->check(finite_range(0.01, 1e7, "s"));
}

std::string device_hint(const std::string& what) {
  return what + " (`argonaut devices` lists the devices and their indices)";
}

namespace {
audio::LiveConfig config_for(const LiveOptions& o, std::size_t channels) {
  audio::LiveConfig c;
  c.device = o.device;
  c.channels = channels;
  c.sample_rate_hz = o.rate_hz;
  c.ring_s = LiveSource::kRingS;
  c.latency_s = LiveSource::kDeviceLatencyS;
  return c;
}
}  // namespace

LiveSource::LiveSource(const LiveOptions& options, std::size_t channels) {
  try {
    input_ = std::make_unique<audio::LiveInput>(config_for(options, channels));
    input_->start();
  } catch (const audio::DeviceError& e) {
    throw audio::DeviceError(device_hint(e.what()));
  }
  if (options.seconds > 0)
    limit_frames_ = std::max<std::int64_t>(1, std::llround(options.seconds * options.rate_hz));
  // Audio flows once the first block is in: a device may take a second or more to deliver
  // (the ALSA pulse plugin does), and callers announce "listening" only when it really is.
  first_ = next();
}

LiveSource::~LiveSource() {
  if (input_) input_->stop();
}

const audio::BlockView* LiveSource::next() {
  using std::chrono::milliseconds;
  if (first_) return std::exchange(first_, nullptr);
  std::size_t want = kHopFrames;
  if (limit_frames_ > 0) {
    if (delivered_ >= limit_frames_) return nullptr;
    want = static_cast<std::size_t>(
        std::min<std::int64_t>(static_cast<std::int64_t>(want), limit_frames_ - delivered_));
  }
  for (;;) {
    if (!stopping_ && stop_requested()) {
      stopping_ = true;
      input_->stop();  // the device's last buffer is in the ring once this returns
    }
    const audio::BlockView* v = nullptr;
    if (stopping_) {
      const std::size_t n = std::min(want, input_->available());
      if (n == 0) return nullptr;
      v = input_->read(n, milliseconds(0));
    } else {
      // Short waits, so that Ctrl-C is seen within 100 ms however slow the device.
      v = input_->read(want, milliseconds(100));
      if (!v && !input_->running())
        throw audio::DeviceError(name() + ": the device stopped delivering audio (PortAudio "
                                 "ended the stream: a device error, or the device is gone)");
    }
    if (v) {
      delivered_ += static_cast<std::int64_t>(v->frames);
      return v;
    }
  }
}

bool LiveSource::ready() const noexcept {
  if (first_ || stopping_ || stop_requested() || !input_->running()) return true;
  if (limit_frames_ > 0 && delivered_ >= limit_frames_) return true;
  const auto want = static_cast<std::size_t>(
      limit_frames_ > 0 ? std::min<std::int64_t>(static_cast<std::int64_t>(kHopFrames),
                                                 limit_frames_ - delivered_)
                        : static_cast<std::int64_t>(kHopFrames));
  return input_->available() >= want;
}

SourceCounters LiveSource::counters() const noexcept {
  const audio::LiveCounters c = input_->counters();
  SourceCounters s;
  s.overflows = c.input_overflows + c.ring_overrun_events;
  s.underflows = c.input_underflows;
  s.frames_lost = c.ring_overruns;
  return s;
}

void CounterReport::poll(std::int64_t stream_frame) {
  if (stream_frame < next_report_frame_) return;
  const SourceCounters c = source_.counters();
  if (c.overflows == reported_.overflows && c.underflows == reported_.underflows &&
      c.frames_lost == reported_.frames_lost)
    return;
  std::fprintf(stderr,
               "argonaut %s: %s: warning: at %.1f s: %llu overflow(s), %llu underflow(s), %llu "
               "frame(s) lost so far\n",
               command_.c_str(), source_.name().c_str(),
               static_cast<double>(stream_frame) / source_.sample_rate_hz(),
               static_cast<unsigned long long>(c.overflows),
               static_cast<unsigned long long>(c.underflows),
               static_cast<unsigned long long>(c.frames_lost));
  reported_ = c;
  next_report_frame_ = stream_frame + std::llround(kEvery_s * source_.sample_rate_hz());
}

void CounterReport::finish() const {
  const SourceCounters c = source_.counters();
  if (c.clean()) return;
  std::fprintf(stderr,
               "argonaut %s: %s: %llu overflow(s), %llu underflow(s), %llu frame(s) lost "
               "(messages across them may be damaged or missing)\n",
               command_.c_str(), source_.name().c_str(),
               static_cast<unsigned long long>(c.overflows),
               static_cast<unsigned long long>(c.underflows),
               static_cast<unsigned long long>(c.frames_lost));
}

nlohmann::json CounterReport::json() const {
  const SourceCounters c = source_.counters();
  nlohmann::json j;
  j["source"] = source_.name();
  j["overflows"] = c.overflows;
  j["underflows"] = c.underflows;
  j["frames_lost"] = c.frames_lost;
  return j;
}

}  // namespace argonaut::tools
