// Helpers of the audio tests: tones and a precise single-tone frequency/phase estimator.
#pragma once

#include <argonaut/audio/block.hpp>

#include <cmath>
#include <complex>
#include <cstddef>
#include <numbers>
#include <span>
#include <vector>

namespace argonaut::audio::test {

inline Buffer tone(double f_hz, double duration_s, double rate_hz, double amplitude = 0.5,
                   double phase = 0) {
  const auto n = static_cast<std::size_t>(std::llround(duration_s * rate_hz));
  Buffer b(1, n, rate_hz);
  for (std::size_t i = 0; i < n; ++i)
    b.channel[0][i] = static_cast<float>(
        amplitude *
        std::sin(2 * std::numbers::pi * f_hz * static_cast<double>(i) / rate_hz + phase));
  return b;
}

/// Hann-windowed DTFT of x at frequency f (complex, normalised to the amplitude of a sine).
inline std::complex<double> dtft(std::span<const float> x, double rate_hz, double f_hz) {
  std::complex<double> acc = 0;
  double wsum = 0;
  const auto n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double w =
        0.5 - 0.5 * std::cos(2 * std::numbers::pi * (static_cast<double>(i) + 0.5) / n);
    const double ph = -2 * std::numbers::pi * f_hz * static_cast<double>(i) / rate_hz;
    acc += w * static_cast<double>(x[i]) * std::complex<double>(std::cos(ph), std::sin(ph));
    wsum += w;
  }
  return 2.0 * acc / wsum;
}

/// Frequency of the strongest tone within [lo, hi]: coarse grid, then golden-section search.
inline double peak_frequency(std::span<const float> x, double rate_hz, double lo, double hi) {
  const double step = rate_hz / static_cast<double>(x.size()) / 4.0;
  double best_f = lo, best = -1;
  for (double f = lo; f <= hi; f += step) {
    const double m = std::abs(dtft(x, rate_hz, f));
    if (m > best) best = m, best_f = f;
  }
  double a = best_f - step, b = best_f + step;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 40; ++it) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (std::abs(dtft(x, rate_hz, c)) > std::abs(dtft(x, rate_hz, d)))
      b = d;
    else
      a = c;
  }
  return 0.5 * (a + b);
}

inline double rms(std::span<const float> x) {
  double s = 0;
  for (float v : x) s += static_cast<double>(v) * v;
  return x.empty() ? 0 : std::sqrt(s / static_cast<double>(x.size()));
}

}  // namespace argonaut::audio::test
