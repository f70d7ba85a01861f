// Receiver stage 2: per-symbol tone energies as samples arrive, the timing fit, drift
// refinement and calibration.
#include "receiver_impl.hpp"

namespace argonaut::phonemes {

void Receiver::Impl::advance_slots(FrameSink& sink) noexcept {
  for (auto& s : slots) {
    while (s.active && s.symbols_done < s.total) {
      const std::size_t j = s.symbols_done;
      const double t = symbol_start(s, j);
      const double reach = static_cast<double>(n) / 4;
      if (t + reach + static_cast<double>(n) + 2 > static_cast<double>(written)) break;
      if (t - reach - 2 < static_cast<double>(written - static_cast<std::int64_t>(ring.size()))) {
        ++counters.overruns;
        s.active = false;
        break;
      }
      measure_symbol(s, j, t);
      ++s.symbols_done;
      if (s.symbols_done == s.total) {
        if (!s.header_done)
          finish_header(s);
        else
          finish_frame(s, sink);
      }
    }
  }
}

void Receiver::Impl::measure_symbol(Slot& s, std::size_t j, double t) noexcept {
  const std::size_t count = candidate_count(j);
  float* a = amplitude_scratch.data();
  double* coef = bank_coef.data();
  for (std::size_t c = 0; c < count; ++c)
    coef[c] = goertzel_coefficient(profile.tone_hz(candidate_tone(s, j, c)) * (1 + s.drift));
  float largest = 0;
  for (int o = 0; o < kOffsets; ++o) {
    const double start = t + (o - 2) * static_cast<double>(n) / 8;
    const auto first = static_cast<std::int64_t>(std::llround(start));
    fetch(first, n, window_scratch.data());
    detail::goertzel_bank(window_scratch.data(), n, coef, count, bank_energy.data());
    for (std::size_t c = 0; c < count; ++c) {
      const auto amp = static_cast<float>(std::sqrt(std::max(0.0, bank_energy[c])));
      a[static_cast<std::size_t>(o) * candidates + c] = amp;
      largest = std::max(largest, amp);
    }
  }
  if (j < preamble_count + header_symbols()) {
    // Frequency probes at the nominal timing (offset 0), for refine_drift().
    const auto first = static_cast<std::int64_t>(std::llround(t));
    fetch(first, n, window_scratch.data());
    for (int side = 0; side < 2; ++side) {
      const double d = (1 + s.drift) * (1 + (side == 0 ? -probe_drift : probe_drift));
      for (std::size_t c = 0; c < count; ++c)
        coef[c] = goertzel_coefficient(profile.tone_hz(candidate_tone(s, j, c)) * d);
      detail::goertzel_bank(window_scratch.data(), n, coef, count, bank_energy.data());
      for (std::size_t c = 0; c < count; ++c)
        s.probe[(j * 2 + static_cast<std::size_t>(side)) * candidates + c] =
            static_cast<float>(bank_energy[c]);
    }
  }
  // 16 bits relative to the symbol's largest amplitude: 1e-5 resolution, half the memory.
  const float scale = largest > 0 ? largest / 65535.0f : 0.0f;
  s.amplitude_scale[j] = scale;
  std::uint16_t* q = &s.amplitude[j * kOffsets * candidates];
  for (std::size_t k = 0; k < static_cast<std::size_t>(kOffsets) * candidates; ++k)
    q[k] =
        scale > 0 ? static_cast<std::uint16_t>(std::lround(std::min(65535.0f, a[k] / scale))) : 0;
}

// Fits timing offset(j) = a + b * j over symbols [first, count) by maximising the summed
// strongest-tone energy, then fills s.energy and s.noise at the fitted timing.
Receiver::Impl::TimingFit Receiver::Impl::fit_timing(Slot& s, std::size_t first,
                                                     std::size_t count) noexcept {
  const double nn = static_cast<double>(n);
  const double range = nn / 4;
  // The strongest candidate's amplitude at each offset: the fit's objective per symbol.
  for (std::size_t j = first; j < count; ++j) {
    for (int o = 0; o < kOffsets; ++o) {
      float m = 0;
      for (std::size_t c = 0; c < candidate_count(j); ++c)
        m = std::max(m, stored_amplitude(s, j, o, c));
      peak_curve[j * kOffsets + static_cast<std::size_t>(o)] = m;
    }
    // Each symbol's curve relative to its own best offset: every symbol has one vote, so that
    // a burst ten times louder than the signal in a third of the symbols (another robot's
    // tones on one of the robust profile's three sub-bands) cannot pull the fit toward
    // itself (bench_phonemes --section jammers --fit, chirps at SIR -10 dB: 15 -> 17 of 20).
    float* curve = &peak_curve[j * kOffsets];
    const float top = *std::max_element(curve, curve + kOffsets);
    if (top > 0)
      for (int o = 0; o < kOffsets; ++o) curve[o] /= top;
  }
  double best = -1, best_a = 0, best_b = 0;
  const double jmax = static_cast<double>(std::max<std::size_t>(count, 2) - 1);
  for (int stage = 0; stage < 2; ++stage) {
    const double a_step = stage == 0 ? range / 8 : range / 64;
    const double b_step = stage == 0 ? range / 8 / jmax : range / 64 / jmax;
    const double a_c = best_a, b_c = best_b;
    for (int ia = -8; ia <= 8; ++ia) {
      for (int ib = -8; ib <= 8; ++ib) {
        const double a = a_c + ia * a_step, b = b_c + ib * b_step;
        double sum = 0;
        for (std::size_t j = first; j < count; ++j) {
          const double m = peak_amplitude_at(j, a + b * static_cast<double>(j));
          sum += m * m;
        }
        if (sum > best) {
          best = sum;
          best_a = a;
          best_b = b;
        }
      }
    }
  }
  for (std::size_t j = first; j < count; ++j) {
    const double delta = best_a + best_b * static_cast<double>(j);
    double total = 0, peak = 0;
    const std::size_t cc = candidate_count(j);
    for (std::size_t c = 0; c < cc; ++c) {
      const double amp = amplitude_at(s, j, c, delta);
      const double e = amp * amp;
      s.energy[j * candidates + c] = static_cast<float>(e);
      total += e;
      peak = std::max(peak, e);
    }
    s.noise[j] = cc > 1 ? static_cast<float>((total - peak) / static_cast<double>(cc - 1)) : 0.0f;
  }
  return {best_a, best_b};
}

// Drift from frequency: the summed energy of each preamble and header symbol's strongest
// tone at -probe, 0, +probe relative frequency shift, with a parabola through the three.
// Long symbols make this far sharper than the timing slope. Returns the correction.
double Receiver::Impl::refine_drift(const Slot& s, std::size_t count) const noexcept {
  double minus = 0, centre = 0, plus = 0;
  for (std::size_t j = 0; j < count; ++j) {
    std::size_t best = 0;
    for (std::size_t c = 1; c < candidate_count(j); ++c)
      if (s.energy[j * candidates + c] > s.energy[j * candidates + best]) best = c;
    // Each symbol weighs the same (normalised by its centre energy), so that a symbol hit by
    // an interferer cannot pull the estimate.
    const double a = stored_amplitude(s, j, 2, best);
    const double e0 = a * a;
    if (!(e0 > 0)) continue;
    centre += 1;
    minus += std::min(4.0, s.probe[(j * 2) * candidates + best] / e0);
    plus += std::min(4.0, s.probe[(j * 2 + 1) * candidates + best] / e0);
  }
  const double curvature = minus - 2 * centre + plus;
  if (!(curvature < 0)) return 0;
  const double shift = 0.5 * (minus - plus) / curvature;  // in units of probe_drift
  return std::clamp(shift, -1.0, 1.0) * probe_drift;
}

// Moves the slot's timing model onto a fit over symbols [first, count) and a new drift: the
// fitted time of the middle symbol is kept, the symbol period follows the drift. The fit's
// slope is not taken as drift: in a reverberant room each symbol's energy peak wanders, and
// frequency (refine_drift) measures the drift far better.
void Receiver::Impl::anchor_timing(Slot& s, const TimingFit& fit, std::size_t first,
                                   std::size_t count, double new_drift) const noexcept {
  const std::size_t mid = (first + count - 1) / 2;
  const auto mid_samples =
      static_cast<double>(detail::symbol_start_samples(profile, s.shape, fragments, mid));
  const double t_mid =
      s.t0 + mid_samples / (1 + s.drift) + fit.offset + fit.slope * static_cast<double>(mid);
  s.drift = new_drift;
  s.t0 = t_mid - mid_samples / (1 + new_drift);
}

// Per-tone signal energy from the preamble, interpolated over the grid (linear in frequency
// between preamble tones), and the frame's noise floor (median of per-symbol estimates).
double Receiver::Impl::calibrate(const Slot& s, std::size_t count) noexcept {
  double floor = 0;
  {
    // median of the data symbols' noise estimates
    std::size_t m = 0;
    for (std::size_t j = preamble_count; j < count; ++j) noise_scratch[m++] = s.noise[j];
    if (m > 0) {
      std::nth_element(noise_scratch.begin(),
                       noise_scratch.begin() + static_cast<std::ptrdiff_t>(m / 2),
                       noise_scratch.begin() + static_cast<std::ptrdiff_t>(m));
      floor = noise_scratch[m / 2];
    }
  }
  floor = std::max(floor, 1e-30);
  for (std::size_t k = 0; k < profile.tone_count; ++k) {
    // nearest preamble tones below and above k
    double below_f = -1, below_g = 0, above_f = -1, above_g = 0;
    for (std::size_t p = 0; p < preamble_count; ++p) {
      const auto tone = static_cast<double>(profile.preamble[p]);
      const double g = std::max(0.0, static_cast<double>(s.energy[p * candidates]) - floor);
      if (tone <= static_cast<double>(k) && (below_f < 0 || tone > below_f)) {
        below_f = tone;
        below_g = g;
      }
      if (tone >= static_cast<double>(k) && (above_f < 0 || tone < above_f)) {
        above_f = tone;
        above_g = g;
      }
    }
    double g;
    if (below_f < 0)
      g = above_g;
    else if (above_f < 0 || above_f == below_f)
      g = below_g;
    else
      g = below_g + (above_g - below_g) * (static_cast<double>(k) - below_f) / (above_f - below_f);
    tone_gain[k] = static_cast<float>(std::max(g, 0.05 * floor));
  }
  // The preamble gives few, noisy samples of the response; the data symbols give many of the
  // average signal energy. Per-tone gain = average energy x the preamble's shape, shrunk
  // toward flat (square root) and bounded, so that noise in a few preamble symbols does not
  // mislead the likelihoods.
  // Each symbol's peak counts at most twice the median peak: an interferer louder than the
  // signal in a third of the symbols (a sweep or another robot's tones on one of the robust
  // profile's three sub-bands) would otherwise double the gain.
  double es = 0;
  std::size_t used = 0;
  for (std::size_t j = preamble_count; j < count; ++j) {
    double peak = 0;
    for (std::size_t c = 0; c < candidates; ++c)
      peak = std::max(peak, static_cast<double>(s.energy[j * candidates + c]));
    noise_scratch[used++] = static_cast<float>(peak);
  }
  if (used > 0) {
    std::nth_element(noise_scratch.begin(),
                     noise_scratch.begin() + static_cast<std::ptrdiff_t>(used / 2),
                     noise_scratch.begin() + static_cast<std::ptrdiff_t>(used));
    const double cap = 2.0 * noise_scratch[used / 2];
    for (std::size_t k = 0; k < used; ++k)
      es += std::min(cap, static_cast<double>(noise_scratch[k]));
  }
  if (used > 0) {
    es = std::max(es / static_cast<double>(used) - floor, 0.05 * floor);
    // Where bursts sit in more than half the symbols (another robot's tones at SIR -10 dB),
    // the median peak is itself a burst and the cap above does not hold the gain; the
    // preamble's tones are known, and a burst rarely lands next to one: the gain is at most
    // kPreambleGainCap times the median preamble symbol's energy at its tone.
    if (preamble_count >= 3) {
      double pre[64];
      const std::size_t pc = std::min<std::size_t>(preamble_count, 64);
      for (std::size_t p = 0; p < pc; ++p)
        pre[p] = std::max(0.0, static_cast<double>(s.energy[p * candidates]) - floor);
      std::nth_element(pre, pre + pc / 2, pre + pc);
      if (pre[pc / 2] > 0) es = std::min(es, kPreambleGainCap * pre[pc / 2]);
    }
    double mean_gain = 0;
    for (std::size_t k = 0; k < profile.tone_count; ++k) mean_gain += tone_gain[k];
    mean_gain /= static_cast<double>(profile.tone_count);
    for (std::size_t k = 0; k < profile.tone_count; ++k) {
      const double shape = std::clamp(tone_gain[k] / std::max(mean_gain, 1e-30), 0.25, 4.0);
      tone_gain[k] = static_cast<float>(es * std::sqrt(shape));
    }
  }
  return floor;
}

// Moves the energies of symbols [0, count) to a relative drift correction within the probes'
// reach, by quadratic interpolation through the energies at -probe, 0 and +probe.
void Receiver::Impl::shift_energies(Slot& s, std::size_t count, double correction) noexcept {
  const double x = std::clamp(correction / probe_drift, -1.0, 1.0);
  if (x == 0) return;
  for (std::size_t j = 0; j < count; ++j) {
    double total = 0, peak = 0;
    const std::size_t cc = candidate_count(j);
    for (std::size_t c = 0; c < cc; ++c) {
      const double a0 = stored_amplitude(s, j, 2, c);
      const double e0 = a0 * a0;
      const double em = s.probe[(j * 2) * candidates + c],
                   ep = s.probe[(j * 2 + 1) * candidates + c];
      const double e = std::max(0.0, e0 + 0.5 * x * (ep - em) + 0.5 * x * x * (ep - 2 * e0 + em));
      float& stored = s.energy[j * candidates + c];
      stored = e0 > 0 ? static_cast<float>(stored * (e / e0)) : static_cast<float>(e);
      total += stored;
      peak = std::max(peak, static_cast<double>(stored));
    }
    s.noise[j] = cc > 1 ? static_cast<float>((total - peak) / static_cast<double>(cc - 1)) : 0.0f;
  }
}

}  // namespace argonaut::phonemes
