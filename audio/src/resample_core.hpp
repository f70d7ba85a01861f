// Private helpers shared by resample.cpp and the channel simulator.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace argonaut::audio::detail {

/// Upper bound on how many samples the Resampler may deliver beyond ceil(n * ratio).
std::size_t resampler_burst_bound(double ratio);

/// Resamples a whole mono signal (process + flush), returning exactly out_frames samples
/// (zero-padded or cut), aligned so output sample k is input time k / out_rate.
std::vector<float> resample_mono(std::span<const float> in, double in_rate, double out_rate,
                                 std::size_t out_frames);

}  // namespace argonaut::audio::detail
