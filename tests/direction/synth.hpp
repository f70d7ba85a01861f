// Test and benchmark signals for direction: analytic plane and spherical waves with exact
// fractional delays and tone sequences. Diffuse noise comes from audio (audio::diffuse_noise).
#pragma once

#include <cmath>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "argonaut/audio/block.hpp"
#include "argonaut/direction/estimator.hpp"
#include "argonaut/direction/geometry.hpp"

namespace argonaut::direction::test {

/// Uniform in [0, 1) from the engine's top 53 bits. std::mt19937_64's output is fixed by the
/// standard but std::uniform_*_distribution's and std::normal_distribution's algorithms are
/// not, so seeded signals made with those differ between standard libraries; these do not.
inline double unit_uniform(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
/// Standard normal by Box-Muller (portable, see unit_uniform()).
inline double unit_normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - unit_uniform(rng);  // (0, 1]
  const double u2 = unit_uniform(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

inline std::vector<float> white(std::size_t n, std::uint64_t seed, float sigma = 0.1f) {
  std::mt19937_64 rng(seed);
  std::vector<float> x(n);
  for (float& v : x) v = static_cast<float>(sigma * unit_normal(rng));
  return x;
}

/// y[n] = x(n - delay) by a Blackman-windowed sinc of 2 * half taps.
inline float delayed_sample(const std::vector<float>& x, double t, int half = 32) {
  const auto i0 = static_cast<long>(std::floor(t));
  double acc = 0;
  for (long k = i0 - half + 1; k <= i0 + half; ++k) {
    if (k < 0 || k >= static_cast<long>(x.size())) continue;
    const double u = t - static_cast<double>(k);
    const double sinc =
        std::abs(u) < 1e-12 ? 1.0 : std::sin(std::numbers::pi * u) / (std::numbers::pi * u);
    const double w = 0.42 + 0.5 * std::cos(std::numbers::pi * u / half) +
                     0.08 * std::cos(2 * std::numbers::pi * u / half);
    acc += static_cast<double>(x[static_cast<std::size_t>(k)]) * sinc * w;
  }
  return static_cast<float>(acc);
}

/// out[n] = x(n - delay) for every n, the same kernel as delayed_sample() computed once (the
/// fractional part of a constant delay is the same for every sample): 64 multiply-adds per
/// sample instead of 64 sinc and window evaluations.
inline void delay_into(const std::vector<float>& x, double delay, std::vector<float>& out,
                       float gain = 1.0f, int half = 32) {
  const double fl = std::floor(-delay);
  const double f = -delay - fl;  // t = n - delay = (n + fl) + f
  const auto shift = static_cast<long>(fl);
  std::vector<double> w(static_cast<std::size_t>(2 * half));
  for (int j = -half; j < half; ++j) {  // k = i0 - j, u = t - k = f + j
    const double u = f + j;
    const double sinc =
        std::abs(u) < 1e-12 ? 1.0 : std::sin(std::numbers::pi * u) / (std::numbers::pi * u);
    const double win = 0.42 + 0.5 * std::cos(std::numbers::pi * u / half) +
                       0.08 * std::cos(2 * std::numbers::pi * u / half);
    w[static_cast<std::size_t>(j + half)] = sinc * win;
  }
  const auto nx = static_cast<long>(x.size());
  for (std::size_t n = 0; n < out.size(); ++n) {
    const long i0 = static_cast<long>(n) + shift;
    double acc = 0;
    for (int j = -half; j < half; ++j) {
      const long k = i0 - j;
      if (k < 0 || k >= nx) continue;
      acc += static_cast<double>(x[static_cast<std::size_t>(k)]) * w[static_cast<std::size_t>(j + half)];
    }
    out[n] = static_cast<float>(acc) * gain;
  }
}

/// Every microphone of `geo` hears `source` as a plane wave from azimuth `az` (array frame),
/// delays relative to the array origin, plus `lead` samples of silence in front.
inline audio::Buffer plane_wave(const ArrayGeometry& geo, const std::vector<float>& source,
                                double az, double rate, double c = 343.2, double el = 0,
                                std::size_t lead = 64) {
  audio::Buffer b(geo.size(), source.size() + 2 * lead, rate);
  const double ux = std::cos(el) * std::cos(az), uy = std::cos(el) * std::sin(az),
               uz = std::sin(el);
  for (std::size_t m = 0; m < geo.size(); ++m) {
    const Vec3& p = geo.mics()[m];
    const double delay = -(p.x * ux + p.y * uy + p.z * uz) / c * rate + static_cast<double>(lead);
    delay_into(source, delay, b.channel[m]);
  }
  return b;
}

/// A point source at `pos` (array frame, metres): delay |pos - p_m| / c and gain 1 / r.
inline audio::Buffer spherical_wave(const ArrayGeometry& geo, const std::vector<float>& source,
                                    Vec3 pos, double rate, double c = 343.2) {
  audio::Buffer b(geo.size(), source.size() + 512, rate);
  for (std::size_t m = 0; m < geo.size(); ++m) {
    const Vec3& p = geo.mics()[m];
    const double r = std::sqrt((pos.x - p.x) * (pos.x - p.x) + (pos.y - p.y) * (pos.y - p.y) +
                               (pos.z - p.z) * (pos.z - p.z));
    const double delay = r / c * rate;
    delay_into(source, delay, b.channel[m], 1.0f / static_cast<float>(r));
  }
  return b;
}

/// A tone sequence like a phoneme message: `count` fragments of `fragment_s` each, frequencies
/// drawn from a grid between lo and hi, 5 ms raised-cosine ramps.
inline std::vector<float> tone_sequence(std::size_t count, double fragment_s, double lo_hz,
                                        double hi_hz, double rate, std::uint64_t seed,
                                        std::vector<float>* tones = nullptr) {
  std::mt19937_64 rng(seed);
  const auto pick = [](std::mt19937_64& r) { return static_cast<int>(r() >> 60); };  // 0..15
  const auto frag = static_cast<std::size_t>(fragment_s * rate);
  const auto ramp = static_cast<std::size_t>(0.005 * rate);
  std::vector<float> x(count * frag, 0.0f);
  for (std::size_t f = 0; f < count; ++f) {
    const double hz = lo_hz + (hi_hz - lo_hz) * pick(rng) / 15.0;
    if (tones) tones->push_back(static_cast<float>(hz));
    for (std::size_t i = 0; i < frag; ++i) {
      double g = 0.3;
      if (i < ramp)
        g *= 0.5 -
             0.5 * std::cos(std::numbers::pi * static_cast<double>(i) / static_cast<double>(ramp));
      if (frag - i < ramp)
        g *= 0.5 - 0.5 * std::cos(std::numbers::pi * static_cast<double>(frag - i) /
                                  static_cast<double>(ramp));
      x[f * frag + i] = static_cast<float>(
          g * std::sin(2 * std::numbers::pi * hz * static_cast<double>(i) / rate));
    }
  }
  return x;
}

/// Runs an estimator in streaming mode over a buffer in blocks, collecting every Estimate's
/// directions (copied).
struct Collected {
  double t_s;
  std::vector<Doa> doas;
};

}  // namespace argonaut::direction::test
