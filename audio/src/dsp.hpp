// Private DSP helpers of the channel simulator: fractional-delay kernels, seeds, FFT sizes and a
// thread-safe wrapper around FFTW plan creation (only fftwf_execute* is thread-safe).
#pragma once

#include <fftw3.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <numbers>
#include <span>
#include <vector>

namespace argonaut::audio::detail {

/// Taps of the windowed-sinc fractional delay (Hann window), centred between taps 31 and 32.
inline constexpr int kSincTaps = 64;
inline constexpr int kSincHalf = kSincTaps / 2;

/// Adds gain * h(t - delay_samples) to out, where h is a 64-tap Hann-windowed sinc (unit DC
/// gain). Taps that fall outside out are dropped.
inline void add_fractional_impulse(std::span<float> out, double delay_samples, double gain) {
  const double base = std::floor(delay_samples);
  const double frac = delay_samples - base;
  const auto first = static_cast<std::int64_t>(base) - (kSincHalf - 1);
  double taps[kSincTaps];
  double sum = 0;
  for (int k = 0; k < kSincTaps; ++k) {
    const double t = static_cast<double>(k - (kSincHalf - 1)) - frac;  // in (-32, 32)
    const double w = 0.5 * (1.0 + std::cos(std::numbers::pi * t / kSincHalf));
    const double s =
        std::abs(t) < 1e-12 ? 1.0 : std::sin(std::numbers::pi * t) / (std::numbers::pi * t);
    taps[k] = w * s;
    sum += taps[k];
  }
  const double norm = gain / sum;
  for (int k = 0; k < kSincTaps; ++k) {
    const std::int64_t i = first + k;
    if (i >= 0 && i < static_cast<std::int64_t>(out.size()))
      out[static_cast<std::size_t>(i)] += static_cast<float>(taps[k] * norm);
  }
}

/// splitmix64: derives independent seeds from one seed and a stream index.
inline std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) noexcept {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Smallest n >= min_size of the form 2^a 3^b 5^c (fast for FFTW), even.
inline std::size_t fft_size(std::size_t min_size) {
  std::size_t best = 2;
  while (best < min_size) best *= 2;
  for (std::size_t p5 = 1; p5 <= best; p5 *= 5)
    for (std::size_t p35 = p5; p35 <= best; p35 *= 3) {
      std::size_t n = p35;
      while (n < min_size) n *= 2;
      if (n % 2 == 0 && n < best) best = n;
    }
  return best;
}

inline std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

struct FftwFree {
  void operator()(void* p) const noexcept { fftwf_free(p); }
};

/// A real FFT pair of one size: forward r2c and inverse c2r, plans made once (FFTW_ESTIMATE).
class RealFft {
 public:
  explicit RealFft(std::size_t n) : n_(n) {
    real_ = static_cast<float*>(fftwf_malloc(sizeof(float) * n));
    spec_ = static_cast<fftwf_complex*>(fftwf_malloc(sizeof(fftwf_complex) * (n / 2 + 1)));
    std::lock_guard lock(fftw_planner_mutex());
    fwd_ = fftwf_plan_dft_r2c_1d(static_cast<int>(n), real_, spec_, FFTW_ESTIMATE);
    inv_ = fftwf_plan_dft_c2r_1d(static_cast<int>(n), spec_, real_, FFTW_ESTIMATE);
  }
  ~RealFft() {
    {
      std::lock_guard lock(fftw_planner_mutex());
      fftwf_destroy_plan(fwd_);
      fftwf_destroy_plan(inv_);
    }
    fftwf_free(real_);
    fftwf_free(spec_);
  }
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;

  [[nodiscard]] std::size_t size() const noexcept { return n_; }
  [[nodiscard]] std::size_t bins() const noexcept { return n_ / 2 + 1; }
  float* real() noexcept { return real_; }
  fftwf_complex* spectrum() noexcept { return spec_; }
  void forward() noexcept { fftwf_execute(fwd_); }  // real() -> spectrum()
  void inverse() noexcept { fftwf_execute(inv_); }  // spectrum() -> real(), scaled by n

 private:
  std::size_t n_;
  float* real_ = nullptr;
  fftwf_complex* spec_ = nullptr;
  fftwf_plan fwd_ = nullptr, inv_ = nullptr;
};

}  // namespace argonaut::audio::detail
