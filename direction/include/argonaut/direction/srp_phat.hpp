// SRP-PHAT: steered response power with the phase transform, the default estimator.
//
// Per estimate: the PHAT-weighted cross-correlation of every microphone pair is computed with
// one inverse FFT per pair (GCC-PHAT); the steered response at each azimuth of a coarse grid is
// the sum of those correlations at the pair delays the azimuth implies (cubic interpolation);
// the best peaks (up to max_sources, with suppression) are then refined off the grid by two
// rounds of parabolic steps on the interpolated steered response. Cost per hop: mics r2c FFTs
// (front end), pairs c2r FFTs, pairs * (grid_points + 7 per source) interpolations. A linear array
// (a pair) searches one side of its axis and marks bearings mirrored.
//
// Peak statistic (Doa::quality): the normalised steered response at the peak, the mean over
// pairs and bins of cos(phase error), in [-1, 1]; 1 for a clean plane wave.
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
