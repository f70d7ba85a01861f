// Test and benchmark signals for direction: analytic plane and spherical waves with exact
// fractional delays, tone sequences, and a spherically diffuse noise field (audio's simulator
// adds spatially white noise only; this fills the gap until it has one).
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

inline std::vector<float> white(std::size_t n, std::uint64_t seed, float sigma = 0.1f) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.0f, sigma);
  std::vector<float> x(n);
  for (float& v : x) v = g(rng);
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
    for (std::size_t n = 0; n < b.frames(); ++n)
      b.channel[m][n] = delayed_sample(source, static_cast<double>(n) - delay);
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
    for (std::size_t n = 0; n < b.frames(); ++n)
      b.channel[m][n] =
          delayed_sample(source, static_cast<double>(n) - delay) / static_cast<float>(r);
  }
  return b;
}

/// A tone sequence like a phoneme message: `count` fragments of `fragment_s` each, frequencies
/// drawn from a grid between lo and hi, 5 ms raised-cosine ramps.
inline std::vector<float> tone_sequence(std::size_t count, double fragment_s, double lo_hz,
                                        double hi_hz, double rate, std::uint64_t seed,
                                        std::vector<float>* tones = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, 15);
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

/// In-place iterative radix-2 FFT (n a power of two); inverse without the 1/n.
inline void fft(std::vector<std::complex<double>>& a, bool inverse) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = 2 * std::numbers::pi / static_cast<double>(len) * (inverse ? 1 : -1);
    const std::complex<double> wl(std::cos(ang), std::sin(ang));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> w(1);
      for (std::size_t k = 0; k < len / 2; ++k) {
        const auto u = a[i + k], v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        w *= wl;
      }
    }
  }
}

/// Spherically isotropic diffuse noise at the microphones of `mics` (any frame, metres): per
/// frequency bin, independent Gaussian spectra coloured by the Cholesky factor of the diffuse
/// coherence sinc(w d_ij / c). Unit variance per channel, white spectrum.
inline audio::Buffer diffuse_noise(std::span<const Vec3> mics, std::size_t frames, double rate,
                                   std::uint64_t seed, double c = 343.2) {
  const std::size_t m_n = mics.size();
  std::size_t n = 1;
  while (n < frames) n <<= 1;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<std::vector<std::complex<double>>> spec(m_n, std::vector<std::complex<double>>(n));
  std::vector<double> gam(m_n * m_n), l(m_n * m_n);
  for (std::size_t k = 1; k < n / 2; ++k) {
    const double w = 2 * std::numbers::pi * static_cast<double>(k) * rate / static_cast<double>(n);
    for (std::size_t i = 0; i < m_n; ++i)
      for (std::size_t j = 0; j < m_n; ++j) {
        const double dx = mics[i].x - mics[j].x, dy = mics[i].y - mics[j].y,
                     dz = mics[i].z - mics[j].z;
        const double x = w * std::sqrt(dx * dx + dy * dy + dz * dz) / c;
        gam[i * m_n + j] = (x < 1e-9 ? 1.0 : std::sin(x) / x) + (i == j ? 1e-6 : 0.0);
      }
    std::fill(l.begin(), l.end(), 0.0);
    for (std::size_t i = 0; i < m_n; ++i)
      for (std::size_t j = 0; j <= i; ++j) {
        double s = gam[i * m_n + j];
        for (std::size_t q = 0; q < j; ++q) s -= l[i * m_n + q] * l[j * m_n + q];
        l[i * m_n + j] = i == j ? std::sqrt(std::max(s, 1e-12)) : s / l[j * m_n + j];
      }
    std::complex<double> z[kMaxMics];
    for (std::size_t i = 0; i < m_n; ++i) z[i] = {g(rng), g(rng)};
    for (std::size_t i = 0; i < m_n; ++i) {
      std::complex<double> v{};
      for (std::size_t j = 0; j <= i; ++j) v += l[i * m_n + j] * z[j];
      spec[i][k] = v;
      spec[i][n - k] = std::conj(v);
    }
  }
  audio::Buffer out(m_n, frames, rate);
  const double scale = 1.0 / std::sqrt(static_cast<double>(n));  // unit variance
  for (std::size_t i = 0; i < m_n; ++i) {
    fft(spec[i], true);
    for (std::size_t t = 0; t < frames; ++t)
      out.channel[i][t] = static_cast<float>(spec[i][t].real() * scale / std::sqrt(2.0));
  }
  return out;
}

/// Runs an estimator in streaming mode over a buffer in blocks, collecting every Estimate's
/// directions (copied).
struct Collected {
  double t_s;
  std::vector<Doa> doas;
};

}  // namespace argonaut::direction::test
