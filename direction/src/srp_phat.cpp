#include "argonaut/direction/srp_phat.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "frontend.hpp"
#include "pairs.hpp"

namespace argonaut::direction {

struct SrpPhat::Impl {
  Impl(const ArrayGeometry& geo, const EstimatorConfig& cfg, double c, std::size_t n,
       std::size_t bin_lo, std::size_t bins)
      : geometry(geo), config(cfg), c_m_s(c), pairs(geo, cfg, c, n, bin_lo, bins) {
    const std::size_t g_n = cfg.grid_points;
    const std::size_t p_n = pairs.pairs().size();
    lag.resize(g_n * p_n);
    for (std::size_t g = 0; g < g_n; ++g) {
      const double az = detail::grid_azimuth(g, g_n);
      for (std::size_t p = 0; p < p_n; ++p) {
        const auto& mp = pairs.pairs()[p];
        lag[g * p_n + p] = static_cast<float>(geo.tdoa_s(mp.i, mp.j, az, c) * cfg.sample_rate_hz);
      }
    }
    valid = std::make_unique<bool[]>(g_n);
    peaks.resize(kMaxSources);
  }

  /// Normalised steered response at any azimuth, from the interpolated pair correlations.
  double response(double az) const noexcept {
    double s = 0;
    const double scale = config.sample_rate_hz;
    for (std::size_t p = 0; p < pairs.pairs().size(); ++p) {
      if (!pairs.pair_live(p)) continue;
      const auto& mp = pairs.pairs()[p];
      s += static_cast<double>(
          pairs.at(p, static_cast<float>(geometry.tdoa_s(mp.i, mp.j, az, c_m_s) * scale)));
    }
    return s / static_cast<double>(pairs.live_pairs());
  }

  ArrayGeometry geometry;
  EstimatorConfig config;
  double c_m_s;
  detail::PairCorrelator pairs;
  std::vector<float> lag;  // [g * pairs + p], samples
  std::unique_ptr<bool[]> valid;
  std::vector<std::size_t> peaks;
};

SrpPhat::SrpPhat(const ArrayGeometry& geometry, const EstimatorConfig& config)
    : Estimator(geometry, config) {
  const double c = speed_of_sound();
  const std::size_t n = config.frame_samples;
  const double bin_hz = config.sample_rate_hz / static_cast<double>(n);
  const std::size_t lo =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(config.band_low_hz / bin_hz)));
  const std::size_t hi = std::min<std::size_t>(
      n / 2 - 1, static_cast<std::size_t>(std::floor(config.band_high_hz / bin_hz)));
  impl_ = std::make_unique<Impl>(geometry, config, c, n, lo, hi - lo + 1);
}

SrpPhat::~SrpPhat() = default;

std::size_t SrpPhat::estimate(const detail::Covariance& cov, std::span<Doa> out) noexcept {
  Impl& m = *impl_;
  if (m.pairs.compute(cov) <= 0 || m.pairs.live_pairs() == 0) return 0;
  const std::size_t g_n = m.config.grid_points;
  const std::size_t p_n = m.pairs.pairs().size();
  std::span<float> s = spectrum_storage();
  const float inv_pairs = 1.0f / static_cast<float>(m.pairs.live_pairs());
  for (std::size_t g = 0; g < g_n; ++g) {
    const float* lg = m.lag.data() + g * p_n;
    float acc = 0;
    for (std::size_t p = 0; p < p_n; ++p)
      if (m.pairs.pair_live(p)) acc += m.pairs.at(p, lg[p]);
    s[g] = acc * inv_pairs;
  }
  double axis = 0;
  const bool linear = detail::live_linear(m.geometry, cov, axis);
  for (std::size_t g = 0; g < g_n; ++g)
    m.valid[g] = !linear || detail::reported_side(axis, detail::grid_azimuth(g, g_n));
  const std::size_t found = detail::pick_peaks(
      s, std::span<const bool>(m.valid.get(), g_n), m.config,
      std::span<std::size_t>(m.peaks.data(), std::min(out.size(), m.peaks.size())));
  const double step = 2.0 * std::numbers::pi / static_cast<double>(g_n);
  for (std::size_t k = 0; k < found; ++k) {
    double value = 0;
    double az = detail::refine_parabolic(
        detail::grid_azimuth(m.peaks[k], g_n), step, [&](double a) { return m.response(a); },
        value);
    if (linear && !detail::reported_side(axis, az)) az = detail::mirror_about(axis, az);
    Doa d;
    d.azimuth_rad = static_cast<float>(az);
    d.quality = static_cast<float>(value);
    d.mirrored = linear;
    d.confidence = detail::confidence_from_quality(detail::QualityKind::srp, d.quality,
                                                   cov.live_count, linear);
    out[k] = d;
  }
  return found;
}

}  // namespace argonaut::direction
