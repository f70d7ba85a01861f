#include "argonaut/direction/srp_phat.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "frontend.hpp"
#include "pairs.hpp"

namespace argonaut::direction {

struct SrpPhat::Impl {
  Impl(const ArrayGeometry& geo, const EstimatorConfig& cfg, double c, std::size_t n,
       std::size_t bin_lo, std::size_t bins)
      : geometry(geo),
        config(cfg),
        c_m_s(c),
        pairs(geo, cfg, c, n, bin_lo, bins, /*with_psf=*/cfg.max_sources > 1) {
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
    search = std::make_unique<bool[]>(g_n);
    residual.assign(g_n, 0.0f);
    peaks.resize(kMaxSources);
  }

  /// Lag (samples) of pair p for a source at azimuth az.
  [[nodiscard]] float lag_of(std::size_t p, double az) const noexcept {
    const auto& mp = pairs.pairs()[p];
    return static_cast<float>(geometry.tdoa_s(mp.i, mp.j, az, c_m_s) * config.sample_rate_hz);
  }
  /// The steered response that a clean plane wave from `source_az` (lags source_lags) gives at
  /// azimuth az under the current bin weights: the array's beam pattern, 1 at the source.
  [[nodiscard]] double beam(double az, const float* source_lags) const noexcept {
    double s = 0;
    for (std::size_t p = 0; p < pairs.pairs().size(); ++p)
      if (pairs.pair_live(p))
        s += static_cast<double>(pairs.psf_at(p, lag_of(p, az) - source_lags[p]));
    return s / static_cast<double>(pairs.live_pairs());
  }
  /// The steered response with the beam patterns of the first `k` found sources taken away.
  [[nodiscard]] double residual_response(double az, std::size_t k) const noexcept {
    double r = response(az);
    for (std::size_t j = 0; j < k; ++j)
      r -= static_cast<double>(found_height[j]) * beam(az, found_lags.data() + j * kMaxPairs);
    return r;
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
  std::unique_ptr<bool[]> valid, search;
  std::vector<float> residual;  // [g]: the map less the found sources' beam patterns
  std::vector<std::size_t> peaks;
  static constexpr std::size_t kMaxPairs = kMaxMics * (kMaxMics - 1) / 2;
  std::array<float, kMaxSources * kMaxPairs> found_lags{};  // [source * kMaxPairs + p]
  std::array<float, kMaxSources> found_height{};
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
  const double step = 2.0 * std::numbers::pi / static_cast<double>(g_n);
  auto finish_doa = [&](double az, double value) {
    if (linear && !detail::reported_side(axis, az)) az = detail::mirror_about(axis, az);
    Doa d;
    d.azimuth_rad = static_cast<float>(az);
    d.quality = static_cast<float>(value);
    d.mirrored = linear;
    d.confidence = detail::confidence_from_quality(detail::QualityKind::srp, d.quality,
                                                   cov.live_count, linear);
    return d;
  };
  const std::size_t limit = std::min(out.size(), m.config.max_sources);
  if (limit <= 1) {
    const std::size_t found =
        detail::pick_peaks(s, std::span<const bool>(m.valid.get(), g_n), m.config,
                           std::span<std::size_t>(m.peaks.data(), 1));
    if (found == 0 || limit == 0) return 0;
    double value = 0;
    const double az = detail::refine_parabolic(
        detail::grid_azimuth(m.peaks[0], g_n), step, [&](double a) { return m.response(a); },
        value);
    out[0] = finish_doa(az, value);
    return 1;
  }
  // Several sources: CLEAN (Hogbom). Each found source's beam pattern (the map a clean plane
  // wave from it would give), scaled to its height, is taken away before the next peak is
  // sought, so a weaker source is not hidden under the stronger one's main lobe and side
  // lobes. The pattern has the band's bins weighted evenly, not by the data's weights: where
  // two sources' phases agree a bin is more coherent, so the data's weights vary with
  // frequency at the period of the two sources' delay difference and their transform has a
  // lobe at the other source, which the subtraction would take away too. A further source
  // needs a height above the residual's mean of at least clean_peak_ratio times the first's
  // above the map's mean and of at least clean_peak_z times the residual's spread away from
  // the candidate (what reflections and diffuse noise leave; clean_strong_peak_z when the
  // height is at least secondary_peak_ratio times the first's): a real source stands out of
  // the residual, a reflection's peak is one of many bumps of its size. With clean_peak_z = 0
  // the test is the ratio alone, with secondary_peak_ratio.
  std::copy(s.begin(), s.end(), m.residual.begin());
  double first_height = 0;
  std::size_t found = 0;
  for (; found < limit; ++found) {
    for (std::size_t g = 0; g < g_n; ++g) {
      bool far = m.valid[g];
      for (std::size_t j = 0; j < found && far; ++j)
        far = angle_distance(detail::grid_azimuth(g, g_n), out[j].azimuth_rad) >=
                  m.config.min_separation_rad &&
              angle_distance(detail::grid_azimuth(g, g_n),
                             linear ? detail::mirror_about(axis, out[j].azimuth_rad)
                                    : out[j].azimuth_rad) >= m.config.min_separation_rad;
      m.search[g] = far;
    }
    double mean = 0;
    std::size_t count = 0;
    for (std::size_t g = 0; g < g_n; ++g)
      if (m.valid[g]) mean += static_cast<double>(m.residual[g]), ++count;
    mean /= static_cast<double>(std::max<std::size_t>(count, 1));
    std::size_t best = g_n;
    for (std::size_t g = 0; g < g_n; ++g) {
      if (!m.search[g] || (best < g_n && m.residual[g] <= m.residual[best])) continue;
      const std::size_t l = (g + g_n - 1) % g_n, r = (g + 1) % g_n;
      if ((m.valid[l] && m.residual[l] > m.residual[g]) ||
          (m.valid[r] && m.residual[r] >= m.residual[g]))
        continue;
      best = g;
    }
    if (best == g_n) break;
    const double height = static_cast<double>(m.residual[best]) - mean;
    if (found == 0) {
      first_height = height;
    } else if (m.config.clean_peak_z > 0) {
      // The spread that reflections and diffuse noise leave in the residual: its RMS about the
      // mean over the searchable grid (away from the found sources) outside the candidate's
      // own lobe (min_separation around it).
      const double cand = detail::grid_azimuth(best, g_n);
      double var = 0;
      std::size_t n_var = 0;
      for (std::size_t g = 0; g < g_n; ++g) {
        if (!m.search[g] ||
            angle_distance(detail::grid_azimuth(g, g_n), cand) < m.config.min_separation_rad)
          continue;
        const double d = static_cast<double>(m.residual[g]) - mean;
        var += d * d;
        ++n_var;
      }
      const double spread = std::sqrt(var / static_cast<double>(std::max<std::size_t>(n_var, 1)));
      const bool strong = height >= m.config.secondary_peak_ratio * first_height;
      const double z = strong ? m.config.clean_strong_peak_z : m.config.clean_peak_z;
      if (!(height > 0 && height >= m.config.clean_peak_ratio * first_height &&
            (n_var == 0 || height >= z * spread)))
        break;
    } else if (!(height > 0 && height >= m.config.secondary_peak_ratio * first_height)) {
      break;
    }
    double value = 0;
    const double az = detail::refine_parabolic(
        detail::grid_azimuth(best, g_n), step,
        [&](double a) { return m.residual_response(a, found); }, value);
    float* lags = m.found_lags.data() + found * Impl::kMaxPairs;
    for (std::size_t p = 0; p < p_n; ++p) lags[p] = m.lag_of(p, az);
    m.found_height[found] = static_cast<float>(value);
    for (std::size_t g = 0; g < g_n; ++g) {
      const float* lg = m.lag.data() + g * p_n;
      float b = 0;
      for (std::size_t p = 0; p < p_n; ++p)
        if (m.pairs.pair_live(p)) b += m.pairs.psf_at(p, lg[p] - lags[p]);
      m.residual[g] -= static_cast<float>(value) * b * inv_pairs;
    }
    out[found] = finish_doa(az, value);
  }
  return found;
}

}  // namespace argonaut::direction
