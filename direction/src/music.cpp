#include "argonaut/direction/music.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "frontend.hpp"
#include "pairs.hpp"

namespace argonaut::direction {

namespace {
using CMat = Eigen::Matrix<std::complex<float>, Eigen::Dynamic, Eigen::Dynamic, 0,
                           static_cast<int>(kMaxMics), static_cast<int>(kMaxMics)>;
}

struct Music::Impl {
  Impl(const ArrayGeometry& geo, const EstimatorConfig& cfg, const MusicOptions& opt, double c,
       std::size_t n)
      : geometry(geo), config(cfg), options(opt), solver(static_cast<Eigen::Index>(geo.size())) {
    const std::size_t g_n = cfg.grid_points, m_n = geo.size();
    const double bin_hz = cfg.sample_rate_hz / static_cast<double>(n);
    bin_lo =
        std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(cfg.band_low_hz / bin_hz)));
    const std::size_t hi = std::min<std::size_t>(
        n / 2 - 1, static_cast<std::size_t>(std::floor(cfg.band_high_hz / bin_hz)));
    bins = hi - bin_lo + 1;
    const double w0 = 2.0 * std::numbers::pi * static_cast<double>(bin_lo) * bin_hz;
    const double dw = 2.0 * std::numbers::pi * bin_hz;
    init.resize(g_n * m_n);
    step.resize(g_n * m_n);
    cur.resize(g_n * m_n);
    for (std::size_t g = 0; g < g_n; ++g) {
      const double az = detail::grid_azimuth(g, g_n);
      for (std::size_t m = 0; m < m_n; ++m) {
        const Vec3& p = geo.mics()[m];
        const double t = -(p.x * std::cos(az) + p.y * std::sin(az)) / c;  // arrival time at m
        init[g * m_n + m] = std::polar(1.0f, static_cast<float>(-w0 * t));
        step[g * m_n + m] = std::polar(1.0f, static_cast<float>(-dw * t));
      }
    }
    mask.assign(bins, 1.0f);
    if (!opt.tones_hz.empty()) {
      for (std::size_t b = 0; b < bins; ++b) {
        const double fb = static_cast<double>(bin_lo + b) * bin_hz;
        bool on = false;
        for (float t : opt.tones_hz)
          on = on || std::abs(fb - static_cast<double>(t)) <= 1.01 * bin_hz;
        mask[b] = on ? 1.0f : 0.0f;
      }
    }
    raw.assign(g_n, 0.0f);
    norm.assign(g_n, 0.0f);
    bin_spec.assign(g_n, 0.0f);
    valid = std::make_unique<bool[]>(g_n);
    peaks.resize(kMaxSources);
    r = CMat::Zero(static_cast<Eigen::Index>(m_n), static_cast<Eigen::Index>(m_n));
  }

  ArrayGeometry geometry;
  EstimatorConfig config;
  MusicOptions options;
  std::size_t bin_lo = 0, bins = 0;
  std::vector<std::complex<float>> init, step, cur;  // [g * mics + m]
  std::vector<float> mask, raw, norm, bin_spec;
  std::unique_ptr<bool[]> valid;
  std::vector<std::size_t> peaks;
  CMat r;
  Eigen::SelfAdjointEigenSolver<CMat> solver;
};

Music::Music(const ArrayGeometry& geometry, const EstimatorConfig& config,
             const MusicOptions& options)
    : Estimator(geometry, config),
      impl_(std::make_unique<Impl>(geometry, config, options, speed_of_sound(),
                                   config.frame_samples)) {}

Music::~Music() = default;

std::string_view Music::name() const noexcept {
  return impl_->options.normalise ? "NormMUSIC" : "MUSIC";
}

std::size_t Music::estimate(const detail::Covariance& cov, std::span<Doa> out) noexcept {
  Impl& m = *impl_;
  const std::size_t g_n = m.config.grid_points, m_n = m.geometry.size();
  std::size_t live[kMaxMics];
  std::size_t l_n = 0;
  for (std::size_t c = 0; c < m_n; ++c)
    if (cov.live[c]) live[l_n++] = c;
  if (l_n < 2) return 0;
  std::size_t k_dim = m.config.signal_dimension ? m.config.signal_dimension : m.config.max_sources;
  k_dim = std::clamp<std::size_t>(k_dim, 1, l_n - 1);
  const auto l_i = static_cast<Eigen::Index>(l_n);
  if (m.r.rows() != l_i) m.r.resize(l_i, l_i);  // fixed maximum size: no allocation
  std::fill(m.raw.begin(), m.raw.end(), 0.0f);
  std::fill(m.norm.begin(), m.norm.end(), 0.0f);
  std::copy(m.init.begin(), m.init.end(), m.cur.begin());
  std::size_t used = 0;
  const float lf = static_cast<float>(l_n);
  for (std::size_t b = 0; b < m.bins; ++b) {
    const float w = cov.weight[b] * m.mask[b];
    if (w > 0) {
      float trace = 0;
      for (std::size_t a = 0; a < l_n; ++a)
        for (std::size_t c = a; c < l_n; ++c) {
          const std::complex<float> v = cov.r[cov.pair_offset(live[a], live[c]) + b];
          m.r(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(c)) = v;
          m.r(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(a)) = std::conj(v);
          if (a == c) trace += v.real();
        }
      if (trace > 1e-30f) {
        m.r /= trace;
        m.solver.compute(m.r, Eigen::ComputeEigenvectors);
        const auto& e = m.solver.eigenvectors();  // ascending eigenvalues: signal = last k
        float best = 0;
        for (std::size_t g = 0; g < g_n; ++g) {
          const std::complex<float>* a = m.cur.data() + g * m_n;
          float proj = 0;
          for (std::size_t s = 0; s < k_dim; ++s) {
            const Eigen::Index col = l_i - 1 - static_cast<Eigen::Index>(s);
            std::complex<float> dot{};
            for (std::size_t q = 0; q < l_n; ++q)
              dot += std::conj(e(static_cast<Eigen::Index>(q), col)) * a[live[q]];
            proj += std::norm(dot);
          }
          const float p = 1.0f / std::max(lf - proj, 1e-4f * lf);
          m.bin_spec[g] = p;
          best = std::max(best, p);
        }
        for (std::size_t g = 0; g < g_n; ++g) {
          m.raw[g] += w * m.bin_spec[g];
          m.norm[g] += w * m.bin_spec[g] / best;
        }
        used += 1;
      }
    }
    for (std::size_t i = 0; i < g_n * m_n; ++i) m.cur[i] *= m.step[i];
  }
  if (used == 0) return 0;
  std::span<float> s = spectrum_storage();
  const std::vector<float>& pick = m.options.normalise ? m.norm : m.raw;
  // Peaks are picked on a dB scale: MUSIC peaks are too sharp for a linear height ratio.
  for (std::size_t g = 0; g < g_n; ++g) s[g] = 10.0f * std::log10(std::max(pick[g], 1e-20f));
  double axis = 0;
  const bool linear = detail::live_linear(m.geometry, cov, axis);
  for (std::size_t g = 0; g < g_n; ++g)
    m.valid[g] = !linear || detail::reported_side(axis, detail::grid_azimuth(g, g_n));
  const std::size_t found = detail::pick_peaks(
      s, std::span<const bool>(m.valid.get(), g_n), m.config,
      std::span<std::size_t>(m.peaks.data(), std::min(out.size(), m.peaks.size())));
  const double step = 2.0 * std::numbers::pi / static_cast<double>(g_n);
  for (std::size_t k = 0; k < found; ++k) {
    const std::size_t g = m.peaks[k];
    const double fm = s[(g + g_n - 1) % g_n], f0 = s[g], fp = s[(g + 1) % g_n];
    const double den = fm - 2.0 * f0 + fp;
    const double shift = den < 0 ? std::clamp(0.5 * (fm - fp) / den, -0.5, 0.5) : 0.0;
    double az = wrap_pi(detail::grid_azimuth(g, g_n) + shift * step);
    if (linear && !detail::reported_side(axis, az)) az = detail::mirror_about(axis, az);
    Doa d;
    d.azimuth_rad = static_cast<float>(az);
    d.quality = m.norm[g] / static_cast<float>(used);
    d.mirrored = linear;
    d.confidence = detail::confidence_from_quality(detail::QualityKind::music, d.quality,
                                                   cov.live_count, linear);
    out[k] = d;
  }
  return found;
}

}  // namespace argonaut::direction
