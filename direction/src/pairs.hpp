// Private: PHAT-weighted cross-correlations of every microphone pair (GCC-PHAT), computed from
// the covariance with one inverse FFT per pair, shared by SRP-PHAT and GCC-PHAT.
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <vector>

#include "frontend.hpp"

namespace argonaut::direction::detail {

struct MicPair {
  std::size_t i = 0, j = 0;
  double max_lag_samples = 0;  ///< |p_i - p_j| fs / c
};

/// Whether the live microphones lie on one horizontal line, and its direction.
bool live_linear(const ArrayGeometry& geometry, const Covariance& cov, double& axis_rad) noexcept;
/// The side of a linear array's axis that bearings are reported on (see ArrayGeometry).
bool reported_side(double axis_rad, double azimuth_rad) noexcept;
[[nodiscard]] inline double mirror_about(double axis_rad, double az) noexcept {
  return wrap_pi(2.0 * axis_rad - az);
}

/// Coherent-to-diffuse power ratio (>= 0) of a pair from its measured complex coherence
/// (re, im) and the diffuse field's real coherence n (Schwarz and Kellermann 2015, the
/// estimate that needs no direction of arrival). Branch-free float arithmetic, so a loop over
/// bins vectorises.
[[nodiscard]] inline float coherent_to_diffuse(float re, float im, float n) noexcept {
  // |coherence| -> 1 (a single frame, a clean plane wave) makes the denominator vanish: the
  // bound keeps the ratio finite (thousands; callers cap it lower).
  constexpr float kMaxCoherence2 = 0.9999f;
  const float c2 = re * re + im * im;
  const float shrink = std::sqrt(std::min(1.0f, kMaxCoherence2 / std::max(c2, 1e-30f)));
  re *= shrink, im *= shrink;
  const float m2 = std::min(c2, kMaxCoherence2);
  // (n - re)^2 + (1 - n^2) im^2 is the paper's radicand rearranged: never negative.
  const float root = std::sqrt((n - re) * (n - re) + (1.0f - n * n) * im * im);
  return std::max(0.0f, (n * re - m2 - root) / (m2 - 1.0f));
}

class PairCorrelator {
 public:
  /// with_psf: compute() also transforms the band's bin weights for each pair, for psf_at()
  /// (one more inverse FFT per pair; what subtracting a found source's beam pattern needs).
  PairCorrelator(const ArrayGeometry& geometry, const EstimatorConfig& config, double c_m_s,
                 std::size_t fft_size, std::size_t bin_lo, std::size_t bins, bool with_psf = false);

  /// PHAT-normalises every live pair's cross-spectrum, times the bin weights and (with
  /// EstimatorConfig::diffuse_weighting) the pair's ML weight from its coherent-to-diffuse
  /// ratio, and inverse transforms it. A pair with no weight left is not live. Returns the
  /// sum of the bin weights or 0 when no bin is used.
  double compute(const Covariance& cov) noexcept;

  [[nodiscard]] const std::vector<MicPair>& pairs() const noexcept { return pairs_; }
  [[nodiscard]] bool pair_live(std::size_t p) const noexcept { return live_[p]; }
  [[nodiscard]] std::size_t live_pairs() const noexcept { return live_count_; }
  /// Cross-correlation of pair p at fractional lag (samples), cubic-interpolated, normalised so
  /// a perfect plane wave gives 1. |lag| <= max_lag + 2.
  [[nodiscard]] float at(std::size_t p, float lag) const noexcept {
    return cubic_at(lags_.data() + p * width_, lag + static_cast<float>(half_)) * inv_norm_[p];
  }
  /// Exact (not interpolated) value at a delay in seconds, from the PHAT spectrum.
  [[nodiscard]] double exact(std::size_t p, double tau_s, const Covariance& cov) const noexcept;
  /// Raw lag buffer of pair p: index l in [-half, half] at lag_ptr(p)[l].
  [[nodiscard]] const float* lag_ptr(std::size_t p) const noexcept {
    return lags_.data() + p * width_ + half_;
  }
  [[nodiscard]] int half_width() const noexcept { return static_cast<int>(half_) - 3; }
  /// Point spread of pair p (with psf): what at() would read at lag offset `dlag` (samples) from
  /// the true lag of a clean plane wave with the band's bins (Covariance::weight) weighted
  /// evenly, 1 at 0. |dlag| <= 2 max_lag + 2.
  [[nodiscard]] float psf_at(std::size_t p, float dlag) const noexcept {
    return cubic_at(psf_.data() + p * psf_width_, dlag + static_cast<float>(psf_half_)) *
           inv_norm_[p];
  }

 private:
  std::vector<MicPair> pairs_;
  std::vector<bool> live_;
  std::size_t live_count_ = 0;
  std::size_t n_, bin_lo_, bins_;
  std::size_t half_ = 0, width_ = 0;
  bool diffuse_weighting_ = true;
  std::vector<float> inv_norm_;            // [p]: 1 / (2 * sum of pair p's weights)
  std::vector<float> diffuse_coherence_;   // [p * bins + b]: sinc(w_b d_p / c)
  std::vector<float> bin_weight_;          // [b]: the current pair's weights
  std::vector<std::complex<float>> phat_;  // [p * bins + b]
  std::vector<float> lags_;                // [p * width + half + l]
  bool with_psf_ = false;
  std::size_t psf_half_ = 0, psf_width_ = 0;
  std::vector<float> psf_;  // [p * psf_width + psf_half + l]
  FftwArray<fftwf_complex> spec_;
  FftwArray<float> time_;
  FftwPlan plan_;
};

}  // namespace argonaut::direction::detail
