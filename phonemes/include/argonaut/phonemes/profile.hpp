// Profiles: named presets shared by sender and receiver (ggwave's protocol table). A profile
// fixes the tone grid, the symbol (fragment) timing, the mode and the coding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "argonaut/phonemes/alphabet.hpp"

namespace argonaut::phonemes {

enum class Mode : std::uint8_t {
  coded,    ///< bytes, M-FSK on hopping sub-bands, convolutional code + Reed-Solomon
  letters,  ///< the paper's letter mode: one phoneme (a sequence of fragments) per letter
};

enum class InnerCode : std::uint8_t {
  conv_r12_k7,  ///< libfec viterbi27, rate 1/2
  conv_r23_k7,  ///< viterbi27 punctured to rate 2/3 (pattern 11 10)
  conv_r13_k9,  ///< libfec viterbi39, rate 1/3
  conv_r12_k9,  ///< libfec viterbi29, rate 1/2, constraint length 9
};

/// A fragment of the paper (section 6): one tone with amplitude, frequency and duration.
struct Fragment {
  float amplitude = 1;  ///< relative, (0, 1]
  double frequency_hz = 0;
  double duration_s = 0;
};

/// The phoneme of each letter: an ordered sequence of tone indices on the profile's grid.
struct PhonemeSet {
  Alphabet alphabet;
  std::vector<std::vector<std::uint16_t>> phonemes;  ///< phonemes[letter][fragment] = tone
};

struct Profile {
  std::string name;
  Mode mode = Mode::coded;
  /// The receiver works at this rate internally; the sender can write any rate.
  double internal_rate_hz = 16000;
  /// Samples per symbol (fragment) at internal_rate_hz; tone spacing = rate / symbol_samples,
  /// so tones are orthogonal over a symbol.
  std::size_t symbol_samples = 240;
  std::size_t base_tone = 10;   ///< tone k sits at (base_tone + k) * spacing
  std::size_t tone_count = 64;  ///< tones on the grid
  /// coded: M of M-FSK (a power of 2); the grid splits into tone_count / M hopping sub-bands.
  std::size_t tones_per_symbol = 8;
  std::size_t hop_step = 3;  ///< coded: sub-band of symbol i is (i * hop_step) mod sub-bands
  std::vector<std::uint16_t> preamble;  ///< tone indices of the sync preamble
  InnerCode inner_code = InnerCode::conv_r23_k7;
  std::size_t rs_parity_bytes = 2;  ///< outer Reed-Solomon parity (GF(256), libfec)
  std::size_t max_payload_bytes = 64;
  // letters mode
  std::size_t fragments_per_phoneme = 3;
  std::size_t guard_samples = 0;  ///< silence after each phoneme
  std::string alphabet = "latin";
  // synthesis
  double ramp_s = 0.0015;  ///< raised-cosine ramp at each end of a fragment (no clicks)
  float amplitude = 0.7f;  ///< peak amplitude of the waveform, full scale 1

  [[nodiscard]] double tone_spacing_hz() const noexcept {
    return internal_rate_hz / static_cast<double>(symbol_samples);
  }
  [[nodiscard]] double symbol_duration_s() const noexcept { return 1.0 / tone_spacing_hz(); }
  [[nodiscard]] double tone_hz(std::size_t k) const noexcept {
    return static_cast<double>(base_tone + k) * tone_spacing_hz();
  }
  [[nodiscard]] double band_low_hz() const noexcept { return tone_hz(0) - 0.5 * tone_spacing_hz(); }
  [[nodiscard]] double band_high_hz() const noexcept {
    return tone_hz(tone_count - 1) + 0.5 * tone_spacing_hz();
  }
  [[nodiscard]] std::size_t subbands() const noexcept { return tone_count / tones_per_symbol; }
  [[nodiscard]] unsigned bits_per_symbol() const noexcept;
  /// The lowest input/output sample rate at which the band (with 3 % drift room) fits.
  [[nodiscard]] double min_sample_rate_hz() const noexcept;
  /// @throws std::invalid_argument naming the first inconsistent parameter.
  void validate() const;
};

/// "default", "robust", "letters", each optionally with a channel suffix "@N" (N = 0..3) that
/// moves the band up by N band widths so several robots can talk at once. A letters profile may
/// name its alphabet after a colon: "letters:russian", "letters:/path/to/set.txt".
/// @throws std::invalid_argument listing the known names.
[[nodiscard]] Profile profile_by_name(std::string_view name);
[[nodiscard]] std::vector<std::string> profile_names();

/// The phoneme set of a letters profile: designed for its alphabet (a code over the tone grid
/// with distance fragments_per_phoneme where the alphabet is small enough, else 2), or loaded
/// from a file (see docs/PHONEMES.md: one letter per line, optionally followed by its tones).
[[nodiscard]] PhonemeSet phoneme_set(const Profile& profile);
/// Parses a phoneme-set file's text. @throws std::invalid_argument with the line number.
[[nodiscard]] PhonemeSet parse_phoneme_set(std::string_view text, const Profile& profile,
                                           std::string_view name);

/// The fragments that make up one letter's phoneme, for listing and plotting.
[[nodiscard]] std::vector<Fragment> fragments_of(const Profile& profile, const PhonemeSet& set,
                                                 std::size_t letter);

}  // namespace argonaut::phonemes
