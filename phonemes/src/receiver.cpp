// The streaming receiver. Pipeline per input block:
//   resample to the profile's internal rate -> history ring -> STFT detector (preamble score
//   over a grid of clock-drift hypotheses) -> on detection, fine (time, drift) search on the
//   preamble -> per-symbol tone energies at five timing offsets, as the samples arrive ->
//   after the header: a (offset, drift) timing fit over all symbols so far, calibrated soft
//   decisions, Viterbi, header check -> at the end of the frame the same for the payload,
//   Reed-Solomon, CRC-24 -> Frame.
#include <numeric>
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
  const FrameShape longest = frame_shape(profile, max_len);
  max_symbols = longest.total();

  if (std::abs(rate - internal_rate_hz) > 1e-9) {
    // 16-bit precision is ample for tones 20 dB and more above the noise; where the band sits
    // well inside the passband the low recipe's shorter filters keep the state small (see
    // docs/PHONEMES.md, memory).
    const bool roomy =
        profile.band_high_hz() * (1 + kMaxDrift) < 0.40 * std::min(rate, internal_rate_hz);
    resampler = std::make_unique<audio::Resampler>(
        rate, internal_rate_hz,
        roomy ? audio::ResampleQuality::low : audio::ResampleQuality::medium);
    chunk_in.resize(kInputChunk);
    // Twice one chunk's share: what does not fit waits in the resampler's own FIFO and comes
    // out with the next chunk.
    chunk_out.resize(2 * static_cast<std::size_t>(std::ceil(static_cast<double>(kInputChunk) *
                                                            internal_rate_hz / rate)) +
                     64);
    resampler_bytes = roomy ? 80 * 1024 : 104 * 1024;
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
  }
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
    push_internal(chunk_in.data(), chunk_in.size(), sink);
    fed += chunk_in.size();
  }
}

std::size_t Receiver::Impl::heap_bytes() const noexcept {
  std::size_t bytes = sizeof(Impl);
  bytes += (ring.size() + window_scratch.size() + hann.size() + spectra.size() +
            median_scratch.size() + chunk_in.size() + chunk_out.size() + tone_gain.size() +
            noise_scratch.size() + peak_curve.size()) *
           sizeof(float);
  bytes += nfft * sizeof(float) + (nfft / 2 + 1) * sizeof(fftwf_complex);
  bytes += drift_grid.size() * sizeof(double) + lambda.size() * sizeof(double) +
           s_lambda_.size() * sizeof(double);
  for (const auto& s : slots)
    bytes += s.amplitude.size() * sizeof(std::uint16_t) +
             (s.amplitude_scale.size() + s.energy.size() + s.noise.size()) * sizeof(float) +
             sizeof(Slot);
  bytes += amplitude_scratch.size() * sizeof(float) +
           (bank_coef.size() + bank_energy.size() + tail_scratch.size() + posterior.size() +
            noise_of.size() + energy_of.size()) *
               sizeof(double);
  bytes += soft.size() + soft_deinterleaved.size() + bits_out.size() + reencoded_bits.capacity() +
           hard.size() * sizeof(std::uint16_t) + reencoded.capacity() * sizeof(std::uint16_t);
  if (viterbi) bytes += viterbi->heap_bytes();
  if (rs) bytes += 2048;
  bytes += resampler_bytes;  // libsoxr's state and the resampler's FIFO, measured with mallinfo2
  bytes += 16 * 1024;        // FFTW plan
  return bytes;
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
std::size_t Receiver::heap_size_bytes() const noexcept {
  return impl_->heap_bytes();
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
