// The one interface every direction-of-arrival estimator sits behind (in the spirit of
// pyroomacoustics' DOA base class): a common front end frames the multichannel stream, windows
// it, transforms it with FFTW and keeps the spatial covariance (cross-spectral matrix) of the
// band of interest; each estimator turns that covariance into directions.
//
// Two ways in:
//  - streaming, process(block, sink): any block size; every completed hop updates an
//    exponentially averaged covariance (time constant EstimatorConfig::integration_s) and yields
//    one Estimate (zero or more directions) to the sink. Real-time safe: no allocation, no lock.
//  - one shot, locate(view, begin, end, band): averages the covariance over exactly the frames
//    [begin, end) of a view, in a given band or at given tones, and estimates once (what a Cue or
//    a whole clip needs). No allocation either.
//
// All memory (FFTW plans and buffers, covariance, steering tables, Eigen matrices of fixed
// maximum size) is made in the constructor.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <numbers>
#include <span>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "argonaut/audio/block.hpp"
#include "argonaut/direction/geometry.hpp"

namespace argonaut::direction {

/// Most directions one estimate can hold.
inline constexpr std::size_t kMaxSources = 8;

/// Errors of the streaming path (std::error_code, category "argonaut.direction").
enum class errc {
  wrong_channel_count = 1,  ///< the block's channel count differs from the array's mics
  sample_rate_mismatch,     ///< the block's rate differs from EstimatorConfig::sample_rate_hz
  bad_block,                ///< null channel pointer or zero-length block
};
[[nodiscard]] const std::error_category& error_category() noexcept;
[[nodiscard]] std::error_code make_error_code(errc e) noexcept;

struct EstimatorConfig {
  double sample_rate_hz = 48000;     ///< the stream's rate; blocks at another rate are refused
  std::size_t frame_samples = 1024;  ///< FFT length (>= 64)
  std::size_t hop_samples = 768;     ///< 16 ms at 48 kHz; 1 <= hop <= frame
  double band_low_hz = 300;          ///< band the covariance is kept for, 0 < low < high
  double band_high_hz = 6000;        ///< <= sample_rate / 2
  double temperature_c = 20;         ///< sets the speed of sound
  /// Streaming: time constant of the covariance's exponential average (seconds, > 0).
  double integration_s = 0.06;
  std::size_t grid_points = 180;  ///< coarse azimuth grid over the full circle (>= 36)
  std::size_t max_sources = 1;    ///< at most this many directions per estimate, <= kMaxSources
  /// MUSIC: dimension of the signal subspace (1 .. mics - 1); 0 means max_sources.
  std::size_t signal_dimension = 0;
  double min_separation_rad = 20 * std::numbers::pi / 180;  ///< between two reported sources
  /// A second (third...) peak is reported only when its height above the spectrum's mean is at
  /// least this fraction of the first peak's (SRP-PHAT: its height in the residual left once
  /// the stronger sources' beam patterns are subtracted, above the residual's mean).
  double secondary_peak_ratio = 0.5;
  /// SRP-PHAT with max_sources > 1 (CLEAN): a further source is reported only when its
  /// residual height above the residual's mean is at least clean_peak_ratio times the first
  /// peak's height and at least clean_peak_z times the residual's RMS spread about that mean
  /// (over the grid away from the sources found and outside min_separation_rad of the
  /// candidate: what reflections and diffuse noise leave), or clean_strong_peak_z times it
  /// when the height is at least secondary_peak_ratio times the first's. 0 turns the spread
  /// test off and the plain secondary_peak_ratio test applies instead.
  double clean_peak_z = 3.0;
  double clean_strong_peak_z = 2.0;  ///< see clean_peak_z
  double clean_peak_ratio = 0.35;    ///< see clean_peak_z
  /// Direct-path emphasis (the precedence effect): each frame's cross-spectra count, per bin,
  /// with the share of its power that the decaying tail of the sound heard one frame length
  /// earlier cannot explain, max(0, 1 - d P(t - frame) / P(t)) (P: power summed over the
  /// microphones and smoothed over 5 bins; d: the energy decay over one frame length of a tail
  /// falling 60 dB in onset_decay_s seconds). Onsets, where the direct sound leads its
  /// reverberation, count fully; a steady sound counts 1 - d; a reverberant tail (and
  /// stationary noise) counts little or nothing. 0 turns the weighting off (every frame counts
  /// 1).
  double onset_decay_s = 1.0;
  /// SRP-PHAT and GCC-PHAT: each pair's bins are weighted by Knapp and Carter's maximum-
  /// likelihood weight CDR^2 / (1 + 2 CDR), with the pair's coherent-to-diffuse power ratio
  /// (CDR) estimated from its coherence against the spherically diffuse coherence
  /// sinc(w d / c) (Schwarz and Kellermann 2015, their DOA-independent estimator), so bins
  /// where diffuse noise or reverberation dominate (or where no signal is) count little.
  /// false: plain PHAT (every bin counts 1).
  bool diffuse_weighting = true;
  double min_confidence = 0.02;  ///< directions below this confidence are not reported
  double min_level_dbfs = -90;   ///< frames quieter than this in the band yield nothing
};

/// One direction found by one estimate.
struct Doa {
  float azimuth_rad = 0;  ///< array frame A, counter-clockwise from +x_A, (-pi, pi]
  float confidence = 0;   ///< [0, 1]: calibrated P(error < 10 deg), see docs/DIRECTION.md
  float quality = 0;      ///< the raw peak statistic the confidence is mapped from
  bool mirrored = false;  ///< linear array: the mirror image about its axis is as likely
};

/// What one hop (or one locate call) produced.
struct Estimate {
  std::int64_t first_frame = 0;  ///< stream index of the first sample of the latest frame used
  std::size_t frame_samples = 0;
  double sample_rate_hz = 0;
  float level_db = -200;      ///< in-band level of the latest frame, dB re full scale
  std::span<const Doa> doas;  ///< most confident first; valid until the next call
  /// Stream time (seconds) of the latest frame's centre.
  [[nodiscard]] double time_s() const noexcept {
    return sample_rate_hz > 0
               ? (static_cast<double>(first_frame) + 0.5 * static_cast<double>(frame_samples)) /
                     sample_rate_hz
               : 0.0;
  }
};

/// Receives one Estimate per hop. Called from inside process(); must not throw.
class DoaSink {
 public:
  virtual ~DoaSink() = default;
  virtual void on_estimate(const Estimate& estimate) noexcept = 0;
};

/// Anomalies, counted rather than logged (libcanard's err struct).
struct Counters {
  std::uint64_t hops = 0;               ///< frames analysed
  std::uint64_t nan_frames = 0;         ///< frames with NaN or Inf samples: dropped, no bearing
  std::uint64_t clipped_frames = 0;     ///< frames with > 1 % of a channel's samples at full scale
  std::uint64_t dead_channel_hops = 0;  ///< hops where a microphone was silent (left out)
  std::uint64_t quiet_hops = 0;         ///< hops below min_level_dbfs: no bearing
  std::uint64_t discontinuities = 0;    ///< blocks whose first_frame did not follow on
  std::uint64_t refused_blocks = 0;     ///< blocks refused with an error_code
};

namespace detail {
class FrontEnd;
struct Covariance;
}  // namespace detail

/// Restricts a locate() call to a band and, optionally, to the bins of a few tones.
struct Band {
  double low_hz = 0;                  ///< 0: the configured band
  double high_hz = 0;                 ///< 0: the configured band
  std::span<const float> tones_hz{};  ///< non-empty: only the bins within +-1 of these tones
};

class Estimator {
 public:
  virtual ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  /// "SRP-PHAT", "GCC-PHAT", "MUSIC", "NormMUSIC".
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;

  /// Streams one block (any length, planar, the array's channel order). For each completed hop
  /// calls sink.on_estimate() once. Refuses (and counts) a block with the wrong channel count or
  /// sample rate. A block whose first_frame does not follow the previous one restarts framing.
  /// Real-time safe: no allocation, no lock, no exception.
  [[nodiscard]] std::error_code process(const audio::BlockView& block, DoaSink& sink) noexcept;

  /// Estimates once from the frames inside [begin_frame, end_frame) of `view` (indices into the
  /// view, not the stream), averaging the covariance over all analysis frames that fit (at least
  /// one: a span shorter than a frame is zero-padded). Does not touch the streaming state.
  /// Returns the directions (valid until the next call); empty when nothing is found.
  /// No allocation. @throws std::invalid_argument for a channel count or rate mismatch or a
  /// span outside the view.
  std::span<const Doa> locate(const audio::BlockView& view, std::size_t begin_frame,
                              std::size_t end_frame, const Band& band = {});
  /// The Estimate of the last locate() call (its first_frame is the view's first_frame + begin).
  [[nodiscard]] const Estimate& last_estimate() const noexcept { return last_; }

  /// Forgets the streaming state (covariance, framing); counters are kept.
  void reset() noexcept;
  [[nodiscard]] const Counters& counters() const noexcept;
  [[nodiscard]] const ArrayGeometry& geometry() const noexcept;
  [[nodiscard]] const EstimatorConfig& config() const noexcept;
  [[nodiscard]] double speed_of_sound() const noexcept;
  /// Spatial spectrum of the last estimate on the grid (grid_points values, azimuth of point g
  /// is 2 pi g / grid_points, wrapped), (SRP/GCC: the normalised steered response; MUSIC: the
  /// pseudo-spectrum in dB).
  [[nodiscard]] std::span<const float> spectrum() const noexcept;

 protected:
  /// @throws std::invalid_argument naming the bad configuration value, or an array wider than
  /// max_aperture_m() allows for the frame length and rate.
  Estimator(const ArrayGeometry& geometry, const EstimatorConfig& config);
  /// Turns the covariance into directions (at most out.size()); noexcept, no allocation.
  virtual std::size_t estimate(const detail::Covariance& cov, std::span<Doa> out) noexcept = 0;
  [[nodiscard]] std::span<float> spectrum_storage() noexcept;

 private:
  std::unique_ptr<detail::FrontEnd> front_;
  Doa doas_[kMaxSources]{};
  Estimate last_{};
};

/// The largest distance between two microphones (metres; ArrayGeometry::aperture_m()) that an
/// estimator with frames of `frame_samples` at `sample_rate_hz` and `temperature_c` accepts:
/// the sound's delay across it may be at most a quarter frame less 4 samples,
/// (frame_samples / 4 - 4) c / sample_rate_hz (1.80 m for 1024 samples at 48 kHz, 20 degC).
/// Why: the pair correlations are the inverse FFT of one frame's cross-spectra, so they hold
/// delays within half a frame before wrapping round; CLEAN's beam pattern is read at up to
/// twice the delay, and a Hann frame's two copies of a sound overlap less and less as the delay
/// grows. Larger arrays are refused (std::invalid_argument naming this limit) rather than
/// estimated from wrapped-round lags. @throws std::invalid_argument as speed_of_sound_m_s().
[[nodiscard]] double max_aperture_m(std::size_t frame_samples, double sample_rate_hz,
                                    double temperature_c = 20);

/// Makes an estimator by name (pyroomacoustics' algorithms table): "SRP" / "SRP-PHAT" (the
/// default), "GCC" / "GCC-PHAT", "MUSIC", "NormMUSIC". @throws std::invalid_argument for an
/// unknown name or a bad configuration.
[[nodiscard]] std::unique_ptr<Estimator> make_estimator(std::string_view name,
                                                        const ArrayGeometry& geometry,
                                                        const EstimatorConfig& config = {});

}  // namespace argonaut::direction

template <>
struct std::is_error_code_enum<argonaut::direction::errc> : std::true_type {};
