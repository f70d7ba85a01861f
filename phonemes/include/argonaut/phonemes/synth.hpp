// Synthesis: messages to sound, exactly reproducible at any sample rate.
#pragma once

#include "argonaut/audio/block.hpp"
#include "argonaut/phonemes/frame.hpp"

namespace argonaut::phonemes {

/// The waveform of `message` at `sample_rate_hz` (mono, peak profile.amplitude). Each fragment
/// is a tone with raised-cosine ramps at both ends, so there are no clicks. Deterministic.
/// @throws std::invalid_argument if the band does not fit below the rate's Nyquist frequency.
[[nodiscard]] audio::Buffer synthesize(const Profile& profile, const Message& message,
                                       double sample_rate_hz);

/// The number of samples synthesize(profile, message, sample_rate_hz) returns, without
/// synthesising (for writers that announce their length up front).
[[nodiscard]] std::size_t synthesized_frames(const Profile& profile, const Message& message,
                                             double sample_rate_hz);

/// The waveform of explicit channel symbols (tone indices), for tests and tools.
[[nodiscard]] audio::Buffer synthesize_symbols(const Profile& profile,
                                               std::span<const std::uint16_t> symbols,
                                               double sample_rate_hz);

}  // namespace argonaut::phonemes
