// Private: the shared front end of every estimator (framing, window, FFTW, covariance), the
// peak picker and the confidence map.
#pragma once

#include <fftw3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <span>
#include <stdexcept>
#include <vector>

#include "argonaut/direction/estimator.hpp"

namespace argonaut::direction::detail {

/// FFTW's planner is not thread-safe; only fftwf_execute* is. Every plan is made under this.
std::mutex& fftw_planner_mutex();

/// fftwf_malloc'd array (SIMD-aligned), freed on destruction.
template <typename T>
class FftwArray {
 public:
  explicit FftwArray(std::size_t n) : n_(n) {
    p_ = static_cast<T*>(fftwf_malloc(sizeof(T) * (n == 0 ? 1 : n)));
    if (!p_) throw std::bad_alloc();
    std::memset(static_cast<void*>(p_), 0, sizeof(T) * (n == 0 ? 1 : n));
  }
  ~FftwArray() { fftwf_free(p_); }
  FftwArray(const FftwArray&) = delete;
  FftwArray& operator=(const FftwArray&) = delete;
  T* data() noexcept { return p_; }
  const T* data() const noexcept { return p_; }
  T& operator[](std::size_t i) noexcept { return p_[i]; }
  [[nodiscard]] std::size_t size() const noexcept { return n_; }

 private:
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

/// RAII fftwf_plan.
class FftwPlan {
 public:
  FftwPlan() = default;
  /// Takes ownership; call with fftw_planner_mutex() held.
  void reset(fftwf_plan p) {
    if (!p) throw std::runtime_error("FFTW could not make a plan");
    p_ = p;
  }
  ~FftwPlan() {
    if (p_) {
      std::lock_guard lock(fftw_planner_mutex());
      fftwf_destroy_plan(p_);
    }
  }
  FftwPlan(const FftwPlan&) = delete;
  FftwPlan& operator=(const FftwPlan&) = delete;
  void execute() const noexcept { fftwf_execute(p_); }

 private:
  fftwf_plan p_ = nullptr;
};

/// Spatial covariance over the kept band: r[pair(i, j) * bins + b] = sum of X_i X_j^* (i <= j)
/// for bin bin_lo + b, with a per-bin weight (the band or tones of this estimate).
struct Covariance {
  std::size_t mics = 0;
  std::size_t bin_lo = 0;
  std::size_t bins = 0;
  std::size_t fft_size = 0;
  double sample_rate_hz = 0;
  double c_m_s = 343;
  std::vector<std::complex<float>> r;
  std::vector<float> weight;
  std::array<bool, kMaxMics> live{};
  std::size_t live_count = 0;
  float level_db = -200;
  float penalty = 1;  ///< confidence factor (clipping)
  bool any_frame = false;
  /// Onset weighting: the smoothed power of the last onset_lag_hops_ frames, a ring of
  /// [slot * bins + b], and the next slot to overwrite (the oldest).
  std::vector<float> history;
  std::size_t history_slot = 0;

  [[nodiscard]] std::size_t pair_offset(std::size_t i, std::size_t j) const noexcept {
    return upper_index(i, j) * bins;
  }
  [[nodiscard]] std::size_t upper_index(std::size_t i, std::size_t j) const noexcept {
    // row-major upper triangle including the diagonal, i <= j
    return i * (2 * mics - i + 1) / 2 + (j - i);
  }
  /// Angular frequency (rad/s) of bin b.
  [[nodiscard]] double omega(std::size_t b) const noexcept {
    return 2.0 * 3.14159265358979323846 * static_cast<double>(bin_lo + b) * sample_rate_hz /
           static_cast<double>(fft_size);
  }
};

struct FrameInfo {
  bool finite = true;
  bool clipped = false;
  float level_db = -200;
};

class FrontEnd {
 public:
  FrontEnd(const ArrayGeometry& geometry, const EstimatorConfig& config);

  /// Windows and transforms `count` (<= frame) samples of each channel starting at `offset`
  /// (zero-padding the rest); fills X. Rejects non-finite input.
  FrameInfo transform(std::span<const float* const> channels, std::size_t offset,
                      std::size_t count) noexcept;
  /// cov = alpha * cov + w X X^H, w per bin the onset weight against cov's history (1 when
  /// the weighting is off); then records this frame's power in the history.
  void accumulate(Covariance& cov, float alpha) noexcept;
  /// Live microphones from the covariance's diagonal.
  void mark_live(Covariance& cov) noexcept;
  void zero(Covariance& cov) noexcept;
  void default_weights(Covariance& cov) noexcept;

  ArrayGeometry geometry;
  EstimatorConfig config;
  double c_m_s = 343;
  std::size_t mics = 0, n = 0, hop = 0, bin_lo = 0, bins = 0;
  Counters counters{};
  Covariance stream_cov, shot_cov;
  std::vector<float> spectrum;

  // Streaming framing: buf[c * n + i], fill samples valid.
  std::vector<float> buf;
  std::vector<const float*> buf_ptrs;
  std::size_t fill = 0;
  std::int64_t buf_first_frame = 0;
  std::int64_t expected_next = 0;
  bool have_expected = false;
  float clip_memory = 0;  ///< decays; > 0 while recent frames were clipped

 private:
  FftwArray<float> in_;
  FftwArray<fftwf_complex> out_;
  FftwPlan plan_;
  std::vector<float> window_;
  double level_scale_ = 1;
  std::vector<std::complex<float>> x_;  // [c * bins + b]
  // Onset weighting: power of the current frame summed over mics, smoothed over 5 bins; the
  // history holds onset_lag_hops_ frames (about one frame length); onset_decay_ is the energy
  // factor a reverberant tail keeps over that time (0: weighting off).
  std::vector<float> power_;
  std::vector<float> onset_weight_;
  std::size_t onset_lag_hops_ = 1;
  float onset_decay_ = 0;
};

/// Greedy peak picking on a circular grid with suppression: local maxima, highest first, each at
/// least min_separation from the ones taken, each (after the first) at least
/// secondary_peak_ratio of the first's height above the mean. Points where valid[g] is false
/// are ignored (the hidden half of a linear array). Returns how many indices were written.
std::size_t pick_peaks(std::span<const float> spectrum, std::span<const bool> valid,
                       const EstimatorConfig& config, std::span<std::size_t> out) noexcept;

/// Azimuth of grid point g.
[[nodiscard]] double grid_azimuth(std::size_t g, std::size_t grid_points) noexcept;

/// The calibrated map from an estimator's peak statistic to P(error < 10 deg).
enum class QualityKind { srp, music };
[[nodiscard]] float confidence_from_quality(QualityKind kind, float quality, std::size_t live_mics,
                                            bool mirrored) noexcept;
/// The calibrated map for the narrowband cue path (SRP-PHAT over a message's span, only the bins
/// within one bin of its tones; CueLocator): P(error < 10 deg) from the quality and the number
/// of microphones. Fitted separately from the broadband map (docs/DIRECTION.md, "Confidence").
[[nodiscard]] float cue_confidence_from_quality(float quality, std::size_t mics) noexcept;

/// Catmull-Rom interpolation of f at fractional index x (1 <= x <= size - 3).
[[nodiscard]] inline float cubic_at(const float* f, float x) noexcept {
  const int i = static_cast<int>(x);
  const float t = x - static_cast<float>(i);
  const float p0 = f[i - 1], p1 = f[i], p2 = f[i + 1], p3 = f[i + 2];
  return p1 + 0.5f * t *
                  (p2 - p0 +
                   t * (2.0f * p0 - 5.0f * p1 + 4.0f * p2 - p3 + t * (3.0f * (p1 - p2) + p3 - p0)));
}

/// Refines a grid peak by two rounds of three-point parabolic steps on f. Returns the azimuth
/// and writes the value there.
template <typename F>
double refine_parabolic(double az, double step, F&& f, double& value) noexcept {
  double f0 = f(az);
  for (int round = 0; round < 2; ++round) {
    const double fm = f(az - step), fp = f(az + step);
    const double den = fm - 2.0 * f0 + fp;
    double shift = 0;
    if (den < 0)
      shift = std::clamp(0.5 * (fm - fp) / den, -1.0, 1.0) * step;
    else
      shift = fp > fm ? step : (fm > fp ? -step : 0.0);
    const double cand = az + shift;
    const double fc = f(cand);
    if (fc >= f0) az = cand, f0 = fc;
    step /= 4.0;
  }
  value = f0;
  return wrap_pi(az);
}

}  // namespace argonaut::direction::detail
