// MUSIC (multiple signal classification) over the spatial covariance, with Eigen.
//
// For every used frequency bin the covariance of the live microphones (an Eigen matrix of
// fixed maximum size kMaxMics, so no allocation) is eigendecomposed; the pseudo-spectrum
// 1 / (|a|^2 - |E_s^H a|^2) (E_s the signal subspace, dimension signal_dimension) is evaluated on
// the azimuth grid and summed over bins:
//  - wideband: all bins of the band. NormMUSIC (MusicOptions::normalise, the default) scales
//    each bin's pseudo-spectrum to a maximum of 1 before summing (Salvati et al. 2014, as
//    pyroomacoustics' NormMUSIC), so no single bin dominates;
//  - narrowband: only the bins at MusicOptions::tones_hz (the phoneme tones), or at the tones of
//    a locate() Band.
// Peaks are picked with suppression and refined by a parabola through the grid values.
// Doa::quality is the normalised (NormMUSIC) spectrum at the peak divided by the number of bins
// used: 1 when every bin agrees.
//
// Cost per estimate: bins * (an M x M Hermitian eigendecomposition + grid_points * M *
// (1 + signal_dimension) complex multiply-adds): much slower than SrpPhat (see docs/DIRECTION.md).
#pragma once

#include <memory>
#include <vector>

#include "argonaut/direction/estimator.hpp"

namespace argonaut::direction {

struct MusicOptions {
  bool normalise = true;          ///< NormMUSIC frequency normalisation
  std::vector<float> tones_hz{};  ///< non-empty: narrowband MUSIC at these tones only
};

class Music final : public Estimator {
 public:
  /// @throws std::invalid_argument for a bad configuration.
  Music(const ArrayGeometry& geometry, const EstimatorConfig& config = {},
        const MusicOptions& options = {});
  ~Music() override;
  [[nodiscard]] std::string_view name() const noexcept override;

 private:
  std::size_t estimate(const detail::Covariance& cov, std::span<Doa> out) noexcept override;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace argonaut::direction
