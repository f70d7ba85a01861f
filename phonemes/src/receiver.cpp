// The streaming receiver. Pipeline per input block:
//   resample to the profile's internal rate -> history ring -> STFT detector (preamble score
//   over a grid of clock-drift hypotheses) -> on detection, fine (time, drift) search on the
//   preamble -> per-symbol tone energies at five timing offsets, as the samples arrive ->
//   after the header: a (offset, drift) timing fit over all symbols so far, calibrated soft
//   decisions, Viterbi, header check -> at the end of the frame the same for the payload,
//   Reed-Solomon, CRC-24 -> Frame.
#include <mutex>
#include <numeric>
#include <utility>
#include <stdexcept>
#include <string>

#include "receiver_impl.hpp"

namespace argonaut::phonemes {

Receiver::Impl::Impl(const Profile& p, double rate, const ReceiverOptions& o)
    : profile(p),
      options(o),
      input_rate_hz(rate),
      internal_rate_hz(p.internal_rate_hz),
      n(p.symbol_samples),
      preamble_count(p.preamble.size()) {
  profile.validate();
  if (!(rate > 0)) throw std::invalid_argument("input sample rate must be > 0");
  if (rate < profile.min_sample_rate_hz())
    throw std::invalid_argument("profile '" + profile.name + "' (band up to " +
                                std::to_string(static_cast<int>(profile.band_high_hz())) +
                                " Hz) needs an input rate of at least " +
                                std::to_string(static_cast<int>(std::ceil(profile.min_sample_rate_hz()))) +
                                " Hz, got " + std::to_string(rate));
  if (options.decode_slots < 1 || options.decode_slots > 8)
    throw std::invalid_argument("decode_slots must be in [1, 8]");
  std::size_t max_len = profile.max_payload_bytes;
  if (profile.mode == Mode::letters) {
    set = phoneme_set(profile);
    fragments = detail::letter_fragments(set);
    candidates = profile.tone_count;
  } else {
    candidates = profile.tones_per_symbol;
  }
  tag = language_tag(profile);
  // Coded mode counts a segment header in the length byte; letter mode adds digits for it.
  const FrameShape longest = frame_shape(profile, max_len, profile.mode == Mode::letters);
  max_symbols = longest.total();

  // 16-bit precision is ample for tones 20 dB and more above the noise; where the band sits
  // well inside the passband the low recipe's shorter filters keep the state small (see
  // docs/PHONEMES.md, memory).
  const bool roomy =
      profile.band_high_hz() * (1 + kMaxDrift) < 0.40 * std::min(rate, internal_rate_hz);
  if (std::abs(rate - internal_rate_hz) > 1e-9) {
    resampler = std::make_unique<audio::Resampler>(
        rate, internal_rate_hz,
        roomy ? audio::ResampleQuality::low : audio::ResampleQuality::medium);
    chunk_in.resize(kInputChunk);
    // Twice one chunk's share: what does not fit waits in the resampler's own FIFO and comes
    // out with the next chunk.
    chunk_out.resize(2 * static_cast<std::size_t>(std::ceil(static_cast<double>(kInputChunk) *
                                                            internal_rate_hz / rate)) +
                     64);
  } else {
    chunk_in.resize(kInputChunk);
  }

  // History: the preamble, the detector's latency and a few symbols, with drift room.
  const double need = (static_cast<double>(preamble_count) + 6.0) * static_cast<double>(n) * 1.05 +
                      4.0 * static_cast<double>(n);
  // A power of two, so that windows can be read in place with a mask (goertzel_lanes).
  std::size_t size = 256;
  while (static_cast<double>(size) < need) size <<= 1;
  ring.assign(size, 0.0f);
  ring_mask = size - 1;
  window_scratch.resize(n + n / 2 + 8);

  hop = n / 2;
  // At least twice the window, rounded up to a power of two (FFTW's fastest codelets).
  nfft = 1;
  while (nfft < 2 * n) nfft <<= 1;
  fft_in = fftwf_alloc_real(nfft);
  fft_out = fftwf_alloc_complex(nfft / 2 + 1);
  plan = fftwf_plan_dft_r2c_1d(static_cast<int>(nfft), fft_in, fft_out, FFTW_ESTIMATE);
  std::fill(fft_in, fft_in + nfft, 0.0f);
  hann.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    hann[i] = static_cast<float>(
        0.5 - 0.5 * std::cos(2 * std::numbers::pi * (static_cast<double>(i) + 0.5) /
                             static_cast<double>(n)));
  bin_hz = internal_rate_hz / static_cast<double>(nfft);
  {
    // Quiet bins for the SNR's noise floor: above the band, clear of its drift and of the
    // signal's own splatter (a symbol's spectrum falls to -45 dB or so 0.8 / ramp_s beyond its
    // tone, 530 Hz for 1.5 ms ramps: measured on the three profiles' clean frames), up to
    // 0.47 of the lower rate and while the resampler passes at least 1 % of the power it
    // passes in the band. Each bin's noise is weighed by that gain, measured here with white
    // noise (the low recipe is 13 dB down at 7 kHz of 16). Below the band a tone's Hann
    // leakage and any DC or rumble stay too high. Empty where the rate leaves no room: then
    // the candidates' floor alone serves, and a clean signal reports its leakage (a few dB).
    const double splatter_hz =
        std::max(3 * profile.tone_spacing_hz(), profile.ramp_s > 0 ? 0.8 / profile.ramp_s
                                                                  : 8 * profile.tone_spacing_hz());
    const double low_hz = profile.band_high_hz() * (1 + kMaxDrift) + splatter_hz;
    const double top_hz = 0.47 * std::min(rate, internal_rate_hz);
    // The resampler's power gain per FFT bin: white noise (a fixed sequence) through a copy
    // of it, the Hann spectra averaged over at least 32 frames.
    std::vector<double> gain(nfft / 2 + 1, 1.0);
    if (resampler) {
      // The raw per-bin gain depends only on the rates, the recipe and the FFT sizes: measured
      // once per process and shared (a receiver per channel or profile, the Python module's
      // one-shot decodes: the probe was a fifth of a receiver's construction). Construction
      // is not a real-time path, so the lock is fine here.
      static std::mutex probe_mutex;
      static std::vector<std::pair<std::array<double, 5>, std::vector<double>>> probe_cache;
      const std::array<double, 5> key{rate, internal_rate_hz, roomy ? 1.0 : 0.0,
                                      static_cast<double>(n), static_cast<double>(nfft)};
      std::lock_guard lock(probe_mutex);
      const auto hit = std::find_if(probe_cache.begin(), probe_cache.end(),
                                    [&](const auto& e) { return e.first == key; });
      if (hit != probe_cache.end()) {
        gain = hit->second;
      } else {
        audio::Resampler probe(rate, internal_rate_hz,
                               roomy ? audio::ResampleQuality::low : audio::ResampleQuality::medium);
        const std::size_t want = std::max<std::size_t>(32 * n, 16384);
        std::vector<float> in(static_cast<std::size_t>(
                                  std::ceil(static_cast<double>(want) * rate / internal_rate_hz)) +
                              4096),
            out(want + 8192);
        std::uint32_t state = 12345;
        for (float& v : in) {
          state = state * 1664525u + 1013904223u;  // Numerical Recipes' LCG: white enough
          v = static_cast<float>(static_cast<double>(state >> 8) / 16777216.0 - 0.5);
        }
        const std::size_t got = probe.process(in, out);
        std::fill(gain.begin(), gain.end(), 0.0);
        std::size_t frames = 0;
        for (std::size_t t = 2048; t + n <= got; t += n, ++frames) {
          for (std::size_t k = 0; k < n; ++k) fft_in[k] = out[t + k] * hann[k];
          fftwf_execute(plan);
          for (std::size_t b = 0; b <= nfft / 2; ++b)
            gain[b] += static_cast<double>(fft_out[b][0]) * fft_out[b][0] +
                       static_cast<double>(fft_out[b][1]) * fft_out[b][1];
        }
        std::fill(fft_in, fft_in + nfft, 0.0f);
        if (frames == 0) std::fill(gain.begin(), gain.end(), 0.0);  // then every gain is 0
        if (probe_cache.size() < 16) probe_cache.emplace_back(key, gain);
      }
      double band = 0;
      for (std::size_t k = 0; k < profile.tone_count; ++k)
        band += gain[std::min(nfft / 2, static_cast<std::size_t>(
                                            std::lround(profile.tone_hz(k) / bin_hz)))];
      band /= static_cast<double>(profile.tone_count);
      for (double& g : gain) g = band > 0 ? g / band : 0.0;
    }
    quiet_lo = std::min(nfft / 2, static_cast<std::size_t>(std::ceil(low_hz / bin_hz)));
    quiet_hi = quiet_lo;
    quiet_gain = 0;
    while (quiet_hi < nfft / 2 && static_cast<double>(quiet_hi) * bin_hz <= top_hz &&
           gain[quiet_hi] >= 0.01) {
      quiet_gain += gain[quiet_hi];
      ++quiet_hi;
    }
    // White noise of variance v per internal sample: E|X_k|^2 = v sum(w^2) in a Hann bin and
    // v n in an n-sample Goertzel.
    double w2 = 0;
    for (float w : hann) w2 += static_cast<double>(w) * w;
    quiet_to_goertzel = static_cast<double>(n) / w2;
    // A symbol's envelope: raised-cosine ramps of ramp_s at each end (synth.cpp). Its Goertzel
    // energy is (A n mean(g) / 2)^2, its mean power A^2 mean(g^2) / 2.
    double g1 = 0, g2 = 0;
    const double ramp = profile.ramp_s * internal_rate_hz;
    for (std::size_t i = 0; i < n; ++i) {
      const double edge = std::min(static_cast<double>(i) + 0.5, static_cast<double>(n - i) - 0.5);
      const double g = ramp > 0 && edge < ramp ? 0.5 - 0.5 * std::cos(std::numbers::pi * edge / ramp)
                                               : 1.0;
      g1 += g;
      g2 += g * g;
    }
    symbol_shape = g2 * static_cast<double>(n) / (g1 * g1);
  }
  neighbour_near = static_cast<std::size_t>(std::lround(1.5 * profile.tone_spacing_hz() / bin_hz));
  neighbour_far =
      std::max(neighbour_near + 1,
               static_cast<std::size_t>(std::lround(3.0 * profile.tone_spacing_hz() / bin_hz)));
  const double lo = profile.band_low_hz() * (1 - kMaxDrift - 0.005);
  const double hi = profile.band_high_hz() * (1 + kMaxDrift + 0.005);
  bin_lo = static_cast<std::size_t>(std::max(1.0, std::floor(lo / bin_hz) - 2));
  const auto bin_hi = std::min(nfft / 2, static_cast<std::size_t>(std::ceil(hi / bin_hz) + 2));
  bins = bin_hi - bin_lo + 1;
  const double frames_needed = static_cast<double>(preamble_count) * static_cast<double>(n) * 1.03 /
                                   static_cast<double>(hop) +
                               6;
  spectra_frames = 1;
  while (static_cast<double>(spectra_frames) < frames_needed) spectra_frames <<= 1;
  spectra.assign(spectra_frames * bins, 0.0f);
  median_scratch.resize(bins);
  raw_row.resize(bins);
  prefix.resize(bins + 1);
  // Drift hypotheses: the highest tone moves by at most a quarter of a tone spacing between
  // neighbours.
  const double step =
      0.5 * 0.25 * profile.tone_spacing_hz() / profile.tone_hz(profile.tone_count - 1) * 2;
  const int half = static_cast<int>(std::ceil(kMaxDrift / step));
  for (int k = -half; k <= half; ++k) drift_grid.push_back(k * step);
  drift_scores.assign(drift_grid.size(), 0.0);
  // The detector's cells for every drift hypothesis: frame offset back from the newest frame,
  // bin and interpolation fraction of each preamble symbol.
  const double frames_per_symbol = static_cast<double>(n) / static_cast<double>(hop);
  frames_per_symbol_int = static_cast<std::int64_t>(std::llround(frames_per_symbol));
  cells.resize(drift_grid.size() * preamble_count);
  for (std::size_t i = 0; i < drift_grid.size(); ++i) {
    for (std::size_t s = 0; s < preamble_count; ++s) {
      Cell& c = cells[i * preamble_count + s];
      const double d = drift_grid[i];
      c.frames_back = static_cast<std::int64_t>(
          std::llround(static_cast<double>(preamble_count - 1 - s) * frames_per_symbol / (1 + d)));
      const double bin =
          profile.tone_hz(profile.preamble[s]) * (1 + d) / bin_hz - static_cast<double>(bin_lo);
      c.bin = static_cast<std::size_t>(std::max(0.0, std::floor(bin)));
      c.frac = static_cast<float>(bin - std::floor(bin));
      c.valid = bin >= 0 && c.bin + 1 < bins;
    }
  }

  slots.resize(options.decode_slots);
  for (auto& s : slots) {
    s.amplitude.assign(max_symbols * kOffsets * candidates, 0);
    s.amplitude_scale.assign(max_symbols, 0.0f);
    s.energy.assign(max_symbols * candidates, 0.0f);
    s.noise.assign(max_symbols, 0.0f);
    s.probe.assign((preamble_count + header_symbols()) * 2 * candidates, 0.0f);
  }
  probe_drift = 0.25 * profile.tone_spacing_hz() / profile.tone_hz(profile.tone_count * 3 / 4);
  tone_gain.assign(profile.tone_count, 0.0f);
  noise_scratch.assign(max_symbols, 0.0f);
  peak_curve.assign(max_symbols * kOffsets, 0.0f);
  amplitude_scratch.assign(kOffsets * candidates, 0.0f);
  bank_coef.assign(candidates, 0.0);
  bank_energy.assign(candidates, 0.0);
  lambda.resize(candidates);
  tail_scratch.resize(candidates);
  noise_of.resize(candidates);
  energy_of.resize(candidates);
  if (profile.mode == Mode::coded) {
    const std::size_t h = profile.subbands();
    hop_period = h / std::gcd(h, profile.hop_step % h == 0 ? h : profile.hop_step % h);
    posterior_symbols = 2 * hop_period + 1;
    posterior.assign(posterior_symbols * candidates, 0.0);
  }
  hard.resize(max_symbols);
  if (profile.mode == Mode::coded) {
    const std::size_t max_info = std::max<std::size_t>(
        detail::kHeaderBytes, max_len + detail::kCrcBytes + profile.rs_parity_bytes);
    viterbi = std::make_unique<detail::ViterbiDecoder>(profile.inner_code, max_info);
    rs = std::make_unique<detail::ReedSolomon>(profile.rs_parity_bytes);
    const std::size_t max_bits = detail::coded_bits(profile.inner_code, max_info) + 8;
    soft.resize(max_bits + 8);
    soft_deinterleaved.resize(max_bits + 8);
    bits_out.resize(max_info + 1);
    decoded.resize(max_info + 1);
    sent_tones.assign(max_symbols, 0);
    gain_sum.assign(profile.tone_count, 0.0);
    gain_count.assign(profile.tone_count, 0u);
    reencoded_bits.reserve(max_bits + 8);
    reencoded.reserve(max_symbols + 8);
  }
}

Receiver::Impl::~Impl() {
  if (plan) fftwf_destroy_plan(plan);
  if (fft_in) fftwf_free(fft_in);
  if (fft_out) fftwf_free(fft_out);
}

bool Receiver::Impl::fetch(std::int64_t start, std::size_t len, float* out) const noexcept {
  if (!available(start, len)) return false;
  const std::size_t size = ring.size();
  const std::size_t first = static_cast<std::size_t>(start) % size;
  const std::size_t head = std::min(len, size - first);
  std::copy_n(ring.data() + first, head, out);
  std::copy_n(ring.data(), len - head, out + head);
  return true;
}

// Interpolated amplitude of candidate c of symbol j at timing offset delta (samples).
double Receiver::Impl::amplitude_at(const Slot& s, std::size_t j, std::size_t c,
                                    double delta) const noexcept {
  const double step = static_cast<double>(n) / 8;
  double u = delta / step + 2;
  u = std::clamp(u, 0.0, static_cast<double>(kOffsets - 1));
  const auto k = std::min(static_cast<int>(u), kOffsets - 2);
  const double frac = u - k;
  return stored_amplitude(s, j, k, c) * (1 - frac) + stored_amplitude(s, j, k + 1, c) * frac;
}

// ---------------------------------------------------------------------------------------------
void Receiver::Impl::process(const audio::BlockView& block, FrameSink& sink) noexcept {
  if (block.frames == 0) return;
  if (std::abs(block.sample_rate_hz - input_rate_hz) > 1e-6 ||
      options.channel >= block.channels()) {
    counters.samples += block.frames;
    return;
  }
  if (!have_origin) {
    have_origin = true;
    input_origin = block.first_frame;
    input_end_frame = block.first_frame;
  }
  // The end of the input on the same scale as Frame::first_frame: the first block's index plus
  // the frames since (the receiver takes its input as contiguous).
  input_end_frame += static_cast<std::int64_t>(block.frames);
  const float* x = block.channel[options.channel];
  std::size_t done = 0;
  while (done < block.frames) {
    const std::size_t count = std::min(kInputChunk, block.frames - done);
    for (std::size_t i = 0; i < count; ++i) {
      float v = x[done + i];
      if (!std::isfinite(v)) {
        ++counters.nan_samples;
        v = 0;
      }
      chunk_in[i] = v;
    }
    if (resampler) {
      const std::size_t produced =
          resampler->process(std::span<const float>(chunk_in.data(), count),
                             std::span<float>(chunk_out.data(), chunk_out.size()));
      push_internal(chunk_out.data(), produced, sink);
    } else {
      push_internal(chunk_in.data(), count, sink);
    }
    done += count;
  }
  counters.samples += block.frames;
}

void Receiver::Impl::flush(FrameSink& sink) noexcept {
  if (resampler) {
    for (int round = 0; round < 64; ++round) {
      const std::size_t produced =
          resampler->flush(std::span<float>(chunk_out.data(), chunk_out.size()));
      if (produced == 0) break;
      push_internal(chunk_out.data(), produced, sink);
    }
  }
  // Silence until every frame in reception has all its symbols (bounded by the longest frame).
  // It is not input: fill_stats leaves it out of the SNR and the span.
  silence_begin = silence_end = written;
  std::fill(chunk_in.begin(), chunk_in.end(), 0.0f);
  const std::size_t limit = (max_symbols + 8) * n * 2;
  std::size_t fed = 0;
  auto busy = [&] {
    for (const auto& s : slots)
      if (s.active) return true;
    return candidate.active;
  };
  // feed at least enough for a pending candidate to trigger
  while ((busy() || fed < 4 * n) && fed < limit) {
    silence_end = written + static_cast<std::int64_t>(chunk_in.size());
    push_internal(chunk_in.data(), chunk_in.size(), sink);
    fed += chunk_in.size();
  }
}

Receiver::Receiver(const Profile& profile, double input_rate_hz, const ReceiverOptions& options)
    : impl_(std::make_unique<Impl>(profile, input_rate_hz, options)) {
  impl_->s_lambda_.resize(8 * impl_->candidates);
}
Receiver::~Receiver() = default;
void Receiver::process(const audio::BlockView& block, FrameSink& sink) noexcept {
  impl_->process(block, sink);
}
void Receiver::flush(FrameSink& sink) noexcept {
  impl_->flush(sink);
}
void Receiver::reset() noexcept {
  impl_->reset();
}
const ReceiverCounters& Receiver::counters() const noexcept {
  return impl_->counters;
}
const Profile& Receiver::profile() const noexcept {
  return impl_->profile;
}
bool Receiver::in_reception() const noexcept {
  if (impl_->candidate.active) return true;
  for (const auto& s : impl_->slots) {
    if (s.active) return true;
  }
  return false;
}

std::vector<Frame> decode_buffer(const Profile& profile, const audio::Buffer& sound,
                                 const ReceiverOptions& options, std::size_t block) {
  struct Collect final : FrameSink {
    std::vector<Frame> frames;
    void on_frame(const Frame& f) override { frames.push_back(f); }
  } collect;
  Receiver rx(profile, sound.sample_rate_hz, options);
  audio::BlockCutter cut(sound);
  while (const auto* view = cut.next(std::max<std::size_t>(1, block))) rx.process(*view, collect);
  rx.flush(collect);
  return std::move(collect.frames);
}

}  // namespace argonaut::phonemes
