// SRP-PHAT: steered response power with the phase transform, the default estimator.
//
// Per estimate: the PHAT-weighted cross-correlation of every microphone pair is computed with
// one inverse FFT per pair (GCC-PHAT), from the front end's covariance, whose frames are
// weighted per bin by their onset share (EstimatorConfig::onset_decay_s: direct-path emphasis);
// each pair's bins are weighted by Knapp and Carter's ML weight of the pair's coherent-to-
// diffuse ratio (EstimatorConfig::diffuse_weighting). The steered response at each azimuth of a
// coarse grid is the mean of those correlations at the pair delays the azimuth implies (cubic
// interpolation); the best peak is refined off the grid by two rounds of parabolic steps on the
// interpolated steered response. With max_sources > 1, each found source's beam pattern is
// subtracted (CLEAN) before the next peak is sought, and that peak is refined on the residual.
// Cost per hop: mics r2c FFTs (front end), pairs c2r FFTs (twice with max_sources > 1), pairs *
// (grid_points + 7 per source) interpolations (and grid_points more per further source). A
// linear array (a pair) searches one side of its axis and marks bearings mirrored.
//
// Peak statistic (Doa::quality): the normalised steered response at the peak, the weighted mean
// over pairs and bins of cos(phase error), in [-1, 1]; 1 for a clean plane wave (for a further
// source: its height in the residual).
#pragma once

#include <memory>

#include "argonaut/direction/estimator.hpp"

namespace argonaut::direction {

class SrpPhat final : public Estimator {
 public:
  /// @throws std::invalid_argument for a bad configuration.
  explicit SrpPhat(const ArrayGeometry& geometry, const EstimatorConfig& config = {});
  ~SrpPhat() override;
  [[nodiscard]] std::string_view name() const noexcept override { return "SRP-PHAT"; }

 private:
  std::size_t estimate(const detail::Covariance& cov, std::span<Doa> out) noexcept override;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace argonaut::direction
