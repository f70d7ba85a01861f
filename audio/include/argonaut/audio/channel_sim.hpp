// The channel simulator: what happens to sound between a robot's speaker and another robot's
// microphones. Used by tests, benchmarks and the demo; every random choice is seeded.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "argonaut/audio/block.hpp"

namespace argonaut::audio {

struct Vec3 {
  double x = 0, y = 0, z = 0;  ///< metres
};

// ---------------------------------------------------------------------------------------------
// Levels and noise
// ---------------------------------------------------------------------------------------------

/// Sample range [begin, end) from the first to the last 5 ms window whose mean power is within
/// 40 dB of the loudest window (the definition of a waveform's active span).
struct SampleSpan {
  std::size_t begin = 0, end = 0;
};
[[nodiscard]] SampleSpan active_span(std::span<const float> x, double sample_rate_hz);
/// Mean power over active_span(); 0 for silence.
[[nodiscard]] double active_power(std::span<const float> x, double sample_rate_hz);

enum class NoiseColour { white, pink, brown };

/// Adds Gaussian noise of the given variance (per sample) to every channel, independent per
/// channel. Pink and brown noise are scaled to the same total variance.
void add_noise(Buffer& buffer, double variance, NoiseColour colour, std::uint64_t seed);
/// The noise variance that gives `snr_db` against a clean signal of mean power `signal_power`.
[[nodiscard]] double noise_variance_for_snr(double signal_power, double snr_db) noexcept;

/// Hard clipping at `db_below_peak` dB below the buffer's peak (e.g. 20 → clip at peak/10).
void clip_below_peak(Buffer& buffer, double db_below_peak);
/// Quantises to `bits` (2..32) signed levels over [-1, 1].
void quantise(Buffer& buffer, int bits);

/// The receiver's view of a sender whose clock runs fast by `drift` relative to the receiver's
/// (e.g. +0.02: everything the sender emits is 2 % higher in pitch and 2 % shorter). Resampled
/// with libsoxr; |drift| <= 0.1.
[[nodiscard]] Buffer apply_clock_drift(const Buffer& in, double drift);

/// Delays every channel by a (fractional) number of seconds, growing the buffer.
[[nodiscard]] Buffer delay(const Buffer& in, double delay_s);

/// Mixes `b` into `a` starting at sample `offset` (a grows as needed), b scaled by `gain`.
void mix_into(Buffer& a, const Buffer& b, std::size_t offset, double gain = 1.0);

/// A spherically isotropic (diffuse) noise field at microphones `mics_m` (metres, any frame):
/// per frequency bin, independent complex Gaussian spectra coloured by the Cholesky factor of
/// the diffuse-field coherence sinc(2 pi f d_ij / c) between microphones d_ij apart, so the
/// field is what a room's ambient noise looks like to an array (coherent at low frequencies,
/// incoherent above c / 2d). White spectrum, unit variance per channel, zero mean; seeded.
/// @throws std::invalid_argument for no microphones, a non-positive rate or speed of sound.
[[nodiscard]] Buffer diffuse_noise(std::span<const Vec3> mics_m, std::size_t frames,
                                   double sample_rate_hz, std::uint64_t seed,
                                   double speed_of_sound_m_s = 343.0);

// ---------------------------------------------------------------------------------------------
// Interferers
// ---------------------------------------------------------------------------------------------

/// A linear tone sweep from f0 to f1 and back, repeatedly (period_s per up-down cycle).
[[nodiscard]] Buffer tone_sweep(double f0_hz, double f1_hz, double period_s, double duration_s,
                                double sample_rate_hz, double amplitude = 0.5);
/// Speech babble: several espeak-ng voices talking over each other (espeak-ng must be on PATH;
/// @throws std::runtime_error naming the command if it fails). Deterministic for a seed.
[[nodiscard]] Buffer speech_babble(int talkers, double duration_s, double sample_rate_hz,
                                   std::uint64_t seed);
/// Music-like tones: random chords of harmonic notes with attack and decay.
[[nodiscard]] Buffer music_tones(double duration_s, double sample_rate_hz, std::uint64_t seed);

// ---------------------------------------------------------------------------------------------
// Rooms
// ---------------------------------------------------------------------------------------------

struct RoomConfig {
  Vec3 size_m{6.0, 5.0, 3.0};
  double rt60_s = 0.3;      ///< 0: free field (direct path only)
  bool direct_path = true;  ///< false: the direct sound is blocked, only reflections arrive
  double speed_of_sound_m_s = 343.0;
  /// Image-source order; -1 picks one from RT60. Beyond it a seeded, exponentially decaying
  /// diffuse tail completes the response to the set RT60.
  int max_order = -1;
  std::uint64_t seed = 1;
};

/// One point of a moving emitter's path: at time t_s (from the start of its signal) it is at
/// position_m; positions in between are linear. Doppler follows from the time-varying delay.
struct Waypoint {
  double t_s = 0;
  Vec3 position_m{};
};

/// Reverberation time of an impulse response by Schroeder backward integration: a least-squares
/// line through the energy decay curve from -5 to -35 dB (T30), or -5 to -25 dB (T20) when the
/// curve does not reach -35 dB, extrapolated to 60 dB. 0 if neither range is reached.
[[nodiscard]] double measure_rt60(std::span<const float> impulse_response, double sample_rate_hz);

/// Shoebox room with the image-source model (Allen & Berkley 1979), 1/r spreading, fractional
/// delays (windowed sinc), wall absorption set from RT60 (Eyring), several microphones.
///
/// Conventions (see docs/AUDIO.md): the gain of a path of length r metres is beta^order / r
/// (1/r spreading, gain 1 at 1 m; the same as the free field of simulate()), its delay r / c.
/// Every wall has the same pressure reflection coefficient beta = sqrt(1 - alpha), alpha from
/// Eyring's formula RT60 = 24 ln(10) V / (-c S ln(1 - alpha)). Image sources are complete up to a
/// hand-over time t_h (all images arriving before t_h, of order <= max_order when set); after t_h
/// a seeded diffuse tail decaying 60 dB per RT60, energy-matched to the images just before t_h,
/// completes the response. For several microphones the tail is a sum of 128 plane waves from
/// quasi-uniform directions, so its coherence between microphones a distance d apart follows
/// the diffuse-field sinc(2 pi f d / c). rt60_s == 0 is the free field: direct path only, the
/// walls and the room size are ignored.
class ShoeboxRoom {
 public:
  /// @throws std::invalid_argument for a non-positive size, negative RT60 or speed of sound.
  explicit ShoeboxRoom(const RoomConfig& config);

  [[nodiscard]] const RoomConfig& config() const noexcept { return config_; }
  /// The walls' pressure reflection coefficient (0 in the free field).
  [[nodiscard]] double reflection_coefficient() const noexcept { return beta_; }

  /// Impulse responses from `source` to each microphone, sampled at sample_rate_hz.
  [[nodiscard]] std::vector<std::vector<float>> impulse_responses(Vec3 source,
                                                                  std::span<const Vec3> mics,
                                                                  double sample_rate_hz) const;

  /// Renders a mono signal emitted at a fixed position to every microphone (one channel each).
  [[nodiscard]] Buffer render(const Buffer& source_mono, Vec3 source,
                              std::span<const Vec3> mics) const;

  /// Renders a moving emitter (path of at least one waypoint) to every microphone. The direct
  /// path and the six first-order images move (time-varying delay and 1/r gain per output
  /// sample, from the retarded time, hence Doppler); higher orders and the tail are rendered
  /// static from the position at the middle of the signal.
  /// @throws std::invalid_argument for an empty path or waypoints out of time order.
  [[nodiscard]] Buffer render_moving(const Buffer& source_mono, std::span<const Waypoint> path,
                                     std::span<const Vec3> mics) const;

 private:
  RoomConfig config_;
  double beta_ = 0;
};

// ---------------------------------------------------------------------------------------------
// The whole channel, composed
// ---------------------------------------------------------------------------------------------

struct Emitter {
  Buffer signal;               ///< mono
  Vec3 position_m{1, 1, 1};    ///< used when path is empty
  std::vector<Waypoint> path;  ///< moving emitter when non-empty
  double start_s = 0;          ///< when it starts, on the receiver's time line
  double gain = 1.0;
  double clock_drift = 0;  ///< this sender's clock relative to the receiver's (see above)
};

struct ChannelConfig {
  std::optional<RoomConfig> room;  ///< none: free field with 1/r loss and delay
  std::vector<Vec3> mics{{3.0, 2.5, 1.0}};
  double output_rate_hz = 48000;
  double lead_in_s = 0.5;  ///< silence (noise only) before the first emitter and after the last
  double lead_out_s = 0.5;
  /// White noise SNR against the clean, un-roomed signal of emitter 0 (active_power of its
  /// signal as emitted, times its gain), as the issue defines SNR. Empty: no noise.
  std::optional<double> snr_db;
  NoiseColour noise_colour = NoiseColour::white;
  std::optional<double> clip_db_below_peak;
  std::optional<int> quantise_bits;
  std::uint64_t seed = 1;
};

/// Renders every emitter through the room to the microphones, adds noise, clips, quantises.
[[nodiscard]] Buffer simulate(const ChannelConfig& config, std::span<const Emitter> emitters);

}  // namespace argonaut::audio
