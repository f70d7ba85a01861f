// Spherically diffuse noise at several microphones (channel_sim.hpp).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "argonaut/audio/channel_sim.hpp"
#include "dsp.hpp"

namespace argonaut::audio {

Buffer diffuse_noise(std::span<const Vec3> mics_m, std::size_t frames, double sample_rate_hz,
                     std::uint64_t seed, double speed_of_sound_m_s) {
  if (mics_m.empty()) throw std::invalid_argument("diffuse_noise: no microphones");
  if (!(sample_rate_hz > 0) || !(speed_of_sound_m_s > 0))
    throw std::invalid_argument("diffuse_noise: the sample rate and speed of sound must be > 0");
  const std::size_t m_n = mics_m.size();
  Buffer out(m_n, frames, sample_rate_hz);
  if (frames == 0) return out;
  const std::size_t n = detail::fft_size(std::max<std::size_t>(frames, 16));
  const std::size_t bins = n / 2 + 1;
  std::vector<double> dist(m_n * m_n);
  for (std::size_t i = 0; i < m_n; ++i)
    for (std::size_t j = 0; j < m_n; ++j) {
      const double dx = mics_m[i].x - mics_m[j].x, dy = mics_m[i].y - mics_m[j].y,
                   dz = mics_m[i].z - mics_m[j].z;
      dist[i * m_n + j] = std::sqrt(dx * dx + dy * dy + dz * dz);
    }
  // spec[i][k]: channel i's spectrum; bins 0 (DC) and n/2 (Nyquist) stay zero.
  std::vector<std::vector<double>> re(m_n, std::vector<double>(bins, 0.0)),
      im(m_n, std::vector<double>(bins, 0.0));
  std::mt19937_64 rng(detail::mix_seed(seed, 0xd1ff));
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> l(m_n * m_n), zr(m_n), zi(m_n);
  for (std::size_t k = 1; k + 1 < bins; ++k) {
    const double w = 2 * std::numbers::pi * static_cast<double>(k) * sample_rate_hz /
                     static_cast<double>(n) / speed_of_sound_m_s;
    // Cholesky of the coherence matrix (with a tiny diagonal load: it is singular for
    // coincident microphones and nearly so at low frequencies).
    for (std::size_t i = 0; i < m_n; ++i)
      for (std::size_t j = 0; j <= i; ++j) {
        const double x = w * dist[i * m_n + j];
        double s = (x < 1e-9 ? 1.0 : std::sin(x) / x) + (i == j ? 1e-6 : 0.0);
        for (std::size_t q = 0; q < j; ++q) s -= l[i * m_n + q] * l[j * m_n + q];
        l[i * m_n + j] = i == j ? std::sqrt(std::max(s, 1e-12)) : s / l[j * m_n + j];
      }
    for (std::size_t i = 0; i < m_n; ++i) {
      zr[i] = g(rng);
      zi[i] = g(rng);
    }
    for (std::size_t i = 0; i < m_n; ++i) {
      double vr = 0, vi = 0;
      for (std::size_t j = 0; j <= i; ++j) {
        vr += l[i * m_n + j] * zr[j];
        vi += l[i * m_n + j] * zi[j];
      }
      re[i][k] = vr;
      im[i][k] = vi;
    }
  }
  // c2r without normalisation: x[t] = 2 sum_k (a_k cos - b_k sin) has variance 4 (n/2 - 1)
  // with a, b ~ N(0, 1); scaled to unit variance.
  const double scale = 1.0 / std::sqrt(4.0 * (static_cast<double>(bins) - 2.0));
  detail::RealFft fft(n);
  for (std::size_t i = 0; i < m_n; ++i) {
    fftwf_complex* s = fft.spectrum();
    for (std::size_t k = 0; k < bins; ++k) {
      s[k][0] = static_cast<float>(re[i][k]);
      s[k][1] = static_cast<float>(im[i][k]);
    }
    fft.inverse();
    const float* x = fft.real();
    for (std::size_t t = 0; t < frames; ++t)
      out.channel[i][t] = static_cast<float>(static_cast<double>(x[t]) * scale);
  }
  return out;
}

}  // namespace argonaut::audio
