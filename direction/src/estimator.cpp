#include "argonaut/direction/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "frontend.hpp"

namespace argonaut::direction {

namespace {
class Category final : public std::error_category {
 public:
  const char* name() const noexcept override { return "argonaut.direction"; }
  std::string message(int e) const override {
    switch (static_cast<errc>(e)) {
      case errc::wrong_channel_count:
        return "the block's channel count differs from the array's microphone count";
      case errc::sample_rate_mismatch:
        return "the block's sample rate differs from the estimator's";
      case errc::bad_block:
        return "the block has a null channel pointer";
    }
    return "unknown direction error";
  }
};
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
/// Metres to 3 significant digits, for messages.
std::string metres(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}
}  // namespace

const std::error_category& error_category() noexcept {
  static const Category c;
  return c;
}
std::error_code make_error_code(errc e) noexcept {
  return {static_cast<int>(e), error_category()};
}

namespace detail {

std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

double grid_azimuth(std::size_t g, std::size_t grid_points) noexcept {
  return wrap_pi(2.0 * 3.14159265358979323846 * static_cast<double>(g) /
                 static_cast<double>(grid_points));
}

FrontEnd::FrontEnd(const ArrayGeometry& geo, const EstimatorConfig& cfg)
    : geometry(geo),
      config(cfg),
      c_m_s(speed_of_sound_m_s(cfg.temperature_c)),
      mics(geo.size()),
      n(cfg.frame_samples),
      hop(cfg.hop_samples),
      in_(cfg.frame_samples),
      out_(cfg.frame_samples / 2 + 1) {
  if (geo.size() < 2) throw std::invalid_argument("the array has fewer than 2 microphones");
  if (!(cfg.sample_rate_hz >= 1000 && cfg.sample_rate_hz <= 768000))
    throw std::invalid_argument("sample_rate_hz " + num(cfg.sample_rate_hz) +
                                " is outside [1000, 768000]");
  if (cfg.frame_samples < 64 || cfg.frame_samples > 65536)
    throw std::invalid_argument("frame_samples " + std::to_string(cfg.frame_samples) +
                                " is outside [64, 65536]");
  if (cfg.hop_samples == 0 || cfg.hop_samples > cfg.frame_samples)
    throw std::invalid_argument("hop_samples " + std::to_string(cfg.hop_samples) +
                                " must be in [1, frame_samples]");
  if (!(cfg.band_low_hz > 0 && cfg.band_low_hz < cfg.band_high_hz &&
        cfg.band_high_hz <= cfg.sample_rate_hz / 2))
    throw std::invalid_argument("band [" + num(cfg.band_low_hz) + ", " + num(cfg.band_high_hz) +
                                "] Hz must satisfy 0 < low < high <= sample_rate / 2");
  if (!(cfg.integration_s > 0)) throw std::invalid_argument("integration_s must be > 0");
  if (!(cfg.onset_decay_s >= 0))
    throw std::invalid_argument("onset_decay_s " + num(cfg.onset_decay_s) + " must be >= 0");
  if (cfg.grid_points < 36 || cfg.grid_points > 7200)
    throw std::invalid_argument("grid_points " + std::to_string(cfg.grid_points) +
                                " is outside [36, 7200]");
  if (cfg.max_sources == 0 || cfg.max_sources > kMaxSources)
    throw std::invalid_argument("max_sources " + std::to_string(cfg.max_sources) +
                                " is outside [1, " + std::to_string(kMaxSources) + "]");
  if (cfg.signal_dimension >= geo.size())
    throw std::invalid_argument("signal_dimension " + std::to_string(cfg.signal_dimension) +
                                " must be below the microphone count");
  // Every pair's lag buffer (and CLEAN's beam pattern, at twice the delay) must fit in one
  // frame's inverse FFT without wrapping round: see max_aperture_m().
  const double aperture = geo.aperture_m();
  const double max_aperture = max_aperture_m(n, cfg.sample_rate_hz, cfg.temperature_c);
  if (!(aperture <= max_aperture))
    throw std::invalid_argument(
        "the array is " + metres(aperture) + " m across, more than the " + metres(max_aperture) +
        " m that frames of " + std::to_string(n) + " samples at " + num(cfg.sample_rate_hz) +
        " Hz allow (the delay across the array must stay within a quarter frame less 4 "
        "samples, " +
        std::to_string(n / 4 - 4) + " samples)");
  const double bin_hz = cfg.sample_rate_hz / static_cast<double>(n);
  bin_lo = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(cfg.band_low_hz / bin_hz)));
  std::size_t bin_hi = std::min<std::size_t>(
      n / 2 - 1, static_cast<std::size_t>(std::floor(cfg.band_high_hz / bin_hz)));
  if (bin_hi < bin_lo) throw std::invalid_argument("the band holds no FFT bin");
  bins = bin_hi - bin_lo + 1;
  for (Covariance* cov : {&stream_cov, &shot_cov}) {
    cov->mics = mics;
    cov->bin_lo = bin_lo;
    cov->bins = bins;
    cov->fft_size = n;
    cov->sample_rate_hz = cfg.sample_rate_hz;
    cov->c_m_s = c_m_s;
    cov->r.assign(mics * (mics + 1) / 2 * bins, {});
    cov->weight.assign(bins, 1.0f);
  }
  // Compare each frame with the one a frame length earlier, so the two do not overlap (much)
  // and the earlier one's sound has had time to decay.
  onset_lag_hops_ = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::lround(static_cast<double>(n) / static_cast<double>(hop))));
  if (cfg.onset_decay_s > 0) {
    const double lag_s = static_cast<double>(onset_lag_hops_ * hop) / cfg.sample_rate_hz;
    onset_decay_ = static_cast<float>(std::pow(10.0, -6.0 * lag_s / cfg.onset_decay_s));
  }
  for (Covariance* cov : {&stream_cov, &shot_cov})
    cov->history.assign(onset_lag_hops_ * bins, 0.0f);
  power_.assign(bins, 0.0f);
  onset_weight_.assign(bins, 1.0f);
  spectrum.assign(cfg.grid_points, 0.0f);
  buf.assign(mics * n, 0.0f);
  buf_ptrs.resize(mics);
  for (std::size_t c = 0; c < mics; ++c) buf_ptrs[c] = buf.data() + c * n;
  x_.assign(mics * bins, {});
  window_.resize(n);
  double wsum2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = 0.5 - 0.5 * std::cos(2.0 * 3.14159265358979323846 * static_cast<double>(i) /
                                          static_cast<double>(n));
    window_[i] = static_cast<float>(w);
    wsum2 += w * w;
  }
  // mean-square of the band-limited signal = 2 sum_k |X_k|^2 / (n * sum w^2)
  level_scale_ = 2.0 / (static_cast<double>(n) * wsum2);
  std::lock_guard lock(fftw_planner_mutex());
  plan_.reset(fftwf_plan_dft_r2c_1d(static_cast<int>(n), in_.data(), out_.data(),
                                    FFTW_ESTIMATE | FFTW_DESTROY_INPUT));
}

FrameInfo FrontEnd::transform(std::span<const float* const> channels, std::size_t offset,
                              std::size_t count) noexcept {
  FrameInfo info;
  double power = 0;
  for (std::size_t c = 0; c < mics; ++c) {
    const float* x = channels[c] + offset;
    std::size_t clipped = 0;
    bool finite = true;
    for (std::size_t i = 0; i < count; ++i) {
      const float v = x[i];
      finite = finite && std::isfinite(v);
      clipped += std::abs(v) >= 0.999f ? 1u : 0u;
    }
    if (!finite) {
      info.finite = false;
      return info;
    }
    if (clipped * 100 > count) info.clipped = true;
    for (std::size_t i = 0; i < count; ++i) in_[i] = x[i] * window_[i];
    for (std::size_t i = count; i < n; ++i) in_[i] = 0.0f;
    plan_.execute();
    std::complex<float>* xc = x_.data() + c * bins;
    double p = 0;
    for (std::size_t b = 0; b < bins; ++b) {
      xc[b] = {out_[bin_lo + b][0], out_[bin_lo + b][1]};
      p += static_cast<double>(std::norm(xc[b]));
    }
    power += p;
  }
  // Power summed over the microphones, smoothed over 5 bins (a Hann main lobe), so that one
  // bin's random fluctuation is not taken for an onset.
  float* raw = onset_weight_.data();  // scratch until accumulate() sets the weights
  for (std::size_t b = 0; b < bins; ++b) {
    float p = 0;
    for (std::size_t c = 0; c < mics; ++c) p += std::norm(x_[c * bins + b]);
    raw[b] = p;
  }
  for (std::size_t b = 0; b < bins; ++b) {
    const std::size_t lo = b >= 2 ? b - 2 : 0, hi = std::min(bins, b + 3);
    float p = 0;
    for (std::size_t k = lo; k < hi; ++k) p += raw[k];
    power_[b] = p / static_cast<float>(hi - lo);
  }
  if (onset_decay_ <= 0) std::fill(onset_weight_.begin(), onset_weight_.end(), 1.0f);
  const double ms = power * level_scale_ / static_cast<double>(mics);
  info.level_db = ms > 1e-30 ? static_cast<float>(10.0 * std::log10(ms)) : -300.0f;
  return info;
}

void FrontEnd::accumulate(Covariance& cov, float alpha) noexcept {
  float* w = onset_weight_.data();
  float* old = cov.history.data() + cov.history_slot * bins;  // one frame length ago
  if (onset_decay_ > 0) {
    for (std::size_t b = 0; b < bins; ++b) {
      const float p = power_[b];
      w[b] = p > 1e-30f ? std::max(0.0f, 1.0f - onset_decay_ * old[b] / p) : 0.0f;
    }
  }
  std::copy(power_.begin(), power_.end(), old);
  cov.history_slot = (cov.history_slot + 1) % onset_lag_hops_;
  for (std::size_t i = 0; i < mics; ++i) {
    const std::complex<float>* xi = x_.data() + i * bins;
    for (std::size_t j = i; j < mics; ++j) {
      const std::complex<float>* xj = x_.data() + j * bins;
      std::complex<float>* r = cov.r.data() + cov.pair_offset(i, j);
      for (std::size_t b = 0; b < bins; ++b) r[b] = alpha * r[b] + w[b] * xi[b] * std::conj(xj[b]);
    }
  }
  cov.any_frame = true;
}

void FrontEnd::mark_live(Covariance& cov) noexcept {
  double powers[kMaxMics] = {};
  double best = 0;
  for (std::size_t c = 0; c < mics; ++c) {
    const std::complex<float>* r = cov.r.data() + cov.pair_offset(c, c);
    double p = 0;
    for (std::size_t b = 0; b < bins; ++b) p += static_cast<double>(r[b].real() * cov.weight[b]);
    powers[c] = p;
    best = std::max(best, p);
  }
  cov.live_count = 0;
  // A microphone 60 dB below the loudest one, or at digital silence, is taken as dead.
  for (std::size_t c = 0; c < mics; ++c) {
    cov.live[c] = powers[c] > 1e-6 * best && powers[c] > 1e-20;
    cov.live_count += cov.live[c] ? 1u : 0u;
  }
}

void FrontEnd::zero(Covariance& cov) noexcept {
  std::fill(cov.r.begin(), cov.r.end(), std::complex<float>{});
  std::fill(cov.history.begin(), cov.history.end(), 0.0f);
  cov.history_slot = 0;
  cov.any_frame = false;
  cov.level_db = -300;
  cov.penalty = 1;
}

void FrontEnd::default_weights(Covariance& cov) noexcept {
  std::fill(cov.weight.begin(), cov.weight.end(), 1.0f);
}

std::size_t pick_peaks(std::span<const float> s, std::span<const bool> valid,
                       const EstimatorConfig& cfg, std::span<std::size_t> out) noexcept {
  const std::size_t g_n = s.size();
  if (g_n < 3 || out.empty()) return 0;
  double mean = 0;
  std::size_t count = 0;
  for (std::size_t g = 0; g < g_n; ++g)
    if (valid.empty() || valid[g]) mean += static_cast<double>(s[g]), ++count;
  if (count == 0) return 0;
  mean /= static_cast<double>(count);
  auto ok = [&](std::size_t g) { return valid.empty() || valid[g]; };
  auto is_local_max = [&](std::size_t g) {
    const std::size_t l = (g + g_n - 1) % g_n, r = (g + 1) % g_n;
    const float vl = ok(l) ? s[l] : -std::numeric_limits<float>::infinity();
    const float vr = ok(r) ? s[r] : -std::numeric_limits<float>::infinity();
    return s[g] >= vl && s[g] > vr;
  };
  const std::size_t limit = std::min(out.size(), cfg.max_sources);
  std::size_t taken = 0;
  double first_height = 0;
  for (std::size_t k = 0; k < limit; ++k) {
    std::size_t best = g_n;
    for (std::size_t g = 0; g < g_n; ++g) {
      if (!ok(g) || (best < g_n && s[g] <= s[best]) || !is_local_max(g)) continue;
      bool far = true;
      for (std::size_t t = 0; t < taken; ++t)
        far = far && angle_distance(grid_azimuth(g, g_n), grid_azimuth(out[t], g_n)) >=
                         cfg.min_separation_rad;
      if (far) best = g;
    }
    if (best == g_n) break;
    const double height = static_cast<double>(s[best]) - mean;
    if (k == 0) {
      first_height = height;
    } else if (!(height >= cfg.secondary_peak_ratio * first_height) || height <= 0) {
      break;
    }
    out[taken++] = best;
  }
  return taken;
}

float confidence_from_quality(QualityKind kind, float q, std::size_t live_mics,
                              bool mirrored) noexcept {
  // Logistic maps fitted to the benchmark's (quality, error < 10 deg) pairs, see
  // docs/DIRECTION.md ("Confidence"). Parameters: midpoint q0 and slope k.
  // `bench_direction --fit --trials 10` (the fitting seeds, disjoint from the scoring seeds the
  // docs quote), SRP-PHAT with the onset and diffuse weightings, n = 1620: q0 0.28, k 7 (0.27
  // before the bench's draws were made portable; the weighted quality runs higher than plain
  // PHAT's, which had q0 = 0.19, k = 12)
  double q0 = 0.28, k = 7;
  // bench_direction --trials 10 --estimator NormMUSIC (onset weighting), n = 1620, before the
  // bench's draws were made portable (seeds t < 10: the fitting range); not refitted since
  if (kind == QualityKind::music) q0 = 0.25, k = 9;
  (void)live_mics;
  (void)mirrored;
  const double z = k * (static_cast<double>(q) - q0);
  return static_cast<float>(1.0 / (1.0 + std::exp(-z)));
}

float cue_confidence_from_quality(float q, std::size_t mics) noexcept {
  // P(error < 10 deg) = 1 / (1 + exp(-k s (q - q1 - q2 / s))), s = sqrt(mics - 1), the number of
  // independent microphone pairs' square root: diffuse noise's peak q over few bins falls as
  // 1 / s and its spread narrows as 1 / s. Fitted by maximum likelihood on the cues of the
  // frames phonemes' receiver reported (what listen --array sees; n = 697, 6 wrong) by
  // `bench_direction --cue --fit --trials 20` (the fitting seeds); scored on the disjoint
  // scoring seeds by `bench_direction --cue --trials 20`, docs/DIRECTION.md. (The map before,
  // q1 0.07, q2 0.35, k 13, had been fitted with the true span standing in for cues where the
  // receiver reported nothing.)
  constexpr double q1 = 0.24, q2 = 0.0975, k = 10.5;
  const double s = std::sqrt(static_cast<double>(std::max<std::size_t>(mics, 2) - 1));
  const double z = k * s * (static_cast<double>(q) - q1 - q2 / s);
  return static_cast<float>(1.0 / (1.0 + std::exp(-z)));
}

}  // namespace detail

double max_aperture_m(std::size_t frame_samples, double sample_rate_hz, double temperature_c) {
  const double c = speed_of_sound_m_s(temperature_c);
  if (frame_samples < 32 || !(sample_rate_hz > 0)) return 0;
  return static_cast<double>(frame_samples / 4 - 4) * c / sample_rate_hz;
}

Estimator::Estimator(const ArrayGeometry& geometry, const EstimatorConfig& config)
    : front_(std::make_unique<detail::FrontEnd>(geometry, config)) {}

Estimator::~Estimator() = default;

const Counters& Estimator::counters() const noexcept {
  return front_->counters;
}
const ArrayGeometry& Estimator::geometry() const noexcept {
  return front_->geometry;
}
const EstimatorConfig& Estimator::config() const noexcept {
  return front_->config;
}
double Estimator::speed_of_sound() const noexcept {
  return front_->c_m_s;
}
std::span<const float> Estimator::spectrum() const noexcept {
  return front_->spectrum;
}
std::span<float> Estimator::spectrum_storage() noexcept {
  return front_->spectrum;
}

void Estimator::reset() noexcept {
  front_->zero(front_->stream_cov);
  front_->fill = 0;
  front_->have_expected = false;
  front_->clip_memory = 0;
}

namespace {
std::size_t finish(const detail::Covariance& cov, const EstimatorConfig& cfg, std::span<Doa> doas,
                   std::size_t n) noexcept {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Doa d = doas[i];
    d.confidence = std::clamp(d.confidence * cov.penalty, 0.0f, 1.0f);
    if (!std::isfinite(d.azimuth_rad) || !(d.confidence >= cfg.min_confidence)) continue;
    doas[kept++] = d;
  }
  std::sort(doas.begin(), doas.begin() + static_cast<std::ptrdiff_t>(kept),
            [](const Doa& a, const Doa& b) { return a.confidence > b.confidence; });
  return kept;
}
}  // namespace

std::error_code Estimator::process(const audio::BlockView& block, DoaSink& sink) noexcept {
  detail::FrontEnd& f = *front_;
  if (block.channels() != f.mics) {
    ++f.counters.refused_blocks;
    return errc::wrong_channel_count;
  }
  if (std::abs(block.sample_rate_hz - f.config.sample_rate_hz) > 1e-6 * f.config.sample_rate_hz) {
    ++f.counters.refused_blocks;
    return errc::sample_rate_mismatch;
  }
  for (const float* p : block.channel)
    if (p == nullptr && block.frames > 0) {
      ++f.counters.refused_blocks;
      return errc::bad_block;
    }
  if (f.have_expected && block.first_frame != f.expected_next) {
    ++f.counters.discontinuities;
    f.fill = 0;
  }
  f.have_expected = true;
  f.expected_next = block.first_frame + static_cast<std::int64_t>(block.frames);
  const float alpha = static_cast<float>(
      std::exp(-static_cast<double>(f.hop) / (f.config.integration_s * f.config.sample_rate_hz)));
  std::size_t pos = 0;
  while (pos < block.frames) {
    const std::size_t take = std::min(block.frames - pos, f.n - f.fill);
    if (f.fill == 0) f.buf_first_frame = block.first_frame + static_cast<std::int64_t>(pos);
    for (std::size_t c = 0; c < f.mics; ++c)
      std::copy_n(block.channel[c] + pos, take, f.buf.data() + c * f.n + f.fill);
    f.fill += take;
    pos += take;
    if (f.fill < f.n) break;
    // A full frame: analyse it, estimate, slide by one hop.
    ++f.counters.hops;
    const detail::FrameInfo info = f.transform(f.buf_ptrs, 0, f.n);
    Estimate e;
    e.first_frame = f.buf_first_frame;
    e.frame_samples = f.n;
    e.sample_rate_hz = f.config.sample_rate_hz;
    e.level_db = info.level_db;
    std::size_t count = 0;
    if (!info.finite) {
      ++f.counters.nan_frames;
    } else {
      if (info.clipped) ++f.counters.clipped_frames, f.clip_memory = 1.0f;
      f.accumulate(f.stream_cov, alpha);
      f.stream_cov.level_db = info.level_db;
      f.stream_cov.penalty = f.clip_memory > 0.5f ? 0.5f : 1.0f;
      f.clip_memory *= alpha;
      if (info.level_db < f.config.min_level_dbfs) {
        ++f.counters.quiet_hops;
      } else {
        f.mark_live(f.stream_cov);
        if (f.stream_cov.live_count < f.mics) ++f.counters.dead_channel_hops;
        if (f.stream_cov.live_count >= 2) {
          count = estimate(f.stream_cov, std::span<Doa>(doas_, f.config.max_sources));
          count = finish(f.stream_cov, f.config, std::span<Doa>(doas_, kMaxSources), count);
        }
      }
    }
    e.doas = std::span<const Doa>(doas_, count);
    sink.on_estimate(e);
    // slide
    for (std::size_t c = 0; c < f.mics; ++c) {
      float* b = f.buf.data() + c * f.n;
      std::copy(b + f.hop, b + f.n, b);
    }
    f.fill = f.n - f.hop;
    f.buf_first_frame += static_cast<std::int64_t>(f.hop);
  }
  return {};
}

std::span<const Doa> Estimator::locate(const audio::BlockView& view, std::size_t begin,
                                       std::size_t end, const Band& band) {
  detail::FrontEnd& f = *front_;
  if (view.channels() != f.mics)
    throw std::invalid_argument("the audio has " + std::to_string(view.channels()) +
                                " channels but the array has " + std::to_string(f.mics) +
                                " microphones");
  if (std::abs(view.sample_rate_hz - f.config.sample_rate_hz) > 1e-6 * f.config.sample_rate_hz)
    throw std::invalid_argument("the audio is at " + num(view.sample_rate_hz) +
                                " Hz but the estimator is set up for " +
                                num(f.config.sample_rate_hz) + " Hz");
  if (begin > end || end > view.frames)
    throw std::invalid_argument("span [" + std::to_string(begin) + ", " + std::to_string(end) +
                                ") is outside the view of " + std::to_string(view.frames) +
                                " frames");
  for (const float* p : view.channel)
    if (p == nullptr) throw std::invalid_argument("the view has a null channel pointer");
  detail::Covariance& cov = f.shot_cov;
  f.zero(cov);
  // Band and tones.
  const double bin_hz = f.config.sample_rate_hz / static_cast<double>(f.n);
  const double lo = band.low_hz > 0 ? band.low_hz : f.config.band_low_hz;
  const double hi = band.high_hz > 0 ? band.high_hz : f.config.band_high_hz;
  std::size_t used = 0;
  for (std::size_t b = 0; b < f.bins; ++b) {
    const double fb = static_cast<double>(f.bin_lo + b) * bin_hz;
    bool on = fb >= lo - 0.5 * bin_hz && fb <= hi + 0.5 * bin_hz;
    if (on && !band.tones_hz.empty()) {
      on = false;
      for (float t : band.tones_hz)
        on = on || std::abs(fb - static_cast<double>(t)) <= 1.01 * bin_hz;
    }
    cov.weight[b] = on ? 1.0f : 0.0f;
    used += on ? 1u : 0u;
  }
  last_ = Estimate{};
  last_.first_frame = view.first_frame + static_cast<std::int64_t>(begin);
  last_.frame_samples = std::min(f.n, end - begin);
  last_.sample_rate_hz = f.config.sample_rate_hz;
  if (used == 0 || end == begin) return {};
  bool clipped = false;
  float level = -300;
  std::size_t frames = 0, clipped_frames = 0;
  for (std::size_t off = begin;; off += f.hop) {
    const std::size_t count = std::min(f.n, end - off);
    const detail::FrameInfo info = f.transform(view.channel, off, count);
    if (info.finite) {
      f.accumulate(cov, 1.0f);
      level = std::max(level, info.level_db);
      ++frames;
      clipped_frames += info.clipped ? 1u : 0u;
    } else {
      ++f.counters.nan_frames;
    }
    if (off + f.n >= end) break;
  }
  clipped = clipped_frames * 10 > frames;
  last_.level_db = level;
  if (frames == 0 || level < f.config.min_level_dbfs) return {};
  cov.level_db = level;
  cov.penalty = clipped ? 0.5f : 1.0f;
  f.mark_live(cov);
  if (cov.live_count < 2) return {};
  std::size_t count = estimate(cov, std::span<Doa>(doas_, f.config.max_sources));
  count = finish(cov, f.config, std::span<Doa>(doas_, kMaxSources), count);
  last_.doas = std::span<const Doa>(doas_, count);
  return last_.doas;
}

}  // namespace argonaut::direction
