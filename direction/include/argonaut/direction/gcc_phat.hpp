// GCC-PHAT: time differences of arrival per microphone pair, then a direction.
//
// Per estimate each pair's PHAT-weighted cross-correlation (one inverse FFT) is searched for its
// peak within the physically possible lags and interpolated (parabola through the three samples
// around the peak). The bearing then follows:
//  - a pair (or any linear array): the angle to the axis is acos(-c tau / d); the two solutions,
//    one on each side of the axis, cannot be told apart. The bearing on the reported side (see
//    ArrayGeometry::on_reported_side) is returned with Doa::mirrored = true. A pair reports up to
//    max_sources correlation peaks.
//  - otherwise: the least-squares direction from all pairs' delays (one source).
// Doa::quality is the normalised steered response at that bearing, as in SrpPhat.
#pragma once

#include <memory>

#include "argonaut/direction/estimator.hpp"

namespace argonaut::direction {

class GccPhat final : public Estimator {
 public:
  /// @throws std::invalid_argument for a bad configuration.
  explicit GccPhat(const ArrayGeometry& geometry, const EstimatorConfig& config = {});
  ~GccPhat() override;
  [[nodiscard]] std::string_view name() const noexcept override { return "GCC-PHAT"; }

  /// The delays t_i - t_j (seconds) of the last estimate, one per pair in the order
  /// (0,1), (0,2), ..., (1,2), ...; NaN for a pair with a dead microphone.
  [[nodiscard]] std::span<const double> tdoas_s() const noexcept;

 private:
  std::size_t estimate(const detail::Covariance& cov, std::span<Doa> out) noexcept override;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace argonaut::direction
