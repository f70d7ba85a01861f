#include "pairs.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace argonaut::direction::detail {

bool live_linear(const ArrayGeometry& geo, const Covariance& cov, double& axis_rad) noexcept {
  if (cov.live_count == geo.size()) {
    axis_rad = geo.axis_rad();
    return geo.is_linear();
  }
  const auto m = geo.mics();
  std::size_t a = 0, b = 0;
  double best = -1;
  for (std::size_t i = 0; i < m.size(); ++i)
    for (std::size_t j = i + 1; j < m.size(); ++j) {
      if (!cov.live[i] || !cov.live[j]) continue;
      const double d = std::hypot(m[i].x - m[j].x, m[i].y - m[j].y);
      if (d > best) best = d, a = i, b = j;
    }
  if (best <= 0) {
    axis_rad = 0;
    return true;
  }
  const double ux = (m[b].x - m[a].x) / best, uy = (m[b].y - m[a].y) / best;
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (!cov.live[i]) continue;
    if (std::abs(-(m[i].x - m[a].x) * uy + (m[i].y - m[a].y) * ux) > 1e-3) return false;
  }
  axis_rad = std::atan2(uy, ux);
  return true;
}

bool reported_side(double axis_rad, double az) noexcept {
  double nx = -std::sin(axis_rad), ny = std::cos(axis_rad);
  if (std::abs(nx) > 1e-9) {
    if (nx < 0) nx = -nx, ny = -ny;
  } else if (ny < 0) {
    ny = -ny;
  }
  return nx * std::cos(az) + ny * std::sin(az) >= -1e-12;
}

PairCorrelator::PairCorrelator(const ArrayGeometry& geo, const EstimatorConfig& cfg, double c,
                               std::size_t n, std::size_t bin_lo, std::size_t bins, bool with_psf)
    : n_(n), bin_lo_(bin_lo), bins_(bins), with_psf_(with_psf), spec_(n / 2 + 1), time_(n) {
  double max_lag = 0;
  for (std::size_t i = 0; i < geo.size(); ++i)
    for (std::size_t j = i + 1; j < geo.size(); ++j) {
      const Vec3 &a = geo.mics()[i], &b = geo.mics()[j];
      const double d = std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) +
                                 (a.z - b.z) * (a.z - b.z));
      pairs_.push_back({i, j, d * cfg.sample_rate_hz / c});
      max_lag = std::max(max_lag, d * cfg.sample_rate_hz / c);
    }
  diffuse_weighting_ = cfg.diffuse_weighting;
  diffuse_coherence_.assign(pairs_.size() * bins_, 0.0f);
  for (std::size_t p = 0; p < pairs_.size(); ++p)
    for (std::size_t b = 0; b < bins_; ++b) {
      // spherically diffuse field: sinc(k d), k the wavenumber, d the pair's distance
      const double kd = 2.0 * 3.14159265358979323846 * static_cast<double>(bin_lo_ + b) *
                        cfg.sample_rate_hz / static_cast<double>(n) *
                        (pairs_[p].max_lag_samples / cfg.sample_rate_hz);
      diffuse_coherence_[p * bins_ + b] = static_cast<float>(kd > 1e-9 ? std::sin(kd) / kd : 1.0);
    }
  inv_norm_.assign(pairs_.size(), 0.0f);
  bin_weight_.assign(bins_, 0.0f);
  // The lag buffers must hold every delay the array can produce (and CLEAN's beam pattern twice
  // that) without wrapping round the inverse FFT: the front end refuses wider arrays
  // (max_aperture_m()), so this only guards against a caller that skipped it.
  half_ = static_cast<std::size_t>(std::ceil(max_lag)) + 4;
  const std::size_t needed =
      with_psf_ ? static_cast<std::size_t>(std::ceil(2.0 * max_lag)) + 4 : half_;
  if (needed > n / 2 - 1)
    throw std::invalid_argument("the array's delays (" + std::to_string(max_lag) +
                                " samples) do not fit frames of " + std::to_string(n) + " samples");
  width_ = 2 * half_ + 1;
  live_.assign(pairs_.size(), false);
  phat_.assign(pairs_.size() * bins_, {});
  lags_.assign(pairs_.size() * width_, 0.0f);
  if (with_psf_) {
    psf_half_ = needed;
    psf_width_ = 2 * psf_half_ + 1;
    psf_.assign(pairs_.size() * psf_width_, 0.0f);
  }
  std::lock_guard lock(fftw_planner_mutex());
  plan_.reset(fftwf_plan_dft_c2r_1d(static_cast<int>(n), spec_.data(), time_.data(),
                                    FFTW_ESTIMATE | FFTW_DESTROY_INPUT));
}

double PairCorrelator::compute(const Covariance& cov) noexcept {
  double wsum = 0;
  for (std::size_t b = 0; b < bins_; ++b) wsum += static_cast<double>(cov.weight[b]);
  live_count_ = 0;
  if (wsum <= 0) return 0;
  // Beyond a coherent-to-diffuse ratio of 20 dB a bin is as good as clean: the cap keeps a few
  // near-perfect bins (whose estimated ratio is the least certain) from outweighing the rest.
  constexpr float kMaxCdr = 100;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const MicPair& mp = pairs_[p];
    live_[p] = cov.live[mp.i] && cov.live[mp.j];
    if (!live_[p]) continue;
    const std::complex<float>* r = cov.r.data() + cov.pair_offset(mp.i, mp.j);
    const std::complex<float>* rii = cov.r.data() + cov.pair_offset(mp.i, mp.i);
    const std::complex<float>* rjj = cov.r.data() + cov.pair_offset(mp.j, mp.j);
    const float* gn = diffuse_coherence_.data() + p * bins_;
    std::complex<float>* g = phat_.data() + p * bins_;
    float* w = bin_weight_.data();
    // Pass 1, the weights (branch-free, so the compiler can vectorise it).
    const float diffuse = diffuse_weighting_ ? 1.0f : 0.0f;
    for (std::size_t b = 0; b < bins_; ++b) {
      const float rr = r[b].real(), ri = r[b].imag();
      const float inv = 1.0f / std::sqrt(std::max(rii[b].real() * rjj[b].real(), 1e-30f));
      const float cdr = std::min(kMaxCdr, coherent_to_diffuse(rr * inv, ri * inv, gn[b]));
      const float ml = cdr * cdr / (1.0f + 2.0f * cdr);  // Knapp and Carter's, SNR = CDR
      const float bin_weight = cov.weight[b];            // loaded unconditionally: no branch
      const float wb = rr * rr + ri * ri > 1e-30f ? bin_weight : 0.0f;
      w[b] = wb * (diffuse * ml + (1.0f - diffuse));
    }
    // Pass 2, PHAT times the weights (the c2r transform destroys its input: zero it each time).
    for (std::size_t k = 0; k <= n_ / 2; ++k) spec_[k][0] = spec_[k][1] = 0.0f;
    double pair_wsum = 0;
    for (std::size_t b = 0; b < bins_; ++b) {
      const float mag = std::sqrt(std::norm(r[b]));
      pair_wsum += static_cast<double>(w[b]);
      const float scale = w[b] / std::max(mag, 1e-30f);  // 0 where the weight is
      g[b] = r[b] * scale;
      spec_[bin_lo_ + b][0] = g[b].real();
      spec_[bin_lo_ + b][1] = g[b].imag();
    }
    if (!(pair_wsum > 0)) {
      live_[p] = false;
      continue;
    }
    ++live_count_;
    inv_norm_[p] = static_cast<float>(1.0 / (2.0 * pair_wsum));
    const auto psf_scale = static_cast<float>(pair_wsum / wsum);  // so psf_at() is 1 at 0
    plan_.execute();
    float* out = lags_.data() + p * width_ + half_;
    const long hw = static_cast<long>(half_);
    const long nn = static_cast<long>(n_);
    for (long l = -hw; l <= hw; ++l) out[l] = time_[static_cast<std::size_t>((l + nn) % nn)];
    if (with_psf_) {
      for (std::size_t k = 0; k <= n_ / 2; ++k) spec_[k][0] = spec_[k][1] = 0.0f;
      for (std::size_t b = 0; b < bins_; ++b) spec_[bin_lo_ + b][0] = cov.weight[b] * psf_scale;
      plan_.execute();
      float* ps = psf_.data() + p * psf_width_ + psf_half_;
      const long ph = static_cast<long>(psf_half_);
      for (long l = -ph; l <= ph; ++l) ps[l] = time_[static_cast<std::size_t>((l + nn) % nn)];
    }
  }
  return live_count_ > 0 ? wsum : 0.0;
}

double PairCorrelator::exact(std::size_t p, double tau_s, const Covariance& cov) const noexcept {
  // sum_b Re(G_b e^{j w_b tau}) with a phasor recurrence; normalised like at().
  const std::complex<float>* g = phat_.data() + p * bins_;
  const double w0 = cov.omega(0);
  const double dw = cov.omega(1) - w0;
  std::complex<float> ph(static_cast<float>(std::cos(w0 * tau_s)),
                         static_cast<float>(std::sin(w0 * tau_s)));
  const std::complex<float> step(static_cast<float>(std::cos(dw * tau_s)),
                                 static_cast<float>(std::sin(dw * tau_s)));
  float acc = 0;
  for (std::size_t b = 0; b < bins_; ++b) {
    acc += g[b].real() * ph.real() - g[b].imag() * ph.imag();
    ph *= step;
  }
  return 2.0 * static_cast<double>(acc) * static_cast<double>(inv_norm_[p]);
}

}  // namespace argonaut::direction::detail
