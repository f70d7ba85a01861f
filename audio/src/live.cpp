// Live audio through PortAudio. The callbacks touch only the ring, atomics and the time anchor.
#include "argonaut/audio/live.hpp"

#include <portaudio.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <array>
#include <climits>
#include <cmath>
#include <thread>

#include "argonaut/audio/ring.hpp"

namespace argonaut::audio {
namespace {

// Pa_Initialize / Pa_Terminate are reference-counted by PortAudio; one guard per object.
struct PaSession {
  PaSession() {
    const PaError e = Pa_Initialize();
    if (e != paNoError)
      throw DeviceError(std::string("PortAudio: cannot initialise: ") + Pa_GetErrorText(e));
  }
  ~PaSession() { Pa_Terminate(); }
  PaSession(const PaSession&) = delete;
  PaSession& operator=(const PaSession&) = delete;
};

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

DeviceInfo info_of(PaDeviceIndex i) {
  const PaDeviceInfo* d = Pa_GetDeviceInfo(i);
  DeviceInfo out;
  out.index = i;
  if (!d) return out;
  out.name = d->name ? d->name : "";
  const PaHostApiInfo* api = Pa_GetHostApiInfo(d->hostApi);
  out.host_api = api && api->name ? api->name : "";
  out.max_input_channels = d->maxInputChannels;
  out.max_output_channels = d->maxOutputChannels;
  out.default_rate_hz = d->defaultSampleRate;
  out.default_input = i == Pa_GetDefaultInputDevice();
  out.default_output = i == Pa_GetDefaultOutputDevice();
  return out;
}

std::vector<DeviceInfo> devices_now() {
  std::vector<DeviceInfo> out;
  const PaDeviceIndex n = Pa_GetDeviceCount();
  for (PaDeviceIndex i = 0; i < n; ++i) out.push_back(info_of(i));
  return out;
}

bool usable(const DeviceInfo& d, bool input) {
  return input ? d.max_input_channels > 0 : d.max_output_channels > 0;
}

std::optional<DeviceInfo> find_now(std::string_view name, bool input) {
  if (const auto index = parse_device_index(name)) {
    if (*index >= Pa_GetDeviceCount()) return std::nullopt;
    DeviceInfo d = info_of(*index);
    if (!usable(d, input)) return std::nullopt;
    return d;
  }
  if (name.empty()) {
    const PaDeviceIndex i = input ? Pa_GetDefaultInputDevice() : Pa_GetDefaultOutputDevice();
    if (i == paNoDevice) return std::nullopt;
    return info_of(i);
  }
  const std::string want = lower(name);
  const auto all = devices_now();
  for (const auto& d : all)
    if (usable(d, input) && lower(d.name) == want) return d;
  for (const auto& d : all)
    if (usable(d, input) && lower(d.name).find(want) != std::string::npos) return d;
  return std::nullopt;
}

// find_now, or a DeviceError that says why nothing was selected.
DeviceInfo select_now(std::string_view spec, bool input, const char* who) {
  if (auto d = find_now(spec, input)) return *d;
  const char* side = input ? "input" : "output";
  const std::string prefix = std::string(who) + ": ";
  if (const auto index = parse_device_index(spec)) {
    const PaDeviceIndex n = Pa_GetDeviceCount();
    if (*index >= n)
      throw DeviceError(prefix + "no device with index " + std::string(spec) + " (PortAudio sees " +
                        std::to_string(std::max<PaDeviceIndex>(n, 0)) + " device(s)" +
                        (n > 0 ? ", 0-" + std::to_string(n - 1) : std::string()) + ")");
    const DeviceInfo d = info_of(*index);
    throw DeviceError(prefix + "device " + std::to_string(*index) + " \"" + d.name + "\" has no " +
                      side + " channels");
  }
  if (spec.empty()) throw DeviceError(prefix + "there is no default " + side + " device");
  throw DeviceError(prefix + "no " + side + " device matches \"" + std::string(spec) + "\"");
}

void check_config(const LiveConfig& c) {
  if (c.channels == 0 || c.channels > 64)
    throw std::invalid_argument("LiveConfig: channels must be in [1, 64]");
  if (!(c.sample_rate_hz > 0)) throw std::invalid_argument("LiveConfig: sample_rate_hz <= 0");
  if (!(c.ring_s > 0)) throw std::invalid_argument("LiveConfig: ring_s <= 0");
}

PaStreamParameters params_for(const DeviceInfo& d, const LiveConfig& c, bool input) {
  PaStreamParameters p{};
  p.device = d.index;
  p.channelCount = static_cast<int>(c.channels);
  p.sampleFormat = paFloat32;
  const PaDeviceInfo* info = Pa_GetDeviceInfo(d.index);
  p.suggestedLatency = c.latency_s > 0 ? c.latency_s
                       : input         ? info->defaultLowInputLatency
                                       : info->defaultLowOutputLatency;
  p.hostApiSpecificStreamInfo = nullptr;
  return p;
}

std::string describe(const DeviceInfo& d) {
  return "device \"" + d.name + "\" (#" + std::to_string(d.index) + ")";
}

// Opens a stream on one side of the device (input or output) with `callback`; `who` names the
// caller in the error.
PaStream* open_stream(const DeviceInfo& device, const LiveConfig& config, bool input,
                      PaStreamCallback* callback, void* user, const char* who) {
  const PaStreamParameters p = params_for(device, config, input);
  PaStream* stream = nullptr;
  const PaError e =
      Pa_OpenStream(&stream, input ? &p : nullptr, input ? nullptr : &p, config.sample_rate_hz,
                    config.frames_per_buffer ? static_cast<unsigned long>(config.frames_per_buffer)
                                             : paFramesPerBufferUnspecified,
                    paNoFlag, callback, user);
  if (e != paNoError)
    throw DeviceError(std::string(who) + ": cannot open " + describe(device) + " with " +
                      std::to_string(config.channels) + " channels at " +
                      std::to_string(config.sample_rate_hz) + " Hz: " + Pa_GetErrorText(e));
  return stream;
}

void close_stream(PaStream* stream) {
  if (!stream) return;
  Pa_AbortStream(stream);
  Pa_CloseStream(stream);
}

// The latest (frame index, ADC time) pair the callback saw, published through a seqlock.
struct TimeAnchor {
  std::atomic<std::uint32_t> seq{0};
  std::atomic<std::int64_t> frame{0};
  std::atomic<double> adc_time{0};

  void publish(std::int64_t f, double t) noexcept {
    const std::uint32_t s = seq.load(std::memory_order_relaxed);
    seq.store(s + 1, std::memory_order_release);
    std::atomic_thread_fence(std::memory_order_release);
    frame.store(f, std::memory_order_relaxed);
    adc_time.store(t, std::memory_order_relaxed);
    seq.store(s + 2, std::memory_order_release);
  }
  bool load(std::int64_t& f, double& t) const noexcept {
    for (int tries = 0; tries < 100; ++tries) {
      const std::uint32_t s0 = seq.load(std::memory_order_acquire);
      if (s0 & 1u) continue;
      f = frame.load(std::memory_order_relaxed);
      t = adc_time.load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq.load(std::memory_order_relaxed) == s0) return s0 != 0;
    }
    return false;
  }
};

struct AtomicCounters {
  std::atomic<std::uint64_t> callbacks{0}, input_overflows{0}, input_underflows{0},
      output_underflows{0}, output_overflows{0}, ring_overruns{0}, ring_overrun_events{0};

  void flags(PaStreamCallbackFlags f) noexcept {
    callbacks.fetch_add(1, std::memory_order_relaxed);
    if (f & paInputOverflow) input_overflows.fetch_add(1, std::memory_order_relaxed);
    if (f & paInputUnderflow) input_underflows.fetch_add(1, std::memory_order_relaxed);
    if (f & paOutputUnderflow) output_underflows.fetch_add(1, std::memory_order_relaxed);
    if (f & paOutputOverflow) output_overflows.fetch_add(1, std::memory_order_relaxed);
  }
  LiveCounters snapshot() const noexcept {
    LiveCounters c;
    c.callbacks = callbacks.load(std::memory_order_relaxed);
    c.input_overflows = input_overflows.load(std::memory_order_relaxed);
    c.input_underflows = input_underflows.load(std::memory_order_relaxed);
    c.output_underflows = output_underflows.load(std::memory_order_relaxed);
    c.output_overflows = output_overflows.load(std::memory_order_relaxed);
    c.ring_overruns = ring_overruns.load(std::memory_order_relaxed);
    c.ring_overrun_events = ring_overrun_events.load(std::memory_order_relaxed);
    return c;
  }
};

std::size_t ring_frames(const LiveConfig& c) {
  return static_cast<std::size_t>(std::ceil(c.ring_s * c.sample_rate_hz));
}

}  // namespace

std::optional<int> parse_device_index(std::string_view spec) noexcept {
  if (spec.empty()) return std::nullopt;
  long long value = 0;
  for (const char c : spec) {
    if (c < '0' || c > '9') return std::nullopt;
    value = std::min<long long>(value * 10 + (c - '0'), INT_MAX);
  }
  return static_cast<int>(value);
}

DeviceInfo select_device(std::string_view spec, bool input) {
  PaSession session;
  return select_now(spec, input, "audio");
}

std::vector<DeviceInfo> list_devices() {
  PaSession session;
  return devices_now();
}

std::optional<DeviceInfo> find_device(std::string_view name_substring, bool input) {
  PaSession session;
  return find_now(name_substring, input);
}

// ---- LiveInput --------------------------------------------------------------------------------

// Where the ring dropped frames: `frames` frames of the device's stream are missing just before
// ring frame `ring_pos`. A fixed single-producer single-consumer queue: the callback pushes, the
// reader pops, neither allocates nor locks.
struct Gap {
  std::uint64_t ring_pos = 0;
  std::uint64_t frames = 0;
};

struct GapQueue {
  static constexpr std::uint32_t kSize = 64;  // a power of two
  std::array<Gap, kSize> slots{};
  std::atomic<std::uint32_t> write{0}, read{0};

  bool push(const Gap& g) noexcept {  // producer
    const std::uint32_t w = write.load(std::memory_order_relaxed);
    if (w - read.load(std::memory_order_acquire) == kSize) return false;
    slots[w & (kSize - 1)] = g;
    write.store(w + 1, std::memory_order_release);
    return true;
  }
  const Gap* front() const noexcept {  // consumer
    const std::uint32_t r = read.load(std::memory_order_relaxed);
    if (write.load(std::memory_order_acquire) == r) return nullptr;
    return &slots[r & (kSize - 1)];
  }
  void pop() noexcept { read.store(read.load(std::memory_order_relaxed) + 1, std::memory_order_release); }
  std::uint64_t queued_frames() const noexcept {  // consumer
    std::uint64_t sum = 0;
    const std::uint32_t w = write.load(std::memory_order_acquire);
    for (std::uint32_t r = read.load(std::memory_order_relaxed); r != w; ++r)
      sum += slots[r & (kSize - 1)].frames;
    return sum;
  }
};

struct LiveInput::Impl {
  PaSession session;
  LiveConfig config;
  DeviceInfo device;
  PaStream* stream = nullptr;
  PlanarRing ring;
  AtomicCounters counters;
  TimeAnchor anchor;
  GapQueue gaps;
  std::atomic<std::int64_t> callback_frames{0};  // frames delivered by the device so far
  // Callback side: the run of dropped frames being counted, not yet pushed. Pushed before the
  // ring takes another frame, so that the reader sees a gap before the frames after it.
  Gap open_gap{};
  // Worker side.
  std::vector<std::vector<float>> block;
  std::vector<float*> write_ptrs;
  std::vector<const float*> read_ptrs;
  BlockView view{};
  std::int64_t stream_next = 0;     // stream index of the next frame read() hands out
  std::uint64_t silence_left = 0;   // frames of a dropped run still to hand out as silence

  Impl(const LiveConfig& c, DeviceInfo d)
      : config(c),
        device(std::move(d)),
        ring(c.channels, ring_frames(c)),
        block(c.channels, std::vector<float>(ring.capacity() / 2)),
        write_ptrs(c.channels),
        read_ptrs(c.channels) {}

  void drop(std::size_t frames) noexcept {  // callback side
    if (open_gap.frames == 0) {
      open_gap.ring_pos = ring.written();
      counters.ring_overrun_events.fetch_add(1, std::memory_order_relaxed);
    }
    open_gap.frames += frames;
    counters.ring_overruns.fetch_add(frames, std::memory_order_relaxed);
  }

  static int callback(const void* input, void* /*output*/, unsigned long frames,
                      const PaStreamCallbackTimeInfo* time, PaStreamCallbackFlags flags,
                      void* user) {
    auto* self = static_cast<Impl*>(user);
    self->counters.flags(flags);
    const std::int64_t first = self->callback_frames.load(std::memory_order_relaxed);
    if (time) self->anchor.publish(first, time->inputBufferAdcTime);
    const std::size_t n = static_cast<std::size_t>(frames);
    // A pending gap goes into the queue before any frame after it; while it cannot (the ring is
    // still full, or 64 gaps wait unread) the whole buffer joins it, so positions stay exact.
    if (self->open_gap.frames > 0) {
      if (self->ring.writable() > 0 && self->gaps.push(self->open_gap)) {
        self->open_gap = Gap{};
      } else {
        self->drop(n);
        self->callback_frames.store(first + static_cast<std::int64_t>(n), std::memory_order_relaxed);
        return paContinue;
      }
    }
    const std::size_t wrote =
        self->ring.write_interleaved(static_cast<const float*>(input), self->config.channels, n);
    if (wrote < n) self->drop(n - wrote);
    self->callback_frames.store(first + static_cast<std::int64_t>(n), std::memory_order_relaxed);
    return paContinue;
  }

  // Frames read() can hand out now. The ring is read before the gap queue: a gap is pushed
  // before the frames after it, so every gap among the frames counted here is seen.
  std::uint64_t ready() const noexcept {
    const std::uint64_t in_ring = ring.readable();
    return in_ring + silence_left + gaps.queued_frames();
  }

  // Fills block[.][0, n) from the ring and the silence of dropped runs, in stream order.
  void fill(std::size_t n) noexcept {
    std::size_t filled = 0;
    while (filled < n) {
      if (silence_left > 0) {
        const std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(silence_left, n - filled));
        for (auto& ch : block) std::fill(ch.begin() + static_cast<std::ptrdiff_t>(filled),
                                         ch.begin() + static_cast<std::ptrdiff_t>(filled + k), 0.0f);
        silence_left -= k;
        filled += k;
        continue;
      }
      const std::uint64_t in_ring = ring.readable();
      const std::uint64_t at = ring.consumed();
      std::uint64_t limit = in_ring;
      if (const Gap* g = gaps.front()) {
        if (g->ring_pos <= at) {
          silence_left = g->frames;
          gaps.pop();
          continue;
        }
        limit = std::min<std::uint64_t>(limit, g->ring_pos - at);
      }
      const std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(limit, n - filled));
      if (k == 0) break;  // not reached: ready() >= n was checked
      for (std::size_t c = 0; c < block.size(); ++c) write_ptrs[c] = block[c].data() + filled;
      filled += ring.read_planar(write_ptrs.data(), k);
    }
  }
};

LiveInput::LiveInput(const LiveConfig& config) {
  check_config(config);
  PaSession probe;
  const DeviceInfo dev = select_now(config.device, true, "LiveInput");
  impl_ = std::make_unique<Impl>(config, dev);
  impl_->stream = open_stream(dev, config, true, &Impl::callback, impl_.get(), "LiveInput");
}

LiveInput::~LiveInput() {
  if (impl_) close_stream(impl_->stream);
}

void LiveInput::start() {
  const PaError e = Pa_StartStream(impl_->stream);
  if (e != paNoError)
    throw DeviceError("LiveInput: cannot start " + describe(impl_->device) + ": " +
                      Pa_GetErrorText(e));
}

void LiveInput::stop() noexcept {
  if (impl_->stream && Pa_IsStreamActive(impl_->stream) == 1) Pa_StopStream(impl_->stream);
}

bool LiveInput::running() const noexcept {
  return impl_->stream && Pa_IsStreamActive(impl_->stream) == 1;
}

const BlockView* LiveInput::read(std::size_t hop_frames, std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  if (hop_frames == 0 || hop_frames > m.block.front().size())
    throw std::invalid_argument("LiveInput::read: hop_frames must be in [1, " +
                                std::to_string(m.block.front().size()) + "]");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const auto nap = std::chrono::microseconds(std::clamp<std::int64_t>(
      static_cast<std::int64_t>(2.5e5 * static_cast<double>(hop_frames) / m.config.sample_rate_hz),
      200, 5000));
  while (m.ready() < hop_frames) {
    if (std::chrono::steady_clock::now() >= deadline) return nullptr;
    std::this_thread::sleep_for(nap);
  }
  m.fill(hop_frames);
  for (std::size_t c = 0; c < m.block.size(); ++c) m.read_ptrs[c] = m.block[c].data();
  m.view.channel = std::span<const float* const>(m.read_ptrs.data(), m.read_ptrs.size());
  m.view.frames = hop_frames;
  m.view.sample_rate_hz = m.config.sample_rate_hz;
  m.view.first_frame = m.stream_next;
  m.stream_next += static_cast<std::int64_t>(hop_frames);
  std::int64_t anchor_frame = 0;
  double anchor_time = 0;
  m.view.has_t0 = false;
  if (m.anchor.load(anchor_frame, anchor_time) && anchor_time > 0) {
    // Map PortAudio's stream clock to steady_clock with the offset between them right now.
    const double pa_now = Pa_GetStreamTime(m.stream);
    const auto steady_now = std::chrono::steady_clock::now();
    if (pa_now > 0) {
      const double t_first = anchor_time + static_cast<double>(m.view.first_frame - anchor_frame) /
                                               m.config.sample_rate_hz;
      m.view.t0 = steady_now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(t_first - pa_now));
      m.view.has_t0 = true;
    }
  }
  return &m.view;
}

std::size_t LiveInput::available() const noexcept {
  return static_cast<std::size_t>(impl_->ready());
}
LiveCounters LiveInput::counters() const noexcept {
  return impl_->counters.snapshot();
}
double LiveInput::sample_rate_hz() const noexcept {
  return impl_->config.sample_rate_hz;
}
std::size_t LiveInput::channels() const noexcept {
  return impl_->config.channels;
}
const DeviceInfo& LiveInput::device() const noexcept {
  return impl_->device;
}

// ---- LiveOutput -------------------------------------------------------------------------------

struct LiveOutput::Impl {
  PaSession session;
  LiveConfig config;
  DeviceInfo device;
  PaStream* stream = nullptr;
  PlanarRing ring;
  AtomicCounters counters;
  std::atomic<bool> playing{false};      // the worker is still feeding: a dry ring is an underflow
  std::atomic<std::uint64_t> played{0};  // frames handed to the device

  Impl(const LiveConfig& c, DeviceInfo d)
      : config(c), device(std::move(d)), ring(c.channels, ring_frames(c)) {}

  static int callback(const void* /*input*/, void* output, unsigned long frames,
                      const PaStreamCallbackTimeInfo* /*time*/, PaStreamCallbackFlags flags,
                      void* user) {
    auto* self = static_cast<Impl*>(user);
    self->counters.flags(flags);
    const std::size_t n = static_cast<std::size_t>(frames);
    auto* out = static_cast<float*>(output);
    const std::size_t stride = self->config.channels;
    const std::size_t got = self->ring.read_interleaved(out, stride, n);
    std::fill(out + got * stride, out + n * stride, 0.0f);
    if (got < n && self->playing.load(std::memory_order_relaxed))
      self->counters.output_underflows.fetch_add(1, std::memory_order_relaxed);
    self->played.fetch_add(got, std::memory_order_relaxed);
    return paContinue;
  }
};

LiveOutput::LiveOutput(const LiveConfig& config) {
  check_config(config);
  PaSession probe;
  const DeviceInfo dev = select_now(config.device, false, "LiveOutput");
  impl_ = std::make_unique<Impl>(config, dev);
  impl_->stream = open_stream(dev, config, false, &Impl::callback, impl_.get(), "LiveOutput");
}

LiveOutput::~LiveOutput() {
  if (impl_) close_stream(impl_->stream);
}

void LiveOutput::play(const Buffer& buffer) {
  Impl& m = *impl_;
  if (buffer.sample_rate_hz != m.config.sample_rate_hz)
    throw std::invalid_argument("LiveOutput::play: buffer rate " +
                                std::to_string(buffer.sample_rate_hz) + " Hz, stream " +
                                std::to_string(m.config.sample_rate_hz) + " Hz");
  if (buffer.channels() != 1 && buffer.channels() != m.config.channels)
    throw std::invalid_argument("LiveOutput::play: " + std::to_string(buffer.channels()) +
                                " channels for a " + std::to_string(m.config.channels) +
                                "-channel stream");
  if (buffer.frames() == 0) return;
  std::vector<const float*> src(buffer.channels());
  const std::size_t total = buffer.frames();
  std::size_t pos = 0;
  auto feed = [&] {
    for (std::size_t c = 0; c < src.size(); ++c) src[c] = buffer.channel[c].data() + pos;
    pos += m.ring.write_planar(src.data(), src.size(), total - pos);
  };
  feed();  // prefill before starting
  const std::uint64_t start_played = m.played.load();
  m.playing.store(true);
  if (Pa_IsStreamActive(m.stream) != 1) {
    const PaError e = Pa_StartStream(m.stream);
    if (e != paNoError) {
      m.playing.store(false);
      throw DeviceError("LiveOutput: cannot start " + describe(m.device) + ": " +
                        Pa_GetErrorText(e));
    }
  }
  const auto nap = std::chrono::milliseconds(2);
  while (pos < total) {
    std::this_thread::sleep_for(nap);
    feed();
  }
  m.playing.store(false);
  // Wait until the device has taken everything, then for its output latency.
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(m.config.ring_s + 2.0);
  while (m.played.load() - start_played < total && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(nap);
  const PaStreamInfo* info = Pa_GetStreamInfo(m.stream);
  if (info) std::this_thread::sleep_for(std::chrono::duration<double>(info->outputLatency));
  Pa_StopStream(m.stream);
}

LiveCounters LiveOutput::counters() const noexcept {
  return impl_->counters.snapshot();
}
double LiveOutput::sample_rate_hz() const noexcept {
  return impl_->config.sample_rate_hz;
}
const DeviceInfo& LiveOutput::device() const noexcept {
  return impl_->device;
}

}  // namespace argonaut::audio
