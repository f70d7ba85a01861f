// The streaming receiver. Pipeline per input block:
//   resample to the profile's internal rate -> history ring -> STFT detector (preamble score
//   over a grid of clock-drift hypotheses) -> on detection, fine (time, drift) search on the
//   preamble -> per-symbol tone energies at five timing offsets, as the samples arrive ->
//   after the header: a (offset, drift) timing fit over all symbols so far, calibrated soft
//   decisions, Viterbi, header check -> at the end of the frame the same for the payload,
//   Reed-Solomon, CRC-24 -> Frame.
#include "argonaut/phonemes/receiver.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>
#include <optional>
#include <stdexcept>
// Build with -DARGONAUT_PHONEMES_TRACE to see the receiver's decisions on standard error.
#ifdef ARGONAUT_PHONEMES_TRACE
#define TRACE(...) std::fprintf(stderr, __VA_ARGS__)
#else
#define TRACE(...) \
  do {             \
  } while (0)
#endif

#include "argonaut/audio/resample.hpp"
#include "coding.hpp"
#include "frame_layout.hpp"

namespace argonaut::phonemes {

namespace {

constexpr int kOffsets = 5;          // timing offsets per symbol: -2..2 eighths of a symbol
constexpr double kMaxDrift = 0.025;  // clock drift / Doppler searched: +-2.5 %
constexpr std::size_t kInputChunk = 1024;
// A single cell of the preamble score counts at most this much, so that one strong tone (a
// data symbol, an interferer) cannot make a preamble on its own.
constexpr float kCellCap = 10.0f;
constexpr double kMinPreambleQuality = 3.0;
// Tone energies above this many times (signal + noise) are clipped in the likelihoods.
constexpr double kEnergyClip = 1.5;
// The share of a tone's calibrated energy that the second decoding round (the reverberant
// one) takes as known. Gains come from two or three symbols per tone, or from a preamble that
// samples a few tones, and a room without a direct path makes each tone's gain Rayleigh:
// there, treating half of it as known and the rest as Rayleigh spread decodes better
// (bench_phonemes' room condition, 40 trials, RT60 1.0 s without a direct path: 25 -> 29 of 40
// (default), 38 -> 40 (robust)). The first round takes the gains as exact: a spread model gives up
// too much against a loud in-band interferer (tone sweep at SIR -15 dB: 19 -> 9 of 20).
constexpr double kReverberantKnownGainShare = 0.5;

// ln I0(x), the non-coherent detector's log-likelihood kernel.
double log_bessel_i0(double x) noexcept {
  x = std::abs(x);
  if (x < 3.75) {
    const double t = (x / 3.75) * (x / 3.75);
    return std::log(
        1.0 + t * (3.5156229 +
                   t * (3.0899424 +
                        t * (1.2067492 + t * (0.2659732 + t * (0.0360768 + t * 0.0045813))))));
  }
  const double t = 3.75 / x;
  return x - 0.5 * std::log(x) +
         std::log(
             0.39894228 +
             t * (0.01328592 +
                  t * (0.00225319 +
                       t * (-0.00157565 +
                            t * (0.00916281 +
                                 t * (-0.02057706 +
                                      t * (0.02635537 + t * (-0.01647633 + t * 0.00392377))))))));
}

double log_sum_exp(double a, double b) noexcept {
  if (a < b) std::swap(a, b);
  return a + std::log1p(std::exp(b - a));
}

// Goertzel: energies |sum x[t] e^{-i w_k t}|^2 of `count` tones over the same len samples;
// coef[k] = 2 cos(w_k). One Goertzel
// recursion is a chain of dependent multiply-adds, bound by latency: run eight side by side
// so they pipeline and vectorise (robust's 64 tones x 1200 samples went from 1.5 M cycles a
// symbol to a tenth of that).
void goertzel_bank(const float* x, std::size_t len, const double* coef, std::size_t count,
                   double* energy) noexcept {
  // Four pairs of doubles: GCC's and Clang's vector extension, SSE2 registers on x86-64 (the
  // auto-vectoriser spilled the eight-lane loop to the stack).
  using Pair = double __attribute__((vector_size(16)));
  constexpr std::size_t kPairs = 4, kLanes = 2 * kPairs;
  for (std::size_t k0 = 0; k0 < count; k0 += kLanes) {
    const std::size_t lanes = std::min(kLanes, count - k0);
    Pair c[kPairs], s1[kPairs], s2[kPairs];
    for (std::size_t i = 0; i < kPairs; ++i) {
      c[i] = Pair{2 * i < lanes ? coef[k0 + 2 * i] : 0.0,
                  2 * i + 1 < lanes ? coef[k0 + 2 * i + 1] : 0.0};
      s1[i] = Pair{0.0, 0.0};
      s2[i] = Pair{0.0, 0.0};
    }
    for (std::size_t t = 0; t < len; ++t) {
      const double xt = x[t];
      const Pair xv = {xt, xt};
      for (std::size_t i = 0; i < kPairs; ++i) {
        const Pair s0 = xv + c[i] * s1[i] - s2[i];
        s2[i] = s1[i];
        s1[i] = s0;
      }
    }
    for (std::size_t i = 0; i < kPairs; ++i) {
      const Pair e = s1[i] * s1[i] + s2[i] * s2[i] - c[i] * s1[i] * s2[i];
      for (std::size_t h = 0; h < 2 && 2 * i + h < lanes; ++h) energy[k0 + 2 * i + h] = e[h];
    }
  }
}

// Energies of `count` tones, each over its own len samples of a power-of-two ring starting
// at start[k] (wrapping by mask): several windows of one preamble in one pass, the recursions
// side by side as in goertzel_bank.
void goertzel_lanes(const float* ring, std::size_t mask, const std::size_t* start,
                    const double* coef, std::size_t count, std::size_t len,
                    double* energy) noexcept {
  constexpr std::size_t kLanes = 8;
  for (std::size_t k0 = 0; k0 < count; k0 += kLanes) {
    const std::size_t lanes = std::min(kLanes, count - k0);
    double c[kLanes], s1[kLanes] = {}, s2[kLanes] = {};
    std::size_t at[kLanes];
    for (std::size_t i = 0; i < kLanes; ++i) {
      c[i] = i < lanes ? coef[k0 + i] : 0.0;
      at[i] = i < lanes ? start[k0 + i] : 0;
    }
    for (std::size_t t = 0; t < len; ++t) {
      for (std::size_t i = 0; i < kLanes; ++i) {
        const double s0 = ring[(at[i] + t) & mask] + c[i] * s1[i] - s2[i];
        s2[i] = s1[i];
        s1[i] = s0;
      }
    }
    for (std::size_t i = 0; i < lanes; ++i)
      energy[k0 + i] = s1[i] * s1[i] + s2[i] * s2[i] - c[i] * s1[i] * s2[i];
  }
}

}  // namespace

struct Receiver::Impl {
  // ---- configuration -------------------------------------------------------------------------
  Profile profile;
  ReceiverOptions options;
  double input_rate_hz;
  double internal_rate_hz;
  std::size_t n;  // samples per symbol, internal rate
  std::size_t preamble_count;
  // letters mode
  PhonemeSet set;
  std::size_t fragments = 0;
  std::size_t candidates = 0;  // tones compared per symbol: M (coded) or the grid (letters)

  // ---- input ---------------------------------------------------------------------------------
  std::unique_ptr<audio::Resampler> resampler;
  std::size_t resampler_bytes = 0;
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
  std::vector<std::uint8_t> reencoded_bits;
  std::vector<std::uint16_t> reencoded;
  Frame frame;
  ReceiverCounters counters;

  Impl(const Profile& p, double rate, const ReceiverOptions& o)
      : profile(p),
        options(o),
        input_rate_hz(rate),
        internal_rate_hz(p.internal_rate_hz),
        n(p.symbol_samples),
        preamble_count(p.preamble.size()) {
    profile.validate();
    if (!(rate > 0)) throw std::invalid_argument("input sample rate must be > 0");
    if (rate < profile.min_sample_rate_hz())
      throw std::invalid_argument("profile '" + profile.name + "' (band up to " +
                                  std::to_string(static_cast<int>(profile.band_high_hz())) +
                                  " Hz) needs an input rate of at least " +
                                  std::to_string(static_cast<int>(profile.min_sample_rate_hz())) +
                                  " Hz, got " + std::to_string(rate));
    if (options.decode_slots < 1 || options.decode_slots > 8)
      throw std::invalid_argument("decode_slots must be in [1, 8]");
    std::size_t max_len = profile.max_payload_bytes;
    if (profile.mode == Mode::letters) {
      set = phoneme_set(profile);
      fragments = detail::letter_fragments(set);
      candidates = profile.tone_count;
    } else {
      candidates = profile.tones_per_symbol;
    }
    const FrameShape longest = frame_shape(profile, max_len);
    max_symbols = longest.total();

    if (std::abs(rate - internal_rate_hz) > 1e-9) {
      // 16-bit precision is ample for tones 20 dB and more above the noise; where the band sits
      // well inside the passband the low recipe's shorter filters keep the state small (see
      // docs/PHONEMES.md, memory).
      const bool roomy =
          profile.band_high_hz() * (1 + kMaxDrift) < 0.40 * std::min(rate, internal_rate_hz);
      resampler = std::make_unique<audio::Resampler>(
          rate, internal_rate_hz,
          roomy ? audio::ResampleQuality::low : audio::ResampleQuality::medium);
      chunk_in.resize(kInputChunk);
      // Twice one chunk's share: what does not fit waits in the resampler's own FIFO and comes
      // out with the next chunk.
      chunk_out.resize(2 * static_cast<std::size_t>(std::ceil(static_cast<double>(kInputChunk) *
                                                              internal_rate_hz / rate)) +
                       64);
      resampler_bytes = roomy ? 80 * 1024 : 104 * 1024;
    } else {
      chunk_in.resize(kInputChunk);
    }

    // History: the preamble, the detector's latency and a few symbols, with drift room.
    const double need =
        (static_cast<double>(preamble_count) + 6.0) * static_cast<double>(n) * 1.05 +
        4.0 * static_cast<double>(n);
    // A power of two, so that windows can be read in place with a mask (goertzel_lanes).
    std::size_t size = 256;
    while (static_cast<double>(size) < need) size <<= 1;
    ring.assign(size, 0.0f);
    ring_mask = size - 1;
    window_scratch.resize(n + n / 2 + 8);

    hop = n / 2;
    // At least twice the window, rounded up to a power of two (FFTW's fastest codelets).
    nfft = 1;
    while (nfft < 2 * n) nfft <<= 1;
    fft_in = fftwf_alloc_real(nfft);
    fft_out = fftwf_alloc_complex(nfft / 2 + 1);
    plan = fftwf_plan_dft_r2c_1d(static_cast<int>(nfft), fft_in, fft_out, FFTW_ESTIMATE);
    std::fill(fft_in, fft_in + nfft, 0.0f);
    hann.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      hann[i] = static_cast<float>(
          0.5 - 0.5 * std::cos(2 * std::numbers::pi * (static_cast<double>(i) + 0.5) /
                               static_cast<double>(n)));
    bin_hz = internal_rate_hz / static_cast<double>(nfft);
    neighbour_near =
        static_cast<std::size_t>(std::lround(1.5 * profile.tone_spacing_hz() / bin_hz));
    neighbour_far =
        std::max(neighbour_near + 1,
                 static_cast<std::size_t>(std::lround(3.0 * profile.tone_spacing_hz() / bin_hz)));
    const double lo = profile.band_low_hz() * (1 - kMaxDrift - 0.005);
    const double hi = profile.band_high_hz() * (1 + kMaxDrift + 0.005);
    bin_lo = static_cast<std::size_t>(std::max(1.0, std::floor(lo / bin_hz) - 2));
    const auto bin_hi = std::min(nfft / 2, static_cast<std::size_t>(std::ceil(hi / bin_hz) + 2));
    bins = bin_hi - bin_lo + 1;
    const double frames_needed = static_cast<double>(preamble_count) * static_cast<double>(n) *
                                     1.03 / static_cast<double>(hop) +
                                 6;
    spectra_frames = 1;
    while (static_cast<double>(spectra_frames) < frames_needed) spectra_frames <<= 1;
    spectra.assign(spectra_frames * bins, 0.0f);
    median_scratch.resize(bins);
    raw_row.resize(bins);
    prefix.resize(bins + 1);
    // Drift hypotheses: the highest tone moves by at most a quarter of a tone spacing between
    // neighbours.
    const double step =
        0.5 * 0.25 * profile.tone_spacing_hz() / profile.tone_hz(profile.tone_count - 1) * 2;
    const int half = static_cast<int>(std::ceil(kMaxDrift / step));
    for (int k = -half; k <= half; ++k) drift_grid.push_back(k * step);
    drift_scores.assign(drift_grid.size(), 0.0);
    // The detector's cells for every drift hypothesis: frame offset back from the newest frame,
    // bin and interpolation fraction of each preamble symbol.
    const double frames_per_symbol = static_cast<double>(n) / static_cast<double>(hop);
    frames_per_symbol_int = static_cast<std::int64_t>(std::llround(frames_per_symbol));
    cells.resize(drift_grid.size() * preamble_count);
    for (std::size_t i = 0; i < drift_grid.size(); ++i) {
      for (std::size_t s = 0; s < preamble_count; ++s) {
        Cell& c = cells[i * preamble_count + s];
        const double d = drift_grid[i];
        c.frames_back = static_cast<std::int64_t>(std::llround(
            static_cast<double>(preamble_count - 1 - s) * frames_per_symbol / (1 + d)));
        const double bin =
            profile.tone_hz(profile.preamble[s]) * (1 + d) / bin_hz - static_cast<double>(bin_lo);
        c.bin = static_cast<std::size_t>(std::max(0.0, std::floor(bin)));
        c.frac = static_cast<float>(bin - std::floor(bin));
        c.valid = bin >= 0 && c.bin + 1 < bins;
      }
    }

    slots.resize(options.decode_slots);
    for (auto& s : slots) {
      s.amplitude.assign(max_symbols * kOffsets * candidates, 0);
      s.amplitude_scale.assign(max_symbols, 0.0f);
      s.energy.assign(max_symbols * candidates, 0.0f);
      s.noise.assign(max_symbols, 0.0f);
      s.probe.assign((preamble_count + header_symbols()) * 2 * candidates, 0.0f);
    }
    probe_drift = 0.25 * profile.tone_spacing_hz() / profile.tone_hz(profile.tone_count * 3 / 4);
    tone_gain.assign(profile.tone_count, 0.0f);
    noise_scratch.assign(max_symbols, 0.0f);
    peak_curve.assign(max_symbols * kOffsets, 0.0f);
    amplitude_scratch.assign(kOffsets * candidates, 0.0f);
    bank_coef.assign(candidates, 0.0);
    bank_energy.assign(candidates, 0.0);
    lambda.resize(candidates);
    tail_scratch.resize(candidates);
    noise_of.resize(candidates);
    energy_of.resize(candidates);
    if (profile.mode == Mode::coded) {
      const std::size_t h = profile.subbands();
      hop_period = h / std::gcd(h, profile.hop_step % h == 0 ? h : profile.hop_step % h);
      posterior_symbols = 2 * hop_period + 1;
      posterior.assign(posterior_symbols * candidates, 0.0);
    }
    hard.resize(max_symbols);
    if (profile.mode == Mode::coded) {
      const std::size_t max_info = std::max<std::size_t>(
          detail::kHeaderBytes, max_len + detail::kCrcBytes + profile.rs_parity_bytes);
      viterbi = std::make_unique<detail::ViterbiDecoder>(profile.inner_code, max_info);
      rs = std::make_unique<detail::ReedSolomon>(profile.rs_parity_bytes);
      const std::size_t max_bits = detail::coded_bits(profile.inner_code, max_info) + 8;
      soft.resize(max_bits + 8);
      soft_deinterleaved.resize(max_bits + 8);
      bits_out.resize(max_info + 1);
      decoded.resize(max_info + 1);
      sent_tones.assign(max_symbols, 0);
      gain_sum.assign(profile.tone_count, 0.0);
      gain_count.assign(profile.tone_count, 0u);
      reencoded_bits.reserve(max_bits + 8);
      reencoded.reserve(max_symbols + 8);
    }
  }

  ~Impl() {
    if (plan) fftwf_destroy_plan(plan);
    if (fft_in) fftwf_free(fft_in);
    if (fft_out) fftwf_free(fft_out);
  }

  // Copies internal samples [start, start + len) from the ring; false if not (or no longer) there.
  [[nodiscard]] bool available(std::int64_t start, std::size_t len) const noexcept {
    return start >= 0 && start + static_cast<std::int64_t>(len) <= written &&
           start >= written - static_cast<std::int64_t>(ring.size());
  }
  bool fetch(std::int64_t start, std::size_t len, float* out) const noexcept {
    if (!available(start, len)) return false;
    const std::size_t size = ring.size();
    const std::size_t first = static_cast<std::size_t>(start) % size;
    const std::size_t head = std::min(len, size - first);
    std::copy_n(ring.data() + first, head, out);
    std::copy_n(ring.data(), len - head, out + head);
    return true;
  }

  [[nodiscard]] double goertzel_coefficient(double frequency_hz) const noexcept {
    return 2.0 * std::cos(2 * std::numbers::pi * frequency_hz / internal_rate_hz);
  }

  // ---------------------------------------------------------------------------------------------
  void push_internal(const float* x, std::size_t count, FrameSink& sink) noexcept {
    for (std::size_t i = 0; i < count; ++i) {
      ring[ring_write] = x[i];
      ring_write = (ring_write + 1) & ring_mask;
      ++written;
      // STFT frame f covers [f * hop, f * hop + n).
      if (written >= frames_done * static_cast<std::int64_t>(hop) + static_cast<std::int64_t>(n)) {
        detect_frame();
        ++frames_done;
      }
      if ((written & 31) == 0) advance_slots(sink);
    }
    advance_slots(sink);
  }

  void detect_frame() noexcept {
    const std::int64_t start = frames_done * static_cast<std::int64_t>(hop);
    fetch(start, n, fft_in);
    for (std::size_t i = 0; i < n; ++i) fft_in[i] *= hann[i];
    fftwf_execute(plan);
    float* row = &spectra[(static_cast<std::size_t>(frames_done) & (spectra_frames - 1)) * bins];
    float peak = 0;
    for (std::size_t b = 0; b < bins; ++b) {
      const auto& c = fft_out[bin_lo + b];
      raw_row[b] = c[0] * c[0] + c[1] * c[1];
      peak = std::max(peak, raw_row[b]);
    }
    // Noise floor: the band's median power, but no lower than 30 dB under the frame's peak (a
    // clean signal has no noise to speak of). The median of every other bin: as good a floor
    // (neighbouring bins of the zero-padded FFT are correlated anyway) at half the cost.
    const std::size_t sampled = (bins + 1) / 2;
    for (std::size_t b = 0; b < sampled; ++b) median_scratch[b] = raw_row[2 * b];
    std::nth_element(median_scratch.begin(),
                     median_scratch.begin() + static_cast<std::ptrdiff_t>(sampled / 2),
                     median_scratch.begin() + static_cast<std::ptrdiff_t>(sampled));
    const float median = std::max(median_scratch[sampled / 2], peak * 1e-3f);
    if (median <= 0) return;
    // Each bin against the larger of the frame's floor and its own neighbourhood (1.5 to 3 tone
    // spacings away on both sides): a cell counts only where a tone stands
    // out locally, so a loud interferer elsewhere in the band, babble or a ringing neighbour
    // tone does not swamp or fake the preamble.
    // prefix[k] = sum of raw_row[0..k): a neighbourhood sum in four operations.
    prefix[0] = 0;
    for (std::size_t b = 0; b < bins; ++b) prefix[b + 1] = prefix[b] + raw_row[b];
    const std::size_t near = neighbour_near, far = neighbour_far;
    const auto edge = [&](std::size_t b) {
      const std::size_t l0 = b >= far ? b - far : 0,
                        l1 = b + 1 >= near ? b + 1 - near : 0;  // [b-far, b-near]
      const std::size_t r0 = std::min(bins, b + near),
                        r1 = std::min(bins, b + far + 1);  // [b+near, b+far]
      const auto used = static_cast<double>((l1 - l0) + (r1 - r0));
      const double local = (prefix[l1] - prefix[l0]) + (prefix[r1] - prefix[r0]);
      const double reference = std::max(static_cast<double>(median), used > 0 ? local / used : 0.0);
      row[b] = static_cast<float>(raw_row[b] / reference);
    };
    // Inside the band both sides are whole: the same span everywhere, a loop that vectorises.
    const std::size_t inner_lo = std::min(bins, far),
                      inner_hi = bins > far + 1 ? bins - far - 1 : 0;
    for (std::size_t b = 0; b < inner_lo; ++b) edge(b);
    const double inv_used = 1.0 / static_cast<double>(2 * (far - near + 1));
    const double* p = prefix.data();
    for (std::size_t b = inner_lo; b < inner_hi; ++b) {
      const double local = (p[b + 1 - near] - p[b - far]) + (p[b + far + 1] - p[b + near]);
      const float reference = std::max(median, static_cast<float>(local * inv_used));
      row[b] = raw_row[b] / reference;
    }
    for (std::size_t b = std::max(inner_lo, inner_hi); b < bins; ++b) edge(b);

    const std::int64_t oldest =
        std::max<std::int64_t>(0, frames_done - static_cast<std::int64_t>(spectra_frames) + 1);

    double best = 0;
    std::size_t best_index = 0;
    for (std::size_t i = 0; i < drift_grid.size(); ++i) {
      double score = 0;
      for (std::size_t s = 0; s < preamble_count; ++s) {
        const Cell& cell_at = cells[i * preamble_count + s];
        const std::int64_t f = frames_done - cell_at.frames_back;
        if (f < oldest) {
          score = -1e9;
          break;
        }
        if (!cell_at.valid) continue;
        const float* r = &spectra[(static_cast<std::size_t>(f) & (spectra_frames - 1)) * bins];
        // Interpolated between bins, so the score peaks at the right drift.
        const std::size_t b0 = cell_at.bin;
        const float frac = cell_at.frac;
        const float cell = r[b0] * (1 - frac) + r[b0 + 1] * frac;
        // Half of the same tone one symbol earlier is taken off: before its symbol a preamble
        // tone is not there yet, while a late alignment (a tone ringing on in a room with no
        // direct path) finds it there.
        const std::int64_t before = f - frames_per_symbol_int;
        float earlier = 0;
        if (before >= oldest) {
          const float* q =
              &spectra[(static_cast<std::size_t>(before) & (spectra_frames - 1)) * bins];
          earlier = q[b0] * (1 - frac) + q[b0 + 1] * frac;
        }
        score += std::min(kCellCap, cell) - 0.5f * std::min(kCellCap, earlier);
      }
      score /= static_cast<double>(preamble_count);
      drift_scores[i] = score;
      if (score > best) {
        best = score;
        best_index = i;
      }
    }
    // With a strong signal the capped cells saturate over a range of drifts: take the middle of
    // the plateau around the best, not its first point (nor the point a loud interferer lifts).
    std::size_t lo = best_index, hi = best_index;
    while (lo > 0 && drift_scores[lo - 1] >= best - 1e-3) --lo;
    while (hi + 1 < drift_grid.size() && drift_scores[hi + 1] >= best - 1e-3) ++hi;
    const double best_drift = 0.5 * (drift_grid[lo] + drift_grid[hi]);
    if (best >= options.detection_threshold && (!candidate.active || best > candidate.score)) {
      candidate = {true, best, frames_done, best_drift};
    }
    if (candidate.active && frames_done - candidate.frame >= 3) {
      start_slot(candidate);
      candidate.active = false;
    }
  }

  // Preamble energy for a (start, drift) hypothesis, summed over its symbols. The symbols'
  // times follow `time_drift` (the detector's), the tones `drift`: over a short preamble in a
  // reverberant room, per-symbol timing wanders too much to carry the drift.
  double preamble_energy(double t0, double drift, double time_drift) noexcept {
    double e[64], coef[64];
    std::size_t start[64];
    const std::size_t count = std::min<std::size_t>(preamble_count, 64);
    for (std::size_t s = 0; s < count; ++s) {
      const auto first = static_cast<std::int64_t>(
          std::llround(t0 + static_cast<double>(s * n) / (1 + time_drift)));
      if (!available(first, n)) return -1;
      start[s] = static_cast<std::size_t>(first);
      coef[s] = goertzel_coefficient(profile.tone_hz(profile.preamble[s]) * (1 + drift));
    }
    goertzel_lanes(ring.data(), ring_mask, start, coef, count, n, e);
    // Logarithms, each capped at 8 times the median symbol: one symbol hit by a loud interferer
    // must not pull the whole preamble toward it.
    double sorted[64];
    std::copy(e, e + count, sorted);
    std::nth_element(sorted, sorted + count / 2, sorted + count);
    const double cap = 8 * sorted[count / 2] + 1e-20;
    double sum = 0;
    for (std::size_t s = 0; s < count; ++s) sum += std::log(std::min(e[s], cap) + 1e-20);
    return sum;
  }

  void start_slot(const Candidate& c) noexcept {
    ++counters.detections;
    TRACE("detect frame %lld score %.2f drift %.4f\n", static_cast<long long>(c.frame), c.score,
          c.drift);
    const double nn = static_cast<double>(n);
    const double t_last = static_cast<double>(c.frame) * static_cast<double>(hop);
    const double t0_coarse = t_last - static_cast<double>(preamble_count - 1) * nn / (1 + c.drift);
    // Ignore a detection inside a frame already in reception (its own preamble seen again, or
    // data that happens to look like a preamble): one band carries one frame at a time.
    // A detection before the header is known may be a false one next to the real preamble: it
    // gets a slot of its own and the header check decides.
    for (const auto& s : slots) {
      if (!s.active) continue;
      if (std::abs(t0_coarse - s.t0) < 2 * nn) return;
      const double end = s.t0 + static_cast<double>(s.total) * nn / (1 + s.drift) + nn;
      if (s.header_done && t0_coarse > s.t0 && t0_coarse < end) return;
      // Inside a frame's header, past its preamble: its own data looking like a preamble. (A
      // real preamble there, after a false detection, waits for the false header to fail.)
      const double preamble_span = static_cast<double>(preamble_count + 2) * nn;
      if (t0_coarse > s.t0 + preamble_span && t0_coarse < end) return;
    }
    Slot* slot = nullptr;
    for (auto& s : slots)
      if (!s.active) {
        slot = &s;
        break;
      }
    if (slot == nullptr) {
      ++counters.slots_busy;
      return;
    }
    // Coarse-to-fine search of the start and the drift on the preamble itself.
    double best = -1e300, best_t = t0_coarse, best_d = c.drift;
    // Stage 0: the whole drift range at the detector's time, so that a detector misled by an
    // interferer (a sweep crossing the preamble's cells) cannot confine the search.
    for (double d : drift_grid) {
      for (int i = -2; i <= 2; ++i) {
        const double t = t0_coarse + i * nn / 8;
        const double e = preamble_energy(t, d, d);
        if (e != -1 && e > best) {
          best = e;
          best_t = t;
          best_d = d;
        }
      }
    }
    const double time_drift = best_d;
    const double step_coarse =
        profile.tone_spacing_hz() / profile.tone_hz(profile.tone_count - 1) * 0.25;
    // The detector places the start within half a hop (n/4) and the drift within half a grid
    // step; stage 1 covers that, stage 2 refines by 4.
    for (int stage = 0; stage < 2; ++stage) {
      const double t_step = stage == 0 ? nn / 12 : nn / 48;
      const double d_step = stage == 0 ? step_coarse / 4 : step_coarse / 16;
      const double t_c = best_t, d_c = best_d;
      for (int i = -4; i <= 4; ++i) {
        for (int k = -4; k <= 4; ++k) {
          const double t = t_c + i * t_step, d = d_c + k * d_step;
          const double e = preamble_energy(t, d, time_drift);
          if (e != -1 && e > best) {
            best = e;
            best_t = t;
            best_d = d;
          }
        }
      }
    }
    TRACE("fine t0 %.1f drift %.5f energy %g\n", best_t, best_d, best);
    const double quality = best > -1e300 ? preamble_quality(best_t, best_d) : 0.0;
    if (quality < kMinPreambleQuality) {
      ++counters.rejected_detections;
      return;
    }
    *slot = Slot{true,
                 best_t,
                 best_d,
                 quality,
                 0,
                 0,
                 false,
                 0,
                 {},
                 {},
                 std::move(slot->amplitude),
                 std::move(slot->amplitude_scale),
                 std::move(slot->energy),
                 std::move(slot->noise),
                 std::move(slot->probe)};
    slot->shape.preamble = preamble_count;
    slot->shape.header = header_symbols();
    slot->total = preamble_count + slot->shape.header;
  }

  // How clearly a preamble shows its tones: the median over its symbols of (energy at the
  // expected tone) / (mean energy at six other grid tones). A detection needs
  // kMinPreambleQuality.
  double preamble_quality(double t0, double drift) noexcept {
    double ratio[64], expected[64], other[64];
    const std::size_t count = std::min<std::size_t>(preamble_count, 64);
    double strongest = 0;
    for (std::size_t s = 0; s < count; ++s) {
      const double t = t0 + static_cast<double>(s * n) / (1 + drift);
      const std::size_t tone = profile.preamble[s];
      static constexpr std::size_t kSteps[] = {0, 3, 7, 12, 19, 26, 33};
      double coef[std::size(kSteps)], e7[std::size(kSteps)];
      for (std::size_t k = 0; k < std::size(kSteps); ++k)
        coef[k] = goertzel_coefficient(profile.tone_hz((tone + kSteps[k]) % profile.tone_count) *
                                       (1 + drift));
      if (!fetch(static_cast<std::int64_t>(std::llround(t)), n, window_scratch.data())) return 0;
      goertzel_bank(window_scratch.data(), n, coef, std::size(kSteps), e7);
      const double e = e7[0];
      double others = 0;
      for (std::size_t k = 1; k < std::size(kSteps); ++k) others += e7[k];
      expected[s] = e;
      other[s] = others / 6;
      strongest = std::max({strongest, e, other[s]});
    }
    // Against the mean of the other tones, but never less than 30 dB under the strongest
    // energy seen: in a clean signal a misaligned window still leaks a little everywhere.
    for (std::size_t s = 0; s < count; ++s)
      ratio[s] = expected[s] / std::max(other[s], std::max(1e-3 * strongest, 1e-30));
    std::nth_element(ratio, ratio + count / 2, ratio + count);
    return ratio[count / 2];
  }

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

  void advance_slots(FrameSink& sink) noexcept {
    for (auto& s : slots) {
      while (s.active && s.symbols_done < s.total) {
        const std::size_t j = s.symbols_done;
        const double t = symbol_start(s, j);
        const double reach = static_cast<double>(n) / 4;
        if (t + reach + static_cast<double>(n) + 2 > static_cast<double>(written)) break;
        if (t - reach - 2 < static_cast<double>(written - static_cast<std::int64_t>(ring.size()))) {
          ++counters.overruns;
          s.active = false;
          break;
        }
        measure_symbol(s, j, t);
        ++s.symbols_done;
        if (s.symbols_done == s.total) {
          if (!s.header_done)
            finish_header(s);
          else
            finish_frame(s, sink);
        }
      }
    }
  }

  void measure_symbol(Slot& s, std::size_t j, double t) noexcept {
    const std::size_t count = candidate_count(j);
    float* a = amplitude_scratch.data();
    double* coef = bank_coef.data();
    for (std::size_t c = 0; c < count; ++c)
      coef[c] = goertzel_coefficient(profile.tone_hz(candidate_tone(s, j, c)) * (1 + s.drift));
    float largest = 0;
    for (int o = 0; o < kOffsets; ++o) {
      const double start = t + (o - 2) * static_cast<double>(n) / 8;
      const auto first = static_cast<std::int64_t>(std::llround(start));
      fetch(first, n, window_scratch.data());
      goertzel_bank(window_scratch.data(), n, coef, count, bank_energy.data());
      for (std::size_t c = 0; c < count; ++c) {
        const auto amp = static_cast<float>(std::sqrt(std::max(0.0, bank_energy[c])));
        a[static_cast<std::size_t>(o) * candidates + c] = amp;
        largest = std::max(largest, amp);
      }
    }
    if (j < preamble_count + header_symbols()) {
      // Frequency probes at the nominal timing (offset 0), for refine_drift().
      const auto first = static_cast<std::int64_t>(std::llround(t));
      fetch(first, n, window_scratch.data());
      for (int side = 0; side < 2; ++side) {
        const double d = (1 + s.drift) * (1 + (side == 0 ? -probe_drift : probe_drift));
        for (std::size_t c = 0; c < count; ++c)
          coef[c] = goertzel_coefficient(profile.tone_hz(candidate_tone(s, j, c)) * d);
        goertzel_bank(window_scratch.data(), n, coef, count, bank_energy.data());
        for (std::size_t c = 0; c < count; ++c)
          s.probe[(j * 2 + static_cast<std::size_t>(side)) * candidates + c] =
              static_cast<float>(bank_energy[c]);
      }
    }
    // 16 bits relative to the symbol's largest amplitude: 1e-5 resolution, half the memory.
    const float scale = largest > 0 ? largest / 65535.0f : 0.0f;
    s.amplitude_scale[j] = scale;
    std::uint16_t* q = &s.amplitude[j * kOffsets * candidates];
    for (std::size_t k = 0; k < static_cast<std::size_t>(kOffsets) * candidates; ++k)
      q[k] =
          scale > 0 ? static_cast<std::uint16_t>(std::lround(std::min(65535.0f, a[k] / scale))) : 0;
  }
  [[nodiscard]] float stored_amplitude(const Slot& s, std::size_t j, int o,
                                       std::size_t c) const noexcept {
    return s.amplitude_scale[j] *
           s.amplitude[(j * kOffsets + static_cast<std::size_t>(o)) * candidates + c];
  }

  // Interpolated amplitude of candidate c of symbol j at timing offset delta (samples).
  [[nodiscard]] double amplitude_at(const Slot& s, std::size_t j, std::size_t c,
                                    double delta) const noexcept {
    const double step = static_cast<double>(n) / 8;
    double u = delta / step + 2;
    u = std::clamp(u, 0.0, static_cast<double>(kOffsets - 1));
    const auto k = std::min(static_cast<int>(u), kOffsets - 2);
    const double frac = u - k;
    return stored_amplitude(s, j, k, c) * (1 - frac) + stored_amplitude(s, j, k + 1, c) * frac;
  }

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

  // Fits timing offset(j) = a + b * j over symbols [first, count) by maximising the summed
  // strongest-tone energy, then fills s.energy and s.noise at the fitted timing.
  TimingFit fit_timing(Slot& s, std::size_t first, std::size_t count) noexcept {
    const double nn = static_cast<double>(n);
    const double range = nn / 4;
    // The strongest candidate's amplitude at each offset: the fit's objective per symbol.
    for (std::size_t j = first; j < count; ++j) {
      for (int o = 0; o < kOffsets; ++o) {
        float m = 0;
        for (std::size_t c = 0; c < candidate_count(j); ++c)
          m = std::max(m, stored_amplitude(s, j, o, c));
        peak_curve[j * kOffsets + static_cast<std::size_t>(o)] = m;
      }
    }
    double best = -1, best_a = 0, best_b = 0;
    const double jmax = static_cast<double>(std::max<std::size_t>(count, 2) - 1);
    for (int stage = 0; stage < 2; ++stage) {
      const double a_step = stage == 0 ? range / 8 : range / 64;
      const double b_step = stage == 0 ? range / 8 / jmax : range / 64 / jmax;
      const double a_c = best_a, b_c = best_b;
      for (int ia = -8; ia <= 8; ++ia) {
        for (int ib = -8; ib <= 8; ++ib) {
          const double a = a_c + ia * a_step, b = b_c + ib * b_step;
          double sum = 0;
          for (std::size_t j = first; j < count; ++j) {
            const double m = peak_amplitude_at(j, a + b * static_cast<double>(j));
            sum += m * m;
          }
          if (sum > best) {
            best = sum;
            best_a = a;
            best_b = b;
          }
        }
      }
    }
    for (std::size_t j = first; j < count; ++j) {
      const double delta = best_a + best_b * static_cast<double>(j);
      double total = 0, peak = 0;
      const std::size_t cc = candidate_count(j);
      for (std::size_t c = 0; c < cc; ++c) {
        const double amp = amplitude_at(s, j, c, delta);
        const double e = amp * amp;
        s.energy[j * candidates + c] = static_cast<float>(e);
        total += e;
        peak = std::max(peak, e);
      }
      s.noise[j] = cc > 1 ? static_cast<float>((total - peak) / static_cast<double>(cc - 1)) : 0.0f;
    }
    return {best_a, best_b};
  }

  // Drift from frequency: the summed energy of each preamble and header symbol's strongest
  // tone at -probe, 0, +probe relative frequency shift, with a parabola through the three.
  // Long symbols make this far sharper than the timing slope. Returns the correction.
  double refine_drift(const Slot& s, std::size_t count) const noexcept {
    double minus = 0, centre = 0, plus = 0;
    for (std::size_t j = 0; j < count; ++j) {
      std::size_t best = 0;
      for (std::size_t c = 1; c < candidate_count(j); ++c)
        if (s.energy[j * candidates + c] > s.energy[j * candidates + best]) best = c;
      // Each symbol weighs the same (normalised by its centre energy), so that a symbol hit by
      // an interferer cannot pull the estimate.
      const double a = stored_amplitude(s, j, 2, best);
      const double e0 = a * a;
      if (!(e0 > 0)) continue;
      centre += 1;
      minus += std::min(4.0, s.probe[(j * 2) * candidates + best] / e0);
      plus += std::min(4.0, s.probe[(j * 2 + 1) * candidates + best] / e0);
    }
    const double curvature = minus - 2 * centre + plus;
    if (!(curvature < 0)) return 0;
    const double shift = 0.5 * (minus - plus) / curvature;  // in units of probe_drift
    return std::clamp(shift, -1.0, 1.0) * probe_drift;
  }

  // Moves the slot's timing model onto a fit over symbols [first, count) and a new drift: the
  // fitted time of the middle symbol is kept, the symbol period follows the drift. The fit's
  // slope is not taken as drift: in a reverberant room each symbol's energy peak wanders, and
  // frequency (refine_drift) measures the drift far better.
  void anchor_timing(Slot& s, const TimingFit& fit, std::size_t first, std::size_t count,
                     double new_drift) const noexcept {
    const std::size_t mid = (first + count - 1) / 2;
    const auto mid_samples =
        static_cast<double>(detail::symbol_start_samples(profile, s.shape, fragments, mid));
    const double t_mid =
        s.t0 + mid_samples / (1 + s.drift) + fit.offset + fit.slope * static_cast<double>(mid);
    s.drift = new_drift;
    s.t0 = t_mid - mid_samples / (1 + new_drift);
  }

  // Per-tone signal energy from the preamble, interpolated over the grid (linear in frequency
  // between preamble tones), and the frame's noise floor (median of per-symbol estimates).
  double calibrate(const Slot& s, std::size_t count) noexcept {
    double floor = 0;
    {
      // median of the data symbols' noise estimates
      std::size_t m = 0;
      for (std::size_t j = preamble_count; j < count; ++j) noise_scratch[m++] = s.noise[j];
      if (m > 0) {
        std::nth_element(noise_scratch.begin(),
                         noise_scratch.begin() + static_cast<std::ptrdiff_t>(m / 2),
                         noise_scratch.begin() + static_cast<std::ptrdiff_t>(m));
        floor = noise_scratch[m / 2];
      }
    }
    floor = std::max(floor, 1e-30);
    for (std::size_t k = 0; k < profile.tone_count; ++k) {
      // nearest preamble tones below and above k
      double below_f = -1, below_g = 0, above_f = -1, above_g = 0;
      for (std::size_t p = 0; p < preamble_count; ++p) {
        const auto tone = static_cast<double>(profile.preamble[p]);
        const double g = std::max(0.0, static_cast<double>(s.energy[p * candidates]) - floor);
        if (tone <= static_cast<double>(k) && (below_f < 0 || tone > below_f)) {
          below_f = tone;
          below_g = g;
        }
        if (tone >= static_cast<double>(k) && (above_f < 0 || tone < above_f)) {
          above_f = tone;
          above_g = g;
        }
      }
      double g;
      if (below_f < 0)
        g = above_g;
      else if (above_f < 0 || above_f == below_f)
        g = below_g;
      else
        g = below_g +
            (above_g - below_g) * (static_cast<double>(k) - below_f) / (above_f - below_f);
      tone_gain[k] = static_cast<float>(std::max(g, 0.05 * floor));
    }
    // The preamble gives few, noisy samples of the response; the data symbols give many of the
    // average signal energy. Per-tone gain = average energy x the preamble's shape, shrunk
    // toward flat (square root) and bounded, so that noise in a few preamble symbols does not
    // mislead the likelihoods.
    double es = 0;
    std::size_t used = 0;
    for (std::size_t j = preamble_count; j < count; ++j) {
      double peak = 0;
      for (std::size_t c = 0; c < candidates; ++c)
        peak = std::max(peak, static_cast<double>(s.energy[j * candidates + c]));
      es += peak;
      ++used;
    }
    if (used > 0) {
      es = std::max(es / static_cast<double>(used) - floor, 0.05 * floor);
      double mean_gain = 0;
      for (std::size_t k = 0; k < profile.tone_count; ++k) mean_gain += tone_gain[k];
      mean_gain /= static_cast<double>(profile.tone_count);
      for (std::size_t k = 0; k < profile.tone_count; ++k) {
        const double shape = std::clamp(tone_gain[k] / std::max(mean_gain, 1e-30), 0.25, 4.0);
        tone_gain[k] = static_cast<float>(es * std::sqrt(shape));
      }
    }
    return floor;
  }

  // ---- reverberant tails (coded mode) ---------------------------------------------------------
  // In a room with RT60 1 s a tone decays only ~5.5 dB over the default hop's cycle of eight
  // symbols (92 ms), while a new tone builds up over several symbols: without a direct path
  // the tail of the tone sent one cycle earlier on the same sub-band is the commonest wrong
  // winner (about half of the symbol errors). Its energy is the room's late field, about the
  // same for every tone and unrelated to what that tone's own symbol measured, so it enters the
  // likelihoods as extra noise of mean tail_power[0] (one cycle back) and tail_power[1] (two
  // cycles back) on the candidate that was sent then: known tones (preamble, a checked header,
  // a previous pass's re-encoded decisions) or the earlier symbol's posterior.

  // The tone (within its sub-band) decided for symbol v, or -1 if none is known.
  [[nodiscard]] int decided_tone(const Slot& s, std::size_t v) const noexcept {
    if (v < known_until) return sent_tones[v];
    std::size_t best = 0;
    for (std::size_t c = 1; c < candidates; ++c)
      if (s.energy[v * candidates + c] > s.energy[v * candidates + best]) best = c;
    return static_cast<int>(best);
  }

  // Mean tail energies one and two hop cycles back over symbols [first, count), from the
  // symbols' decided tones (known ones where there are, the strongest tone elsewhere): the
  // energy at the tone decided one cycle earlier over the symbol's other candidates.
  void estimate_tails(const Slot& s, std::size_t first, std::size_t count) noexcept {
    tail_power = {0, 0};
    leak_ratio = 0;
    if (profile.mode != Mode::coded || hop_period == 0) return;
    double sum[2] = {0, 0};
    double used[2] = {0, 0};
    double leak_sum = 0, leak_main = 0;
    for (std::size_t j = std::max(first, preamble_count); j < count; ++j) {
      const bool back1 = j >= preamble_count + hop_period,
                 back2 = j >= preamble_count + 2 * hop_period;
      const int dj = decided_tone(s, j), d1 = back1 ? decided_tone(s, j - hop_period) : -1;
      const int d2 = back2 ? decided_tone(s, j - 2 * hop_period) : -1;
      double base = 0, others = 0;
      for (std::size_t c = 0; c < candidates; ++c) {
        const int ci = static_cast<int>(c);
        if (std::abs(ci - dj) <= 1 || ci == d1 || ci == d2) continue;
        base += s.energy[j * candidates + c];
        others += 1;
      }
      if (others < 1) continue;
      base /= others;
      const float* e = &s.energy[j * candidates];
      // Leakage onto the decided tone's neighbours that are not a tail's tone.
      for (const int c : {dj - 1, dj + 1}) {
        if (c < 0 || c >= static_cast<int>(candidates) || c == d1 || c == d2) continue;
        leak_sum += e[c] - base;
        leak_main += e[dj] - base;
      }
      if (!back1) continue;
      if (d1 != dj) {
        sum[0] += e[d1] - base;
        used[0] += 1;
      }
      if (d2 >= 0 && d2 != dj && d2 != d1) {
        sum[1] += e[d2] - base;
        used[1] += 1;
      }
    }
    if (leak_main > 0) leak_ratio = std::clamp(leak_sum / leak_main, 0.0, 0.5);
    if (used[0] < 8) return;
    tail_power[0] = std::max(0.0, sum[0] / used[0]);
    if (used[1] >= 8) tail_power[1] = std::clamp(sum[1] / used[1], 0.0, tail_power[0]);
  }

  // Predicted tail energy on each candidate of symbol j (see above) into tail[].
  void predicted_tails(std::size_t j, double* tail) const noexcept {
    std::fill(tail, tail + candidates, 0.0);
    if (!reverberant || profile.mode != Mode::coded || !(tail_power[0] > 0) || j < preamble_count)
      return;
    const std::size_t band = detail::subband_of(profile, j - preamble_count);
    const std::size_t lo = band * profile.tones_per_symbol;
    for (std::size_t k = 1; k <= 2; ++k) {
      if (j < preamble_count + k * hop_period) break;
      const std::size_t v = j - k * hop_period;
      const double w = tail_power[k - 1];
      if (v < known_until) {
        tail[sent_tones[v]] += w;
      } else {
        const double* post = &posterior[(v % posterior_symbols) * candidates];
        for (std::size_t c = 0; c < candidates; ++c) tail[c] += w * post[c];
      }
    }
    // The preamble's last symbols, whose tones are known, on this sub-band.
    const double decay = tail_power[1] > 0 ? tail_power[1] / tail_power[0] : 0.0;
    for (std::size_t p = preamble_count; p-- > 0;) {
      const std::size_t distance = j - p;
      if (distance > 2 * hop_period) break;
      const std::size_t tone = profile.preamble[p];
      if (tone < lo || tone >= lo + profile.tones_per_symbol) continue;
      // tail_power[0] is the tail one cycle back; per symbol it decays by decay^(1/period).
      const double cycles = static_cast<double>(distance) / static_cast<double>(hop_period);
      tail[tone - lo] +=
          tail_power[0] * std::min(2.0, std::pow(std::clamp(decay, 0.05, 0.9), cycles - 1));
    }
  }

  // Log-likelihoods of the candidates of symbol j: non-coherent detection with calibrated
  // per-tone signal energy g; noise: the larger of the local and the frame noise estimate,
  // with each candidate's predicted reverberant tail as noise of its own; and under "tone k
  // was sent", its neighbours k -/+ 1 carry leak_ratio g_k more (a tone that builds up within
  // the window through a room's reflections is not orthogonal to its neighbours).
  void likelihoods(const Slot& s, std::size_t j, double floor) noexcept {
    const double local = std::max(floor, static_cast<double>(s.noise[j]));
    double* tail = tail_scratch.data();
    predicted_tails(j, tail);
    double tail_mean = 0, gain_mean = 0;
    for (std::size_t c = 0; c < candidates; ++c) {
      tail_mean += tail[c];
      gain_mean += tone_gain[candidate_tone(s, j, c)];
    }
    tail_mean /= static_cast<double>(candidates);
    gain_mean /= static_cast<double>(candidates);
    // The local estimate (the mean of the weaker candidates) already holds the average tail
    // and leakage: take them out once, put each candidate's own back.
    const double leak_mean = reverberant && candidates > 1
                                 ? 2 * leak_ratio * gain_mean / static_cast<double>(candidates - 1)
                                 : 0.0;
    const double base = std::max(local - tail_mean - leak_mean, 0.25 * local);
    double* noise = noise_of.data();
    double* energy = energy_of.data();
    for (std::size_t c = 0; c < candidates; ++c) {
      const double g = tone_gain[candidate_tone(s, j, c)];
      noise[c] = base + tail[c];
      // Energy far above what this tone's signal and the noise can give is an interferer (a
      // whistle, a sweep, a voice): clipped, so that it cannot make a confident wrong decision.
      energy[c] =
          std::min(static_cast<double>(s.energy[j * candidates + c]), kEnergyClip * (g + noise[c]));
      // The gain is known only in part (known_gain_share): the rest of the tone's energy is
      // taken as Rayleigh-distributed, i.e. as noise on this candidate under "c was sent".
      // ln [p(E | c sent) / p(E | noise)], E non-central chi-square with 2 degrees of freedom.
      const double specular = known_gain_share * g;
      const double spread = noise[c] + (1 - known_gain_share) * g;
      lambda[c] = log_bessel_i0(2 * std::sqrt(specular * energy[c]) / spread) - specular / spread -
                  std::log(spread / noise[c]) - energy[c] / spread + energy[c] / noise[c];
    }
    if (!reverberant || !(leak_ratio > 0) || profile.mode != Mode::coded) return;
    for (std::size_t k = 0; k < candidates; ++k) {
      const double leak = leak_ratio * tone_gain[candidate_tone(s, j, k)];
      for (const std::size_t c : {k - 1, k + 1}) {
        if (c >= candidates) continue;  // k - 1 wrapped: no neighbour below
        // ln p0(E; N + leak) - ln p0(E; N), p0 = exponential energy of mean N
        const double with = noise[c] + leak;
        lambda[k] += std::log(noise[c] / with) + energy[c] * (1 / noise[c] - 1 / with);
      }
    }
  }

  // Soft bits of coded symbols [first, first + count) into `soft` (channel order).
  std::size_t soft_bits(const Slot& s, std::size_t first, std::size_t count,
                        double floor) noexcept {
    const unsigned b = profile.bits_per_symbol();
    std::size_t k = 0;
    for (std::size_t j = first; j < first + count; ++j) {
      likelihoods(s, j, floor);
      std::size_t argmax = 0;
      for (std::size_t c = 1; c < candidates; ++c)
        if (lambda[c] > lambda[argmax]) argmax = c;
      hard[j] = static_cast<std::uint16_t>(argmax);
      // This symbol's posterior over its candidates, for the tails it leaves on later ones.
      double* post = &posterior[(j % posterior_symbols) * candidates];
      double total = 0;
      for (std::size_t c = 0; c < candidates; ++c) {
        post[c] = std::exp(std::max(lambda[c] - lambda[argmax], -50.0));
        total += post[c];
      }
      for (std::size_t c = 0; c < candidates; ++c) post[c] /= total;
      for (unsigned bit = 0; bit < b; ++bit) {
        double one = -1e300, zero = -1e300;
        const unsigned mask = 1u << (b - 1 - bit);
        for (std::size_t c = 0; c < candidates; ++c) {
          if (detail::gray(static_cast<unsigned>(c)) & mask)
            one = log_sum_exp(one, lambda[c]);
          else
            zero = log_sum_exp(zero, lambda[c]);
        }
        const double llr = std::clamp(one - zero, -40.0, 40.0);
        soft[k++] = static_cast<std::uint8_t>(std::clamp(128.0 + llr * 12.0, 0.0, 255.0));
      }
    }
    return k;
  }

  // Deinterleaves and Viterbi-decodes `info_bytes` from the soft bits of `symbols` symbols.
  bool decode_block(const Slot& s, std::size_t first, std::size_t symbols, std::size_t info_bytes,
                    double floor) noexcept {
    const std::size_t nbits = soft_bits(s, first, symbols, floor);
    const std::size_t step = detail::interleave_step(nbits);
    for (std::size_t j = 0; j < nbits; ++j) soft_deinterleaved[j] = soft[(j * step) % nbits];
    const std::size_t used = detail::coded_bits(profile.inner_code, info_bytes);
    return viterbi->decode(std::span<const std::uint8_t>(soft_deinterleaved.data(), used),
                           info_bytes, std::span<std::uint8_t>(bits_out.data(), info_bytes));
  }

  // Moves the energies of symbols [0, count) to a relative drift correction within the probes'
  // reach, by quadratic interpolation through the energies at -probe, 0 and +probe.
  void shift_energies(Slot& s, std::size_t count, double correction) noexcept {
    const double x = std::clamp(correction / probe_drift, -1.0, 1.0);
    if (x == 0) return;
    for (std::size_t j = 0; j < count; ++j) {
      double total = 0, peak = 0;
      const std::size_t cc = candidate_count(j);
      for (std::size_t c = 0; c < cc; ++c) {
        const double a0 = stored_amplitude(s, j, 2, c);
        const double e0 = a0 * a0;
        const double em = s.probe[(j * 2) * candidates + c],
                     ep = s.probe[(j * 2 + 1) * candidates + c];
        const double e = std::max(0.0, e0 + 0.5 * x * (ep - em) + 0.5 * x * x * (ep - 2 * e0 + em));
        float& stored = s.energy[j * candidates + c];
        stored = e0 > 0 ? static_cast<float>(stored * (e / e0)) : static_cast<float>(e);
        total += stored;
        peak = std::max(peak, static_cast<double>(stored));
      }
      s.noise[j] = cc > 1 ? static_cast<float>((total - peak) / static_cast<double>(cc - 1)) : 0.0f;
    }
  }

  void finish_header(Slot& s) noexcept {
    const std::size_t count = s.total;
    const TimingFit fit = fit_timing(s, 0, count);
    // The preamble alone pins the drift to a few tenths of a percent in a hostile room; the
    // header's own symbols do better: correct their energies before deciding them.
    const double drift_fix = refine_drift(s, count);
    shift_energies(s, count, drift_fix);
    const double floor = calibrate(s, count);
    known_until = preamble_count;
    estimate_tails(s, preamble_count, count);
    bool ok = false;
    // First as if the room had no memory; if that fails, with the room modelled (as in
    // finish_frame). Each round has a second pass on gains learnt from its first pass's
    // decisions, re-encoded.
    const std::size_t header_end = preamble_count + s.shape.header;
    bool decided = false;  // bits_out holds a decoded (unchecked) header
    for (int attempt = 0; attempt < 4 && !ok; ++attempt) {
      const bool second_pass = attempt % 2 == 1;
      reverberant = attempt >= 2;
      known_gain_share = reverberant ? kReverberantKnownGainShare : 1.0;
      if (reverberant && !second_pass) {
        if (!(tail_power[0] > 0 || leak_ratio > 0)) break;
        calibrate(s, count);  // fresh gains
        known_until = preamble_count;
        estimate_tails(s, preamble_count, count);
      }
      if (profile.mode == Mode::coded) {
        if (second_pass) {
          if (!decided) continue;
          reencode(std::span<const std::uint8_t>(bits_out.data(), detail::kHeaderBytes),
                   s.shape.header, sent_tones.data() + preamble_count);
          if (!learn_tone_gains_from_sent(s, header_end)) continue;
          known_until = header_end;
          estimate_tails(s, preamble_count, count);
        }
        ok = decided = decode_block(s, preamble_count, s.shape.header, detail::kHeaderBytes, floor);
        if (ok)
          std::copy(bits_out.begin(), bits_out.begin() + detail::kHeaderBytes, s.header.begin());
      } else {
        if (second_pass || reverberant) break;
        ok = true;
        letter_digits(s, preamble_count, s.shape.header, floor, s.header.data(),
                      detail::kHeaderBytes);
      }
      const std::uint8_t check = crc8(std::span<const std::uint8_t>(s.header.data(), 4));
      ok = ok && check == s.header[4] && (s.header[0] >> 4) == kFrameVersion &&
           s.header[3] <= profile.max_payload_bytes;
    }
    reverberant = false;
    known_gain_share = 1;
    const std::size_t length = s.header[3];
    TRACE("header %02x %02x %02x %02x %02x ok=%d\n", s.header[0], s.header[1], s.header[2],
          s.header[3], s.header[4], ok);
    if (!ok) {
      ++counters.header_failures;
      s.active = false;
      return;
    }
    ++counters.headers_ok;
    // The preamble and header together pin the timing better than the preamble alone: the
    // payload's symbols are measured on the refined model.
    anchor_timing(s, fit, 0, count, (1 + s.drift) * (1 + drift_fix) - 1);
    // Two slots on one transmission (a detection on its preamble and one on an echo or a
    // neighbouring alignment): keep the better-aligned one.
    // Overlapping frames on one band are one transmission heard twice (an echo locked on as
    // well): one band carries one frame at a time.
    for (auto& other : slots) {
      if (&other == &s || !other.active || !other.header_done) continue;
      const double span =
          static_cast<double>(std::min(other.total, s.total)) * static_cast<double>(n);
      if (std::abs(other.t0 - s.t0) > span) continue;
      if (other.score >= s.score) {
        s.active = false;
        return;
      }
      other.active = false;
    }
    s.header_done = true;
    s.length = length;
    s.shape = frame_shape_for(length);
    s.total = s.shape.total();
  }

  [[nodiscard]] FrameShape frame_shape_for(std::size_t length) const noexcept {
    FrameShape shape;
    shape.preamble = preamble_count;
    shape.header = header_symbols();
    if (profile.mode == Mode::coded)
      shape.payload =
          detail::coded_symbols(profile, length + detail::kCrcBytes + profile.rs_parity_bytes);
    else
      shape.payload = length * fragments + detail::digits_for_bits(profile, 24);
    return shape;
  }

  // Hard-decides letter-mode digit symbols into bytes (big-endian bit packing).
  void letter_digits(const Slot& s, std::size_t first, std::size_t count, double floor,
                     std::uint8_t* out, std::size_t out_bytes) noexcept {
    const unsigned d = detail::letter_digit_bits(profile);
    std::fill(out, out + out_bytes, 0);
    std::size_t bit = 0;
    for (std::size_t j = first; j < first + count; ++j) {
      likelihoods(s, j, floor);
      std::size_t argmax = 0;
      for (std::size_t c = 1; c < (std::size_t{1} << d); ++c)
        if (lambda[c] > lambda[argmax]) argmax = c;
      hard[j] = static_cast<std::uint16_t>(argmax);
      for (unsigned k = 0; k < d; ++k, ++bit) {
        const unsigned v = (static_cast<unsigned>(argmax) >> (d - 1 - k)) & 1u;
        if (bit < out_bytes * 8 && v) out[bit / 8] |= static_cast<std::uint8_t>(0x80u >> (bit % 8));
      }
    }
  }

  // Up to three passes over the payload: when a pass fails its checks, its decisions,
  // re-encoded, tell which tone was sent in each symbol, so every tone's gain in this room (and
  // the tails' and leakage's strength) is measured from the frame itself (the preamble samples
  // only a few tones); the next pass uses them. True when RS and the CRC-24 pass.
  bool decode_payload(const Slot& s, std::size_t payload_first, std::size_t block, double floor,
                      Frame& f) noexcept {
    known_until = payload_first;
    estimate_tails(s, preamble_count, s.total);
    for (int pass = 0; pass < 3; ++pass) {
      if (pass > 0) {
        if (!learn_tone_gains(s, payload_first, block)) return false;
        known_until = s.total;
        estimate_tails(s, preamble_count, s.total);
      }
      if (!decode_block(s, payload_first, s.shape.payload, block, floor)) return false;
      std::copy(bits_out.begin(), bits_out.begin() + static_cast<std::ptrdiff_t>(block),
                decoded.begin());
      const int fixed = rs->decode(std::span<std::uint8_t>(bits_out.data(), block));
      f.length = s.length;
      for (std::size_t i = 0; i < s.length; ++i) f.payload[i] = static_cast<char>(bits_out[i]);
      if (fixed < 0) continue;
      f.rs_corrected_bytes = static_cast<std::uint32_t>(fixed);
      // CRC-24 over the header's first four bytes and the payload.
      std::uint8_t checked[4 + Frame::kMaxPayload];
      std::copy(s.header.begin(), s.header.begin() + 4, checked);
      std::copy(bits_out.begin(), bits_out.begin() + static_cast<std::ptrdiff_t>(s.length),
                checked + 4);
      const std::uint32_t crc = crc24(std::span<const std::uint8_t>(checked, 4 + s.length));
      const std::uint32_t sent = (std::uint32_t{bits_out[s.length]} << 16) |
                                 (std::uint32_t{bits_out[s.length + 1]} << 8) |
                                 bits_out[s.length + 2];
      if (crc == sent) return true;
    }
    return false;
  }

  void finish_frame(Slot& s, FrameSink& sink) noexcept {
    s.active = false;
    const std::size_t count = s.total;
    const std::size_t payload_start = preamble_count + s.shape.header;
    const TimingFit fit = fit_timing(s, payload_start, count);
    double floor = calibrate(s, count);
    anchor_timing(s, fit, payload_start, count, s.drift);
    Frame& f = frame;
    f = Frame{};
    f.header_ok = true;
    f.version = static_cast<std::uint8_t>(s.header[0] >> 4);
    f.flags = static_cast<std::uint8_t>(s.header[0] & 0x0f);
    f.from = s.header[1];
    f.to = s.header[2];
    f.profile = &profile;
    f.drift = static_cast<float>(s.drift);
    const std::size_t payload_first = preamble_count + s.shape.header;
    bool ok = false;
    if (profile.mode == Mode::coded) {
      const std::size_t block = s.length + detail::kCrcBytes + profile.rs_parity_bytes;
      // The checked header's tones are known: they place the first payload symbols' tails.
      reencode(std::span<const std::uint8_t>(s.header.data(), detail::kHeaderBytes), s.shape.header,
               sent_tones.data() + preamble_count);
      // First as if the room had no memory; if that fails, again from fresh gains with the
      // reverberant tails modelled (in rooms where tails are weak against the signal, modelling
      // them costs more than it gains, so it is the second round, not the only one).
      ok = decode_payload(s, payload_first, block, floor, f);
      if (!ok && (tail_power[0] > 0 || leak_ratio > 0)) {
        reverberant = true;
        known_gain_share = kReverberantKnownGainShare;
        floor = calibrate(s, count);
        ok = decode_payload(s, payload_first, block, floor, f);
        reverberant = false;
        known_gain_share = 1;
      }
      if (ok) f.corrected_symbols = count_corrected(s, payload_first);
    } else {
      ok = decode_letters(s, payload_first, floor, f);
    }
    f.ok = ok;
    fill_stats(s, f, floor);
    if (ok)
      ++counters.frames_ok;
    else
      ++counters.frames_damaged;
    if (ok || options.report_damaged) sink.on_frame(f);
  }

  // Re-encodes `bytes` into the tones (within their sub-band) of `symbols` coded symbols.
  void reencode(std::span<const std::uint8_t> bytes, std::size_t symbols,
                std::uint16_t* tones) noexcept {
    reencoded_bits.clear();
    detail::conv_encode(profile.inner_code, bytes, reencoded_bits);
    const unsigned b = profile.bits_per_symbol();
    const std::size_t nbits = symbols * b;
    reencoded_bits.resize(nbits, 0);
    const std::size_t step = detail::interleave_step(nbits);
    std::uint8_t* channel = soft_deinterleaved.data();  // scratch: bits in channel order
    for (std::size_t j = 0; j < nbits; ++j) channel[(j * step) % nbits] = reencoded_bits[j];
    for (std::size_t q = 0; q < symbols; ++q) {
      unsigned v = 0;
      for (unsigned k = 0; k < b; ++k) v = (v << 1) | channel[q * b + k];
      tones[q] = static_cast<std::uint16_t>(detail::gray_inverse(v));
    }
  }

  // Decision-directed per-tone gains from the last pass's (unchecked) decoding: the mean
  // energy of each tone over the symbols that, re-encoded, sent it. Tones never sent keep the
  // calibrated gain. False if nothing could be learnt.
  bool learn_tone_gains(const Slot& s, std::size_t payload_first, std::size_t block) noexcept {
    reencode(std::span<const std::uint8_t>(s.header.data(), detail::kHeaderBytes), s.shape.header,
             sent_tones.data() + preamble_count);
    reencode(std::span<const std::uint8_t>(decoded.data(), block), s.shape.payload,
             sent_tones.data() + payload_first);
    return learn_tone_gains_from_sent(s, s.total);
  }

  // The same from sent_tones[preamble_count, end) as they stand.
  bool learn_tone_gains_from_sent(const Slot& s, std::size_t end) noexcept {
    std::fill(gain_sum.begin(), gain_sum.end(), 0.0);
    std::fill(gain_count.begin(), gain_count.end(), 0u);
    for (std::size_t j = preamble_count; j < end; ++j) {
      const std::size_t c = sent_tones[j];
      const std::size_t tone = candidate_tone(s, j, c);
      gain_sum[tone] += s.energy[j * candidates + c] - s.noise[j];
      ++gain_count[tone];
    }
    bool any = false;
    for (std::size_t k = 0; k < profile.tone_count; ++k) {
      if (gain_count[k] == 0) continue;
      const double measured =
          std::max(gain_sum[k] / gain_count[k], 0.02 * static_cast<double>(tone_gain[k]));
      // One or two samples per tone: blend with the calibrated gain by sample count.
      const double w =
          static_cast<double>(gain_count[k]) / (static_cast<double>(gain_count[k]) + 1.0);
      tone_gain[k] = static_cast<float>(w * measured + (1 - w) * tone_gain[k]);
      any = true;
    }
    return any;
  }

  // Re-encodes the decoded header and payload and counts channel symbols decided wrongly.
  std::uint32_t count_corrected(const Slot& s, std::size_t payload_first) noexcept {
    const std::size_t block = s.length + detail::kCrcBytes + profile.rs_parity_bytes;
    reencode(std::span<const std::uint8_t>(s.header.data(), detail::kHeaderBytes), s.shape.header,
             sent_tones.data() + preamble_count);
    reencode(std::span<const std::uint8_t>(bits_out.data(), block), s.shape.payload,
             sent_tones.data() + payload_first);
    std::uint32_t wrong = 0;
    for (std::size_t j = preamble_count; j < payload_first + s.shape.payload; ++j)
      wrong += sent_tones[j] != hard[j];
    return wrong;
  }

  bool decode_letters(const Slot& s, std::size_t first, double floor, Frame& f) noexcept {
    const std::size_t letters = s.length;
    std::size_t indices[Frame::kMaxPayload];
    std::size_t text = 0;
    bool fits = true;
    for (std::size_t l = 0; l < letters; ++l) {
      // soft per-letter score: the sum of its fragments' log-likelihoods
      double best = -1e300;
      std::size_t best_letter = 0;
      for (std::size_t q = 0; q < fragments; ++q) {
        likelihoods(s, first + l * fragments + q, floor);
        for (std::size_t c = 0; c < candidates; ++c) s_lambda_[q * candidates + c] = lambda[c];
      }
      for (std::size_t a = 0; a < set.phonemes.size(); ++a) {
        double score = 0;
        for (std::size_t q = 0; q < fragments; ++q)
          score += s_lambda_[q * candidates + set.phonemes[a][q]];
        if (score > best) {
          best = score;
          best_letter = a;
        }
      }
      indices[l] = best_letter;
      const std::string& letter = set.alphabet.letters[best_letter];
      if (text + letter.size() > Frame::kMaxPayload)
        fits = false;
      else {
        std::copy(letter.begin(), letter.end(),
                  f.payload.begin() + static_cast<std::ptrdiff_t>(text));
        text += letter.size();
      }
    }
    f.length = text;
    std::uint8_t crc_bytes[3];
    letter_digits(s, first + letters * fragments, detail::digits_for_bits(profile, 24), floor,
                  crc_bytes, 3);
    const std::uint32_t sent =
        (std::uint32_t{crc_bytes[0]} << 16) | (std::uint32_t{crc_bytes[1]} << 8) | crc_bytes[2];
    const std::uint32_t crc = detail::letters_crc(std::span<const std::uint8_t>(s.header.data(), 4),
                                                  std::span<const std::size_t>(indices, letters));
    return fits && crc == sent;
  }
  std::vector<double> s_lambda_;

  void fill_stats(const Slot& s, Frame& f, double floor) noexcept {
    double signal = 0;
    std::size_t k = 0;
    for (std::size_t j = 0; j < s.total; ++j) {
      double peak = 0;
      for (std::size_t c = 0; c < candidate_count(j); ++c)
        peak = std::max(peak, static_cast<double>(s.energy[j * candidates + c]));
      signal += std::max(0.0, peak - floor);
      ++k;
    }
    const double es = k ? signal / static_cast<double>(k) : 0;
    // SNR against white noise over 0..fs_in/2: 2 Es fs_int / (n N0 fs_in).
    const double snr = 2 * es * internal_rate_hz / (static_cast<double>(n) * floor * input_rate_hz);
    // Bounded: a frame cut short by the end of a stream (flushed on silence) has no noise floor.
    f.snr_db = static_cast<float>(std::clamp(10 * std::log10(std::max(snr, 1e-12)), -99.0, 99.0));
    const double to_input = input_rate_hz / internal_rate_hz;
    f.sample_rate_hz = input_rate_hz;
    f.first_frame = input_origin + static_cast<std::int64_t>(std::llround(s.t0 * to_input));
    const double end = symbol_start(s, s.total - 1) + static_cast<double>(n) / (1 + s.drift);
    f.end_frame = input_origin + static_cast<std::int64_t>(std::llround(end * to_input));
    f.band_low_hz = profile.band_low_hz() * (1 + s.drift);
    f.band_high_hz = profile.band_high_hz() * (1 + s.drift);
  }

  // ---------------------------------------------------------------------------------------------
  void process(const audio::BlockView& block, FrameSink& sink) noexcept {
    if (block.frames == 0) return;
    if (std::abs(block.sample_rate_hz - input_rate_hz) > 1e-6 ||
        options.channel >= block.channels()) {
      counters.samples += block.frames;
      return;
    }
    if (!have_origin) {
      have_origin = true;
      input_origin = block.first_frame;
    }
    const float* x = block.channel[options.channel];
    std::size_t done = 0;
    while (done < block.frames) {
      const std::size_t count = std::min(kInputChunk, block.frames - done);
      for (std::size_t i = 0; i < count; ++i) {
        float v = x[done + i];
        if (!std::isfinite(v)) {
          ++counters.nan_samples;
          v = 0;
        }
        chunk_in[i] = v;
      }
      if (resampler) {
        const std::size_t produced =
            resampler->process(std::span<const float>(chunk_in.data(), count),
                               std::span<float>(chunk_out.data(), chunk_out.size()));
        push_internal(chunk_out.data(), produced, sink);
      } else {
        push_internal(chunk_in.data(), count, sink);
      }
      done += count;
    }
    counters.samples += block.frames;
  }

  void flush(FrameSink& sink) noexcept {
    if (resampler) {
      for (int round = 0; round < 64; ++round) {
        const std::size_t produced =
            resampler->flush(std::span<float>(chunk_out.data(), chunk_out.size()));
        if (produced == 0) break;
        push_internal(chunk_out.data(), produced, sink);
      }
    }
    // Silence until every frame in reception has all its symbols (bounded by the longest frame).
    std::fill(chunk_in.begin(), chunk_in.end(), 0.0f);
    const std::size_t limit = (max_symbols + 8) * n * 2;
    std::size_t fed = 0;
    auto busy = [&] {
      for (const auto& s : slots)
        if (s.active) return true;
      return candidate.active;
    };
    // feed at least enough for a pending candidate to trigger
    while ((busy() || fed < 4 * n) && fed < limit) {
      push_internal(chunk_in.data(), chunk_in.size(), sink);
      fed += chunk_in.size();
    }
  }

  void reset() noexcept {
    for (auto& s : slots) s.active = false;
    candidate.active = false;
  }

  [[nodiscard]] std::size_t heap_bytes() const noexcept {
    std::size_t bytes = sizeof(Impl);
    bytes += (ring.size() + window_scratch.size() + hann.size() + spectra.size() +
              median_scratch.size() + chunk_in.size() + chunk_out.size() + tone_gain.size() +
              noise_scratch.size() + peak_curve.size()) *
             sizeof(float);
    bytes += nfft * sizeof(float) + (nfft / 2 + 1) * sizeof(fftwf_complex);
    bytes += drift_grid.size() * sizeof(double) + lambda.size() * sizeof(double) +
             s_lambda_.size() * sizeof(double);
    for (const auto& s : slots)
      bytes += s.amplitude.size() * sizeof(std::uint16_t) +
               (s.amplitude_scale.size() + s.energy.size() + s.noise.size()) * sizeof(float) +
               sizeof(Slot);
    bytes += amplitude_scratch.size() * sizeof(float) +
             (bank_coef.size() + bank_energy.size() + tail_scratch.size() + posterior.size() +
              noise_of.size() + energy_of.size()) *
                 sizeof(double);
    bytes += soft.size() + soft_deinterleaved.size() + bits_out.size() + reencoded_bits.capacity() +
             hard.size() * sizeof(std::uint16_t) + reencoded.capacity() * sizeof(std::uint16_t);
    if (viterbi) bytes += viterbi->heap_bytes();
    if (rs) bytes += 2048;
    bytes += resampler_bytes;  // libsoxr's state and the resampler's FIFO, measured with mallinfo2
    bytes += 16 * 1024;        // FFTW plan
    return bytes;
  }
};

Receiver::Receiver(const Profile& profile, double input_rate_hz, const ReceiverOptions& options)
    : impl_(std::make_unique<Impl>(profile, input_rate_hz, options)) {
  impl_->s_lambda_.resize(8 * impl_->candidates);
}
Receiver::~Receiver() = default;
void Receiver::process(const audio::BlockView& block, FrameSink& sink) noexcept {
  impl_->process(block, sink);
}
void Receiver::flush(FrameSink& sink) noexcept {
  impl_->flush(sink);
}
void Receiver::reset() noexcept {
  impl_->reset();
}
const ReceiverCounters& Receiver::counters() const noexcept {
  return impl_->counters;
}
const Profile& Receiver::profile() const noexcept {
  return impl_->profile;
}
std::size_t Receiver::heap_size_bytes() const noexcept {
  return impl_->heap_bytes();
}

std::vector<Frame> decode_buffer(const Profile& profile, const audio::Buffer& sound,
                                 const ReceiverOptions& options, std::size_t block) {
  struct Collect final : FrameSink {
    std::vector<Frame> frames;
    void on_frame(const Frame& f) override { frames.push_back(f); }
  } collect;
  Receiver rx(profile, sound.sample_rate_hz, options);
  audio::BlockCutter cut(sound);
  while (const auto* view = cut.next(std::max<std::size_t>(1, block))) rx.process(*view, collect);
  rx.flush(collect);
  return std::move(collect.frames);
}

}  // namespace argonaut::phonemes
