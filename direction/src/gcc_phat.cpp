#include "argonaut/direction/gcc_phat.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "frontend.hpp"
#include "pairs.hpp"

namespace argonaut::direction {

struct GccPhat::Impl {
  Impl(const ArrayGeometry& geo, const EstimatorConfig& cfg, double c, std::size_t n,
       std::size_t bin_lo, std::size_t bins)
      : geometry(geo), config(cfg), c_m_s(c), pairs(geo, cfg, c, n, bin_lo, bins) {
    tdoa.assign(pairs.pairs().size(), std::numeric_limits<double>::quiet_NaN());
  }
  double response(double az, const detail::Covariance& cov) const noexcept {
    double s = 0;
    for (std::size_t p = 0; p < pairs.pairs().size(); ++p) {
      if (!pairs.pair_live(p)) continue;
      const auto& mp = pairs.pairs()[p];
      s += pairs.exact(p, geometry.tdoa_s(mp.i, mp.j, az, c_m_s), cov);
    }
    return s / static_cast<double>(pairs.live_pairs());
  }
  /// Up to `k` peaks of pair p's correlation at least 2 samples apart; lags in samples.
  std::size_t peaks(std::size_t p, std::size_t k, double* lags, double* heights) const noexcept {
    const float* f = pairs.lag_ptr(p);
    const int lim = std::min(pairs.half_width(),
                             static_cast<int>(std::ceil(pairs.pairs()[p].max_lag_samples)) + 1);
    std::size_t found = 0;
    for (std::size_t t = 0; t < k; ++t) {
      int best = 0;
      float bv = -std::numeric_limits<float>::infinity();
      for (int l = -lim; l <= lim; ++l) {
        if (!(f[l] >= f[l - 1] && f[l] >= f[l + 1])) continue;
        bool far = true;
        for (std::size_t q = 0; q < found; ++q) far = far && std::abs(l - lags[q]) >= 2.0;
        if (far && f[l] > bv) bv = f[l], best = l;
      }
      if (!std::isfinite(bv)) break;
      const double fm = f[best - 1], f0 = f[best], fp = f[best + 1];
      const double den = fm - 2.0 * f0 + fp;
      const double shift = den < 0 ? std::clamp(0.5 * (fm - fp) / den, -0.5, 0.5) : 0.0;
      const double maxlag = pairs.pairs()[p].max_lag_samples;
      lags[found] = std::clamp(best + shift, -maxlag, maxlag);
      heights[found] = f0;
      ++found;
    }
    return found;
  }

  ArrayGeometry geometry;
  EstimatorConfig config;
  double c_m_s;
  detail::PairCorrelator pairs;
  std::vector<double> tdoa;
};

GccPhat::GccPhat(const ArrayGeometry& geometry, const EstimatorConfig& config)
    : Estimator(geometry, config) {
  const std::size_t n = config.frame_samples;
  const double bin_hz = config.sample_rate_hz / static_cast<double>(n);
  const std::size_t lo =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(config.band_low_hz / bin_hz)));
  const std::size_t hi = std::min<std::size_t>(
      n / 2 - 1, static_cast<std::size_t>(std::floor(config.band_high_hz / bin_hz)));
  impl_ = std::make_unique<Impl>(geometry, config, speed_of_sound(), n, lo, hi - lo + 1);
}

GccPhat::~GccPhat() = default;

std::span<const double> GccPhat::tdoas_s() const noexcept {
  return impl_->tdoa;
}

std::size_t GccPhat::estimate(const detail::Covariance& cov, std::span<Doa> out) noexcept {
  Impl& m = *impl_;
  std::fill(m.tdoa.begin(), m.tdoa.end(), std::numeric_limits<double>::quiet_NaN());
  std::fill(spectrum_storage().begin(), spectrum_storage().end(), 0.0f);
  if (m.pairs.compute(cov) <= 0 || m.pairs.live_pairs() == 0) return 0;
  const double fs = m.config.sample_rate_hz;
  const auto& prs = m.pairs.pairs();
  double axis = 0;
  const bool linear = detail::live_linear(m.geometry, cov, axis);
  const auto mics = m.geometry.mics();
  auto finish_doa = [&](double az) {
    if (linear && !detail::reported_side(axis, az)) az = detail::mirror_about(axis, az);
    Doa d;
    d.azimuth_rad = static_cast<float>(wrap_pi(az));
    d.quality = static_cast<float>(m.response(az, cov));
    d.mirrored = linear;
    d.confidence = detail::confidence_from_quality(detail::QualityKind::srp, d.quality,
                                                   cov.live_count, linear);
    return d;
  };
  // Pairwise delays (best peak).
  for (std::size_t p = 0; p < prs.size(); ++p) {
    if (!m.pairs.pair_live(p)) continue;
    double lag = 0, h = 0;
    if (m.peaks(p, 1, &lag, &h) == 1) m.tdoa[p] = lag / fs;
  }
  if (linear) {
    const double ax = std::cos(axis), ay = std::sin(axis);
    // Which pairs: with one live pair, several peaks (several sources); else the weighted mean.
    std::size_t live_pair = prs.size();
    for (std::size_t p = 0; p < prs.size(); ++p)
      if (m.pairs.pair_live(p)) live_pair = p;
    auto cos_beta = [&](std::size_t p, double lag) {
      const Vec3 &a = mics[prs[p].i], &b = mics[prs[p].j];
      const double ex = a.x - b.x, ey = a.y - b.y;
      const double d_along = ex * ax + ey * ay;  // signed length along the axis
      return std::clamp(-m.c_m_s * lag / fs / d_along, -1.0, 1.0);
    };
    if (m.pairs.live_pairs() == 1) {
      double lags[kMaxSources], hs[kMaxSources];
      const std::size_t k =
          m.peaks(live_pair, std::min(out.size(), m.config.max_sources), lags, hs);
      std::size_t n_out = 0;
      for (std::size_t i = 0; i < k; ++i) {
        if (i > 0 && hs[i] < m.config.secondary_peak_ratio * hs[0]) break;
        out[n_out++] = finish_doa(axis + std::acos(cos_beta(live_pair, lags[i])));
      }
      return n_out;
    }
    double num = 0, den = 0;
    for (std::size_t p = 0; p < prs.size(); ++p) {
      if (!m.pairs.pair_live(p) || !std::isfinite(m.tdoa[p])) continue;
      const double w = prs[p].max_lag_samples * prs[p].max_lag_samples;
      num += w * cos_beta(p, m.tdoa[p] * fs);
      den += w;
    }
    if (den <= 0) return 0;
    out[0] = finish_doa(axis + std::acos(std::clamp(num / den, -1.0, 1.0)));
    return 1;
  }
  // Least squares: minimise sum_p (d_p . u + c tau_p)^2 over a horizontal u.
  double a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0;
  for (std::size_t p = 0; p < prs.size(); ++p) {
    if (!m.pairs.pair_live(p) || !std::isfinite(m.tdoa[p])) continue;
    const Vec3 &a = mics[prs[p].i], &b = mics[prs[p].j];
    const double dx = a.x - b.x, dy = a.y - b.y;
    const double rhs = -m.c_m_s * m.tdoa[p];
    a11 += dx * dx, a12 += dx * dy, a22 += dy * dy;
    b1 += dx * rhs, b2 += dy * rhs;
  }
  const double det = a11 * a22 - a12 * a12;
  if (!(std::abs(det) > 1e-12)) return 0;
  const double ux = (a22 * b1 - a12 * b2) / det, uy = (a11 * b2 - a12 * b1) / det;
  if (!(std::hypot(ux, uy) > 1e-9)) return 0;
  out[0] = finish_doa(std::atan2(uy, ux));
  return 1;
}

}  // namespace argonaut::direction
