// The streaming receiver's state and stages, shared by receiver.cpp (set-up, input, API),
// receiver_detect.cpp (STFT detector, fine sync), receiver_measure.cpp (per-symbol energies,
// timing, drift, calibration) and receiver_decode.cpp (likelihoods, Viterbi, RS, the room
// round). Internal to the phonemes module.
#pragma once

#include <fftw3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <numbers>
#include <span>
#include <vector>

#include "argonaut/audio/resample.hpp"
#include "argonaut/phonemes/receiver.hpp"
#include "coding.hpp"
#include "frame_layout.hpp"

// Build with -DARGONAUT_PHONEMES_TRACE to see the receiver's decisions on standard error.
#ifdef ARGONAUT_PHONEMES_TRACE
#define TRACE(...) std::fprintf(stderr, __VA_ARGS__)
#else
#define TRACE(...) \
  do {             \
  } while (0)
#endif

namespace argonaut::phonemes {
namespace detail {
// ln I0(x), the non-coherent detector's log-likelihood kernel.
double log_bessel_i0(double x) noexcept;

double log_sum_exp(double a, double b) noexcept;

// Goertzel: energies |sum x[t] e^{-i w_k t}|^2 of `count` tones over the same len samples;
// coef[k] = 2 cos(w_k). One Goertzel
// recursion is a chain of dependent multiply-adds, bound by latency: run eight side by side
// so they pipeline and vectorise (robust's 64 tones x 1200 samples went from 1.5 M cycles a
// symbol to a tenth of that).
void goertzel_bank(const float* x, std::size_t len, const double* coef, std::size_t count,
                   double* energy) noexcept;

// Energies of `count` tones, each over its own len samples of a power-of-two ring starting
// at start[k] (wrapping by mask): several windows of one preamble in one pass, the recursions
// side by side as in goertzel_bank.
void goertzel_lanes(const float* ring, std::size_t mask, const std::size_t* start,
                    const double* coef, std::size_t count, std::size_t len,
                    double* energy) noexcept;
}  // namespace detail

struct Receiver::Impl {
  static constexpr int kOffsets = 5;  // timing offsets per symbol: -2..2 eighths of a symbol
  static constexpr double kMaxDrift = 0.025;  // clock drift / Doppler searched: +-2.5 %
  static constexpr std::size_t kInputChunk = 1024;
  // A single cell of the preamble score counts at most this much, so that one strong tone (a
  // data symbol, an interferer) cannot make a preamble on its own.
  static constexpr float kCellCap = 10.0f;
  static constexpr double kMinPreambleQuality = 3.0;
  // Tone energies above this many times (signal + noise) are clipped in the likelihoods.
  static constexpr double kEnergyClip = 1.5;
  // A symbol with two or more cells above this share of (signal + noise) is jammed
  // (likelihoods()); jam energies are spread log-uniformly over this many nepers (1e6).
  // Chosen on bench_phonemes --section jammers --fit (bench seed 1, 10-20 trials) and the
  // noise section; docs quote the jammers section's scoring range.
  static constexpr double kJamLitShare = 0.5;
  static constexpr double kJamLogRange = 13.8;
  // calibrate(): the data symbols' gain is at most this many times the median preamble
  // symbol's energy (chosen like kJamLitShare: 1.5 and 1.2 tried, chirps at SIR -10 dB 17 and
  // 19 of 20 on the fitting seeds, white noise and rooms unchanged).
  static constexpr double kPreambleGainCap = 1.2;
  // The share of a tone's calibrated energy that the second decoding round (the reverberant
  // one) takes as known. Gains come from two or three symbols per tone, or from a preamble that
  // samples a few tones, and a room without a direct path makes each tone's gain Rayleigh:
  // there, treating half of it as known and the rest as Rayleigh spread decodes better
  // (bench_phonemes' room condition, 40 trials, RT60 1.0 s without a direct path: 25 -> 29 of 40
  // (default), 38 -> 40 (robust)). The first round takes the gains as exact: a spread model gives
  // up too much against a loud in-band interferer (tone sweep at SIR -15 dB: 19 -> 9 of 20).
  // Those are fitting trials; bench_phonemes scores the room section on a disjoint seed range
  // (its header comment), and docs/PHONEMES.md reports that range.
  static constexpr double kReverberantKnownGainShare = 0.5;
  // Frame::snr_db is clamped to this range: a frame with no measurable noise (a clean file, a
  // synthesised one) reports the cap, one with no measurable signal the floor.
  static constexpr double kSnrMinDb = -40;
  static constexpr double kSnrMaxDb = 60;

  // ---- configuration -------------------------------------------------------------------------
  Profile profile;
  ReceiverOptions options;
  double input_rate_hz;
  double internal_rate_hz;
  std::size_t n;  // samples per symbol, internal rate
  std::size_t preamble_count;
  // letters mode
  PhonemeSet set;
  std::uint32_t tag = 0;  ///< language_tag(profile), fed to every frame's CRC-24
  std::size_t fragments = 0;
  std::size_t candidates = 0;  // tones compared per symbol: M (coded) or the grid (letters)

  // ---- input ---------------------------------------------------------------------------------
  std::unique_ptr<audio::Resampler> resampler;
  std::vector<float> chunk_in, chunk_out;
  bool have_origin = false;
  std::int64_t input_origin = 0;  // input frame index of internal sample 0

  // ---- history ring at the internal rate ----------------------------------------------------
  std::vector<float> ring;
  std::size_t ring_write = 0;  // == written % ring.size()
  std::size_t ring_mask = 0;   // ring.size() - 1
  std::int64_t written = 0;    // internal samples written so far
  std::vector<float> window_scratch;

  // ---- STFT detector -------------------------------------------------------------------------
  std::size_t hop = 0, nfft = 0;
  float* fft_in = nullptr;
  fftwf_complex* fft_out = nullptr;
  fftwf_plan plan = nullptr;
  std::vector<float> hann;
  std::size_t bin_lo = 0, bins = 0;
  double bin_hz = 0;
  std::vector<float> spectra;  // ring of normalised band spectra, frames x bins
  std::size_t spectra_frames = 0;
  std::int64_t frames_done = 0;  // STFT frames computed; frame f starts at sample f * hop
  std::vector<float> median_scratch;
  std::vector<float> raw_row;                         // one frame's band powers
  std::vector<double> prefix;                         // their prefix sums
  std::size_t neighbour_near = 3, neighbour_far = 6;  // bins: 1.5 and 3 tone spacings
  std::vector<double> drift_grid;
  std::vector<double> drift_scores;  // the current frame's score per drift hypothesis
  struct Cell {
    std::int64_t frames_back = 0;
    std::size_t bin = 0;
    float frac = 0;
    bool valid = false;
  };
  std::vector<Cell> cells;  // [drift][preamble symbol]
  std::int64_t frames_per_symbol_int = 2;
  struct Candidate {
    bool active = false;
    double score = 0;
    std::int64_t frame = 0;
    double drift = 0;
  } candidate;

  // ---- decoding slots ------------------------------------------------------------------------
  struct Slot {
    bool active = false;
    double t0 = 0;     // internal sample of the start of the preamble
    double drift = 0;  // sender clock relative to ours
    double score = 0;
    std::size_t symbols_done = 0;  // channel symbols (preamble included) with energies
    std::size_t total = 0;         // channel symbols in the frame; header end until known
    bool header_done = false;
    std::size_t length = 0;
    std::array<std::uint8_t, detail::kHeaderBytes> header{};
    FrameShape shape{};
    // [symbol][offset][candidate] sqrt energies, 16-bit relative to the symbol's largest
    std::vector<std::uint16_t> amplitude;
    std::vector<float> amplitude_scale;  // [symbol]
    std::vector<float> energy;           // [symbol][candidate] at the fitted timing
    std::vector<float> noise;            // [symbol] local noise estimate
    // Preamble and header symbols: energy of every candidate with the frequencies moved by
    // -/+ probe_drift (at the nominal timing), for a frequency-domain drift refinement.
    std::vector<float> probe;  // [symbol][2][candidate]
    // Out-of-band noise seen by the STFT while the slot is active (fill_stats' noise floor).
    double quiet_sum = 0;  // sum over STFT frames of the mean quiet-bin power
    std::size_t quiet_frames = 0;
  };
  std::vector<Slot> slots;
  std::size_t max_symbols = 0;

  // ---- decoding scratch ----------------------------------------------------------------------
  std::vector<float> tone_gain;  // calibrated energy per grid tone
  std::vector<float> noise_scratch;
  std::vector<float> peak_curve;               // [symbol][offset]
  std::vector<float> amplitude_scratch;        // [offset][candidate] of one symbol
  std::vector<double> bank_coef, bank_energy;  // [candidate] Goertzel coefficients, energies
  std::vector<std::uint8_t> decoded;           // the last pass's Viterbi output, before RS
  std::vector<std::uint16_t> sent_tones;       // [symbol] re-encoded tone within the sub-band
  std::vector<double> gain_sum;
  std::vector<unsigned> gain_count;
  double probe_drift = 0;  // relative frequency shift of the drift probes
  std::vector<std::uint8_t> soft, soft_deinterleaved;
  std::vector<std::uint8_t> bits_out;
  std::vector<std::uint16_t> hard;
  std::vector<double> lambda;
  std::vector<double> tail_scratch;  // [candidate] predicted reverberant energy
  std::vector<double> posterior;     // [symbol % posterior_symbols][candidate]
  std::size_t posterior_symbols = 1;
  std::size_t hop_period = 0;          // symbols between visits to one sub-band (coded)
  std::size_t known_until = 0;         // sent_tones[preamble_count, known_until) are known
  std::array<double, 2> tail_power{};  // mean tail energy one and two hop cycles back
  // The second decoding round's room model: tails, neighbour leakage, gains in part unknown.
  bool reverberant = false;
  double known_gain_share = 1;  // of the calibrated gains (kReverberantKnownGainShare)
  double leak_ratio = 0;        // energy on each neighbour of the sent tone, over its own
  std::vector<double> noise_of, energy_of;  // [candidate] likelihood scratch
  std::unique_ptr<detail::ViterbiDecoder> viterbi;
  std::unique_ptr<detail::ReedSolomon> rs;
  // ---- SNR and span (fill_stats) ------------------------------------------------------------
  // FFT bins [quiet_lo, quiet_hi) above the band, clear of the signal's splatter and inside
  // the resampler's passband: white noise without the signal (see the constructor).
  std::size_t quiet_lo = 0, quiet_hi = 0;
  double quiet_gain = 0;  // sum over the quiet bins of the resampler's gain there over the band's
  double quiet_to_goertzel = 0;  // mean quiet-bin power -> noise energy of an n-sample Goertzel
  double symbol_shape = 1;       // mean(g^2) / mean(g)^2 of a symbol's ramped envelope g
  // Internal samples [silence_begin, silence_end): silence fed by flush(), not input.
  std::int64_t silence_begin = 0, silence_end = 0;
  std::int64_t input_end_frame = 0;  // one past the last input frame: input_origin + frames fed
  [[nodiscard]] bool in_silence(std::int64_t start, std::int64_t end) const noexcept {
    return start < silence_end && end > silence_begin;
  }
  void measure_quiet(std::int64_t start) noexcept;

  std::vector<std::uint8_t> reencoded_bits;
  std::vector<std::uint16_t> reencoded;
  Frame frame;
  ReceiverCounters counters;

  Impl(const Profile& p, double rate, const ReceiverOptions& o);

  ~Impl();

  // Copies internal samples [start, start + len) from the ring; false if not (or no longer) there.
  [[nodiscard]] bool available(std::int64_t start, std::size_t len) const noexcept {
    return start >= 0 && start + static_cast<std::int64_t>(len) <= written &&
           start >= written - static_cast<std::int64_t>(ring.size());
  }
  bool fetch(std::int64_t start, std::size_t len, float* out) const noexcept;

  [[nodiscard]] double goertzel_coefficient(double frequency_hz) const noexcept {
    return 2.0 * std::cos(2 * std::numbers::pi * frequency_hz / internal_rate_hz);
  }

  void push_internal(const float* x, std::size_t count, FrameSink& sink) noexcept;

  void detect_frame() noexcept;

  double preamble_energy(double t0, double drift, double time_drift) noexcept;

  void start_slot(const Candidate& c) noexcept;

  double preamble_quality(double t0, double drift) noexcept;

  [[nodiscard]] std::size_t header_symbols() const noexcept {
    return profile.mode == Mode::coded ? detail::coded_symbols(profile, detail::kHeaderBytes)
                                       : detail::digits_for_bits(profile, detail::kHeaderBytes * 8);
  }

  [[nodiscard]] double symbol_start(const Slot& s, std::size_t j) const noexcept {
    return s.t0 +
           static_cast<double>(detail::symbol_start_samples(profile, s.shape, fragments, j)) /
               (1 + s.drift);
  }

  // Tones compared for channel symbol j: the preamble's own tone, a coded symbol's sub-band,
  // or the whole grid in letter mode.
  std::size_t candidate_tone(const Slot& s, std::size_t j, std::size_t c) const noexcept {
    (void)s;
    if (j < preamble_count) return profile.preamble[j];
    if (profile.mode == Mode::letters) return c;
    return detail::subband_of(profile, j - preamble_count) * profile.tones_per_symbol + c;
  }
  std::size_t candidate_count(std::size_t j) const noexcept {
    return j < preamble_count ? 1 : candidates;
  }

  void advance_slots(FrameSink& sink) noexcept;

  void measure_symbol(Slot& s, std::size_t j, double t) noexcept;
  [[nodiscard]] float stored_amplitude(const Slot& s, std::size_t j, int o,
                                       std::size_t c) const noexcept {
    return s.amplitude_scale[j] *
           s.amplitude[(j * kOffsets + static_cast<std::size_t>(o)) * candidates + c];
  }

  [[nodiscard]] double amplitude_at(const Slot& s, std::size_t j, std::size_t c,
                                    double delta) const noexcept;

  [[nodiscard]] double peak_amplitude_at(std::size_t j, double delta) const noexcept {
    double u = std::clamp(delta / (static_cast<double>(n) / 8) + 2, 0.0,
                          static_cast<double>(kOffsets - 1));
    const auto k = std::min(static_cast<int>(u), kOffsets - 2);
    const double frac = u - k;
    const float* m = &peak_curve[j * kOffsets];
    return m[k] * (1 - frac) + m[k + 1] * frac;
  }

  struct TimingFit {
    double offset = 0;  ///< a, samples
    double slope = 0;   ///< b, samples per symbol
  };

  TimingFit fit_timing(Slot& s, std::size_t first, std::size_t count) noexcept;

  double refine_drift(const Slot& s, std::size_t count) const noexcept;

  void anchor_timing(Slot& s, const TimingFit& fit, std::size_t first, std::size_t count,
                     double new_drift) const noexcept;

  double calibrate(const Slot& s, std::size_t count) noexcept;

  // ---- reverberant tails (coded mode) ---------------------------------------------------------
  // In a room with RT60 1 s a tone decays only ~5.5 dB over the default hop's cycle of eight
  // symbols (92 ms), while a new tone builds up over several symbols: without a direct path
  // the tail of the tone sent one cycle earlier on the same sub-band is the commonest wrong
  // winner (about half of the symbol errors). Its energy is the room's late field, about the
  // same for every tone and unrelated to what that tone's own symbol measured, so it enters the
  // likelihoods as extra noise of mean tail_power[0] (one cycle back) and tail_power[1] (two
  // cycles back) on the candidate that was sent then: known tones (preamble, a checked header,
  // a previous pass's re-encoded decisions) or the earlier symbol's posterior.

  [[nodiscard]] int decided_tone(const Slot& s, std::size_t v) const noexcept;

  void estimate_tails(const Slot& s, std::size_t first, std::size_t count) noexcept;

  void predicted_tails(std::size_t j, double* tail) const noexcept;

  void likelihoods(const Slot& s, std::size_t j, double floor) noexcept;

  std::size_t soft_bits(const Slot& s, std::size_t first, std::size_t count, double floor) noexcept;

  bool decode_block(const Slot& s, std::size_t first, std::size_t symbols, std::size_t info_bytes,
                    double floor) noexcept;

  void shift_energies(Slot& s, std::size_t count, double correction) noexcept;

  void finish_header(Slot& s) noexcept;

  [[nodiscard]] FrameShape frame_shape_for(std::size_t length, bool segmented) const noexcept;

  void letter_digits(const Slot& s, std::size_t first, std::size_t count, double floor,
                     std::uint8_t* out, std::size_t out_bytes) noexcept;

  bool decode_payload(const Slot& s, std::size_t payload_first, std::size_t block, double floor,
                      Frame& f) noexcept;

  int rs_decode_with_erasures(std::size_t block) noexcept;

  void finish_frame(Slot& s, FrameSink& sink) noexcept;

  void reencode(std::span<const std::uint8_t> bytes, std::size_t symbols,
                std::uint16_t* tones) noexcept;

  bool learn_tone_gains(const Slot& s, std::size_t payload_first, std::size_t block) noexcept;

  bool learn_tone_gains_from_sent(const Slot& s, std::size_t end) noexcept;

  std::uint32_t count_corrected(const Slot& s, std::size_t payload_first) noexcept;

  bool decode_letters(const Slot& s, std::size_t first, double floor, Frame& f) noexcept;
  std::vector<double> s_lambda_;

  void fill_stats(const Slot& s, Frame& f) noexcept;

  void process(const audio::BlockView& block, FrameSink& sink) noexcept;

  void flush(FrameSink& sink) noexcept;

  void reset() noexcept {
    for (auto& s : slots) s.active = false;
    candidate.active = false;
  }
};

}  // namespace argonaut::phonemes
