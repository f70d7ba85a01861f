// Receiver stage 1: the STFT preamble detector and the fine (time, drift) search.
#include "receiver_impl.hpp"

namespace argonaut::phonemes {

// ---------------------------------------------------------------------------------------------
void Receiver::Impl::push_internal(const float* x, std::size_t count, FrameSink& sink) noexcept {
  for (std::size_t i = 0; i < count; ++i) {
    ring[ring_write] = x[i];
    ring_write = (ring_write + 1) & ring_mask;
    ++written;
    // STFT frame f covers [f * hop, f * hop + n).
    if (written >= frames_done * static_cast<std::int64_t>(hop) + static_cast<std::int64_t>(n)) {
      detect_frame();
      ++frames_done;
    }
    if ((written & 31) == 0) advance_slots(sink);
  }
  advance_slots(sink);
}

void Receiver::Impl::detect_frame() noexcept {
  const std::int64_t start = frames_done * static_cast<std::int64_t>(hop);
  fetch(start, n, fft_in);
  for (std::size_t i = 0; i < n; ++i) fft_in[i] *= hann[i];
  fftwf_execute(plan);
  measure_quiet(start);
  float* row = &spectra[(static_cast<std::size_t>(frames_done) & (spectra_frames - 1)) * bins];
  float peak = 0;
  for (std::size_t b = 0; b < bins; ++b) {
    const auto& c = fft_out[bin_lo + b];
    raw_row[b] = c[0] * c[0] + c[1] * c[1];
    peak = std::max(peak, raw_row[b]);
  }
  // Noise floor: the band's median power, but no lower than 30 dB under the frame's peak (a
  // clean signal has no noise to speak of). The median of every other bin: as good a floor
  // (neighbouring bins of the zero-padded FFT are correlated anyway) at half the cost.
  const std::size_t sampled = (bins + 1) / 2;
  for (std::size_t b = 0; b < sampled; ++b) median_scratch[b] = raw_row[2 * b];
  std::nth_element(median_scratch.begin(),
                   median_scratch.begin() + static_cast<std::ptrdiff_t>(sampled / 2),
                   median_scratch.begin() + static_cast<std::ptrdiff_t>(sampled));
  const float median = std::max(median_scratch[sampled / 2], peak * 1e-3f);
  if (median <= 0) return;
  // Each bin against the larger of the frame's floor and its own neighbourhood (1.5 to 3 tone
  // spacings away on both sides): a cell counts only where a tone stands
  // out locally, so a loud interferer elsewhere in the band, babble or a ringing neighbour
  // tone does not swamp or fake the preamble.
  // prefix[k] = sum of raw_row[0..k): a neighbourhood sum in four operations.
  prefix[0] = 0;
  for (std::size_t b = 0; b < bins; ++b) prefix[b + 1] = prefix[b] + raw_row[b];
  const std::size_t near = neighbour_near, far = neighbour_far;
  const auto edge = [&](std::size_t b) {
    const std::size_t l0 = b >= far ? b - far : 0,
                      l1 = b + 1 >= near ? b + 1 - near : 0;  // [b-far, b-near]
    const std::size_t r0 = std::min(bins, b + near),
                      r1 = std::min(bins, b + far + 1);  // [b+near, b+far]
    const auto used = static_cast<double>((l1 - l0) + (r1 - r0));
    const double local = (prefix[l1] - prefix[l0]) + (prefix[r1] - prefix[r0]);
    const double reference = std::max(static_cast<double>(median), used > 0 ? local / used : 0.0);
    row[b] = static_cast<float>(raw_row[b] / reference);
  };
  // Inside the band both sides are whole: the same span everywhere, a loop that vectorises.
  const std::size_t inner_lo = std::min(bins, far), inner_hi = bins > far + 1 ? bins - far - 1 : 0;
  for (std::size_t b = 0; b < inner_lo; ++b) edge(b);
  const double inv_used = 1.0 / static_cast<double>(2 * (far - near + 1));
  const double* p = prefix.data();
  for (std::size_t b = inner_lo; b < inner_hi; ++b) {
    const double local = (p[b + 1 - near] - p[b - far]) + (p[b + far + 1] - p[b + near]);
    const float reference = std::max(median, static_cast<float>(local * inv_used));
    row[b] = raw_row[b] / reference;
  }
  for (std::size_t b = std::max(inner_lo, inner_hi); b < bins; ++b) edge(b);

  const std::int64_t oldest =
      std::max<std::int64_t>(0, frames_done - static_cast<std::int64_t>(spectra_frames) + 1);

  double best = 0;
  std::size_t best_index = 0;
  for (std::size_t i = 0; i < drift_grid.size(); ++i) {
    double score = 0;
    for (std::size_t s = 0; s < preamble_count; ++s) {
      const Cell& cell_at = cells[i * preamble_count + s];
      const std::int64_t f = frames_done - cell_at.frames_back;
      if (f < oldest) {
        score = -1e9;
        break;
      }
      if (!cell_at.valid) continue;
      const float* r = &spectra[(static_cast<std::size_t>(f) & (spectra_frames - 1)) * bins];
      // Interpolated between bins, so the score peaks at the right drift.
      const std::size_t b0 = cell_at.bin;
      const float frac = cell_at.frac;
      const float cell = r[b0] * (1 - frac) + r[b0 + 1] * frac;
      // Half of the same tone one symbol earlier is taken off: before its symbol a preamble
      // tone is not there yet, while a late alignment (a tone ringing on in a room with no
      // direct path) finds it there.
      const std::int64_t before = f - frames_per_symbol_int;
      float earlier = 0;
      if (before >= oldest) {
        const float* q = &spectra[(static_cast<std::size_t>(before) & (spectra_frames - 1)) * bins];
        earlier = q[b0] * (1 - frac) + q[b0 + 1] * frac;
      }
      score += std::min(kCellCap, cell) - 0.5f * std::min(kCellCap, earlier);
    }
    score /= static_cast<double>(preamble_count);
    drift_scores[i] = score;
    if (score > best) {
      best = score;
      best_index = i;
    }
  }
  // With a strong signal the capped cells saturate over a range of drifts: take the middle of
  // the plateau around the best, not its first point (nor the point a loud interferer lifts).
  std::size_t lo = best_index, hi = best_index;
  while (lo > 0 && drift_scores[lo - 1] >= best - 1e-3) --lo;
  while (hi + 1 < drift_grid.size() && drift_scores[hi + 1] >= best - 1e-3) ++hi;
  const double best_drift = 0.5 * (drift_grid[lo] + drift_grid[hi]);
  if (best >= options.detection_threshold && (!candidate.active || best > candidate.score)) {
    candidate = {true, best, frames_done, best_drift};
  }
  if (candidate.active && frames_done - candidate.frame >= 3) {
    start_slot(candidate);
    candidate.active = false;
  }
}

// Preamble energy for a (start, drift) hypothesis, summed over its symbols. The symbols'
// times follow `time_drift` (the detector's), the tones `drift`: over a short preamble in a
// reverberant room, per-symbol timing wanders too much to carry the drift.
double Receiver::Impl::preamble_energy(double t0, double drift, double time_drift) noexcept {
  double e[64], coef[64] = {};
  std::size_t start[64] = {};
  const std::size_t count = std::min<std::size_t>(preamble_count, 64);
  for (std::size_t s = 0; s < count; ++s) {
    const auto first =
        static_cast<std::int64_t>(std::llround(t0 + static_cast<double>(s * n) / (1 + time_drift)));
    if (!available(first, n)) return -1;
    start[s] = static_cast<std::size_t>(first);
    coef[s] = goertzel_coefficient(profile.tone_hz(profile.preamble[s]) * (1 + drift));
  }
  detail::goertzel_lanes(ring.data(), ring_mask, start, coef, count, n, e);
  // Logarithms, each capped at 8 times the median symbol: one symbol hit by a loud interferer
  // must not pull the whole preamble toward it.
  double sorted[64];
  std::copy(e, e + count, sorted);
  std::nth_element(sorted, sorted + count / 2, sorted + count);
  const double cap = 8 * sorted[count / 2] + 1e-20;
  double sum = 0;
  for (std::size_t s = 0; s < count; ++s) sum += std::log(std::min(e[s], cap) + 1e-20);
  return sum;
}

void Receiver::Impl::start_slot(const Candidate& c) noexcept {
  ++counters.detections;
  TRACE("detect frame %lld score %.2f drift %.4f\n", static_cast<long long>(c.frame), c.score,
        c.drift);
  const double nn = static_cast<double>(n);
  const double t_last = static_cast<double>(c.frame) * static_cast<double>(hop);
  const double t0_coarse = t_last - static_cast<double>(preamble_count - 1) * nn / (1 + c.drift);
  // Ignore a detection inside a frame already in reception (its own preamble seen again, or
  // data that happens to look like a preamble): one band carries one frame at a time.
  // A detection before the header is known may be a false one next to the real preamble: it
  // gets a slot of its own and the header check decides.
  for (const auto& s : slots) {
    if (!s.active) continue;
    if (std::abs(t0_coarse - s.t0) < 2 * nn) return;
    const double end = s.t0 + static_cast<double>(s.total) * nn / (1 + s.drift) + nn;
    if (s.header_done && t0_coarse > s.t0 && t0_coarse < end) return;
    // Inside a frame's header, past its preamble: its own data looking like a preamble. (A
    // real preamble there, after a false detection, waits for the false header to fail.)
    const double preamble_span = static_cast<double>(preamble_count + 2) * nn;
    if (t0_coarse > s.t0 + preamble_span && t0_coarse < end) return;
  }
  Slot* slot = nullptr;
  for (auto& s : slots)
    if (!s.active) {
      slot = &s;
      break;
    }
  if (slot == nullptr) {
    ++counters.slots_busy;
    return;
  }
  // Coarse-to-fine search of the start and the drift on the preamble itself.
  double best = -1e300, best_t = t0_coarse, best_d = c.drift;
  // Stage 0: the whole drift range at the detector's time, so that a detector misled by an
  // interferer (a sweep crossing the preamble's cells) cannot confine the search.
  for (double d : drift_grid) {
    for (int i = -2; i <= 2; ++i) {
      const double t = t0_coarse + i * nn / 8;
      const double e = preamble_energy(t, d, d);
      if (e != -1 && e > best) {
        best = e;
        best_t = t;
        best_d = d;
      }
    }
  }
  const double time_drift = best_d;
  const double step_coarse =
      profile.tone_spacing_hz() / profile.tone_hz(profile.tone_count - 1) * 0.25;
  // The detector places the start within half a hop (n/4) and the drift within half a grid
  // step; stage 1 covers that, stage 2 refines by 4.
  for (int stage = 0; stage < 2; ++stage) {
    const double t_step = stage == 0 ? nn / 12 : nn / 48;
    const double d_step = stage == 0 ? step_coarse / 4 : step_coarse / 16;
    const double t_c = best_t, d_c = best_d;
    for (int i = -4; i <= 4; ++i) {
      for (int k = -4; k <= 4; ++k) {
        const double t = t_c + i * t_step, d = d_c + k * d_step;
        const double e = preamble_energy(t, d, time_drift);
        if (e != -1 && e > best) {
          best = e;
          best_t = t;
          best_d = d;
        }
      }
    }
  }
  TRACE("fine t0 %.1f drift %.5f energy %g\n", best_t, best_d, best);
  const double quality = best > -1e300 ? preamble_quality(best_t, best_d) : 0.0;
  if (quality < kMinPreambleQuality) {
    ++counters.rejected_detections;
    return;
  }
  *slot = Slot{true,
               best_t,
               best_d,
               quality,
               0,
               0,
               false,
               0,
               {},
               {},
               std::move(slot->amplitude),
               std::move(slot->amplitude_scale),
               std::move(slot->energy),
               std::move(slot->noise),
               std::move(slot->probe),
               0.0,
               0};
  slot->shape.preamble = preamble_count;
  slot->shape.header = header_symbols();
  slot->total = preamble_count + slot->shape.header;
}

// The mean power of the quiet bins in the STFT frame starting at internal sample `start`, added
// to every active slot whose frame has begun: its noise floor for the SNR (fill_stats). Frames
// of flushed silence are left out.
void Receiver::Impl::measure_quiet(std::int64_t start) noexcept {
  if (in_silence(start, start + static_cast<std::int64_t>(n))) return;
  if (!(quiet_gain > 0)) return;
  double sum = 0;
  for (std::size_t b = quiet_lo; b < quiet_hi; ++b)
    sum += static_cast<double>(fft_out[b][0]) * fft_out[b][0] +
           static_cast<double>(fft_out[b][1]) * fft_out[b][1];
  const double mean = sum / quiet_gain;  // per bin, as the band would see it
  for (auto& s : slots) {
    if (!s.active || static_cast<double>(start) < s.t0) continue;
    s.quiet_sum += mean;
    ++s.quiet_frames;
  }
}

// How clearly a preamble shows its tones: the median over its symbols of (energy at the
// expected tone) / (mean energy at six other grid tones). A detection needs
// kMinPreambleQuality.
double Receiver::Impl::preamble_quality(double t0, double drift) noexcept {
  double ratio[64], expected[64], other[64];
  const std::size_t count = std::min<std::size_t>(preamble_count, 64);
  double strongest = 0;
  for (std::size_t s = 0; s < count; ++s) {
    const double t = t0 + static_cast<double>(s * n) / (1 + drift);
    const std::size_t tone = profile.preamble[s];
    static constexpr std::size_t kSteps[] = {0, 3, 7, 12, 19, 26, 33};
    double coef[std::size(kSteps)], e7[std::size(kSteps)];
    for (std::size_t k = 0; k < std::size(kSteps); ++k)
      coef[k] = goertzel_coefficient(profile.tone_hz((tone + kSteps[k]) % profile.tone_count) *
                                     (1 + drift));
    if (!fetch(static_cast<std::int64_t>(std::llround(t)), n, window_scratch.data())) return 0;
    detail::goertzel_bank(window_scratch.data(), n, coef, std::size(kSteps), e7);
    const double e = e7[0];
    double others = 0;
    for (std::size_t k = 1; k < std::size(kSteps); ++k) others += e7[k];
    expected[s] = e;
    other[s] = others / 6;
    strongest = std::max({strongest, e, other[s]});
  }
  // Against the mean of the other tones, but never less than 30 dB under the strongest
  // energy seen: in a clean signal a misaligned window still leaks a little everywhere.
  for (std::size_t s = 0; s < count; ++s)
    ratio[s] = expected[s] / std::max(other[s], std::max(1e-3 * strongest, 1e-30));
  std::nth_element(ratio, ratio + count / 2, ratio + count);
  return ratio[count / 2];
}

}  // namespace argonaut::phonemes
