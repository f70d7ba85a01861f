#include "argonaut/phonemes/profile.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace argonaut::phonemes {

unsigned Profile::bits_per_symbol() const noexcept {
  unsigned bits = 0;
  while ((std::size_t{1} << (bits + 1)) <= tones_per_symbol) ++bits;
  return bits;
}

double Profile::min_sample_rate_hz() const noexcept {
  // 3 % above the band for clock drift and Doppler; 0.46 of the rate keeps clear of the
  // resampler's transition band below Nyquist.
  return band_high_hz() * 1.03 / 0.46;
}

void Profile::validate() const {
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument("profile '" + name + "': " + what);
  };
  if (!(internal_rate_hz >= 4000)) fail("internal_rate_hz must be >= 4000");
  if (symbol_samples < 32 || symbol_samples > 16384) fail("symbol_samples must be in [32, 16384]");
  if (tone_count < 2 || tone_count > 1024) fail("tone_count must be in [2, 1024]");
  if (base_tone < 1) fail("base_tone must be >= 1");
  if (band_high_hz() * 1.03 > 0.46 * internal_rate_hz) fail("band does not fit internal rate");
  if (preamble.size() < 4) fail("preamble needs at least 4 symbols");
  for (auto t : preamble)
    if (t >= tone_count) fail("preamble tone " + std::to_string(t) + " is off the grid");
  if (mode == Mode::coded) {
    if (tones_per_symbol < 2 || (tones_per_symbol & (tones_per_symbol - 1)) != 0)
      fail("tones_per_symbol must be a power of 2 >= 2");
    if (tone_count % tones_per_symbol != 0)
      fail("tone_count must be a multiple of tones_per_symbol");
    if (subbands() > 1 && std::gcd(hop_step, subbands()) != 1)
      fail("hop_step must be coprime with the number of sub-bands");
    if (rs_parity_bytes > 32 || rs_parity_bytes % 2 != 0)
      fail("rs_parity_bytes must be even, <= 32");
    if (max_payload_bytes < 1 || max_payload_bytes > 255 - rs_parity_bytes - 3)
      fail("max_payload_bytes out of range");
  } else {
    if (fragments_per_phoneme < 1 || fragments_per_phoneme > 8)
      fail("fragments_per_phoneme must be in [1, 8]");
    if (tone_count < 16) fail("letters mode needs at least 16 tones");
    if (max_payload_bytes < 1 || max_payload_bytes > 255) fail("max letters out of range");
  }
  if (!(ramp_s >= 0) || ramp_s * 2 > symbol_duration_s()) fail("ramp_s too long for a symbol");
  if (!(amplitude > 0 && amplitude <= 1)) fail("amplitude must be in (0, 1]");
}

namespace {

Profile default_profile() {
  Profile p;
  p.name = "default";
  p.mode = Mode::coded;
  p.internal_rate_hz = 16000;
  p.symbol_samples = 184;  // 11.5 ms, 87.0 Hz spacing
  p.base_tone = 8;         // 696 Hz .. 6.17 kHz: needs 14 kHz input
  p.tone_count = 64;
  p.tones_per_symbol = 8;  // 8 sub-bands of 8 tones; a sub-band recurs every 92 ms
  p.hop_step = 3;
  p.preamble = {3, 41, 17, 59, 28, 8, 50, 35, 12, 62};
  p.inner_code = InnerCode::conv_r12_k7;  // rate 1/2: rooms cost whole symbols
  p.rs_parity_bytes = 2;
  p.max_payload_bytes = 48;  // longer texts go in several frames (argonaut say splits them)
  return p;
}

Profile robust_profile() {
  Profile p;
  p.name = "robust";
  p.mode = Mode::coded;
  p.internal_rate_hz = 16000;
  p.symbol_samples = 1200;  // 75 ms, 13.3 Hz spacing
  p.base_tone = 38;         // 507 Hz .. 3.05 kHz: fits 8 kHz input
  p.tone_count = 192;
  p.tones_per_symbol = 64;  // 64-FSK on 3 sub-bands; a sub-band recurs every 225 ms
  p.hop_step = 1;
  p.preamble = {5, 150, 70, 185, 40, 120, 95, 170};
  p.inner_code = InnerCode::conv_r12_k9;
  p.rs_parity_bytes = 2;
  p.max_payload_bytes = 64;
  return p;
}

Profile letters_profile() {
  Profile p;
  p.name = "letters";
  p.mode = Mode::letters;
  p.internal_rate_hz = 16000;
  p.symbol_samples = 320;  // 20 ms fragments, 50 Hz spacing
  p.base_tone = 16;        // 800 Hz .. 2.35 kHz
  p.tone_count = 32;
  p.fragments_per_phoneme = 3;
  p.guard_samples = 0;
  p.preamble = {2, 27, 12, 31, 7, 22, 17, 0};
  p.max_payload_bytes = 64;
  p.alphabet = "latin";
  return p;
}

// Moves a profile's band up by `channel` band widths (plus a guard of 1/8 band), raising the
// internal rate (keeping the tone spacing) until the band fits.
Profile on_channel(Profile p, std::size_t channel) {
  if (channel == 0) return p;
  const double spacing = p.tone_spacing_hz();
  p.base_tone += channel * (p.tone_count + p.tone_count / 8);
  for (double rate : {16000.0, 24000.0, 32000.0, 48000.0, 96000.0}) {
    const double samples = rate / spacing;
    if (std::abs(samples - std::round(samples)) > 1e-9) continue;
    p.internal_rate_hz = rate;
    p.symbol_samples = static_cast<std::size_t>(std::lround(samples));
    if (p.band_high_hz() * 1.03 <= 0.46 * rate) break;
  }
  p.name += "@" + std::to_string(channel);
  return p;
}

}  // namespace

std::vector<std::string> profile_names() {
  return {"default", "robust", "letters"};
}

Profile profile_by_name(std::string_view full_name) {
  std::string_view name = full_name;
  std::string alphabet;
  std::size_t channel = 0;
  if (auto colon = name.find(':'); colon != std::string_view::npos) {
    alphabet = std::string(name.substr(colon + 1));
    name = name.substr(0, colon);
  }
  if (auto at = name.find('@'); at != std::string_view::npos) {
    const std::string digits(name.substr(at + 1));
    if (digits.size() != 1 || digits[0] < '0' || digits[0] > '3')
      throw std::invalid_argument("profile channel must be @0..@3, got '" + std::string(full_name) +
                                  "'");
    channel = static_cast<std::size_t>(digits[0] - '0');
    name = name.substr(0, at);
  }
  Profile p;
  if (name == "default")
    p = default_profile();
  else if (name == "robust")
    p = robust_profile();
  else if (name == "letters")
    p = letters_profile();
  else
    throw std::invalid_argument("unknown profile '" + std::string(full_name) +
                                "' (known: default, robust, letters; add @1..@3 for another band, "
                                "letters:<alphabet or file> for another alphabet)");
  if (!alphabet.empty()) {
    if (p.mode != Mode::letters)
      throw std::invalid_argument("only letters profiles take an alphabet: '" +
                                  std::string(full_name) + "'");
    p.alphabet = alphabet;
    p.name += ":" + alphabet;
  }
  p = on_channel(std::move(p), channel);
  p.validate();
  return p;
}

namespace {

std::size_t largest_prime_at_most(std::size_t n) {
  auto is_prime = [](std::size_t k) {
    if (k < 2) return false;
    for (std::size_t d = 2; d * d <= k; ++d)
      if (k % d == 0) return false;
    return true;
  };
  while (n > 2 && !is_prime(n)) --n;
  return n;
}

// A code over GF(q) (q prime, q <= tone_count): for alphabets of at most q letters every two
// phonemes differ in all F fragments (distance F); up to q^2 letters they differ in at least
// F - 1. Position p adds its own shift so that the same digit lands on different tones.
std::vector<std::vector<std::uint16_t>> design_phonemes(std::size_t letters, std::size_t fragments,
                                                        std::size_t tone_count) {
  const std::size_t q = largest_prime_at_most(tone_count);
  static constexpr std::size_t kMultiplier[] = {1, 3, 7, 11, 13, 17, 19, 23};
  static constexpr std::size_t kShift[] = {0, 11, 23, 5, 17, 29, 2, 14};
  if (letters > q * q || (fragments == 1 && letters > q))
    throw std::invalid_argument("alphabet of " + std::to_string(letters) +
                                " letters is too large for the tone grid");
  std::vector<std::vector<std::uint16_t>> out(letters, std::vector<std::uint16_t>(fragments));
  for (std::size_t a = 0; a < letters; ++a) {
    for (std::size_t p = 0; p < fragments; ++p) {
      std::size_t digit;
      if (letters <= q) {
        digit = (a * (kMultiplier[p] % q == 0 ? 1 : kMultiplier[p])) % q;
      } else {
        const std::size_t u = a % q, v = a / q;
        digit = p == 0 ? u : p == 1 ? v : (u + (p - 1) * v) % q;
      }
      out[a][p] = static_cast<std::uint16_t>((digit + kShift[p]) % q);
    }
  }
  return out;
}

}  // namespace

PhonemeSet parse_phoneme_set(std::string_view text, const Profile& profile, std::string_view name) {
  PhonemeSet set;
  set.alphabet.name = std::string(name);
  std::istringstream in{std::string(text)};
  std::string line;
  std::size_t line_no = 0;
  std::size_t fragments = 0;
  bool any_tones = false, all_tones = true;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string letter;
    fields >> letter;
    if (letter.empty()) continue;
    if (letter == "<space>") letter = " ";
    auto where = [&] { return std::string(name) + ":" + std::to_string(line_no) + ": "; };
    try {
      if (utf8_code_points(letter).empty()) throw std::invalid_argument("empty letter");
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where() + e.what());
    }
    if (set.alphabet.index_of(letter))
      throw std::invalid_argument(where() + "letter '" + letter + "' appears twice");
    std::vector<std::uint16_t> tones;
    std::string token;
    while (fields >> token) {
      std::size_t used = 0;
      unsigned long value = 0;
      try {
        value = std::stoul(token, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != token.size() || value >= profile.tone_count)
        throw std::invalid_argument(where() + "tone '" + token + "' is not an index in [0, " +
                                    std::to_string(profile.tone_count) + ")");
      tones.push_back(static_cast<std::uint16_t>(value));
    }
    if (!tones.empty()) {
      if (fragments == 0) fragments = tones.size();
      if (tones.size() != fragments || fragments > 8)
        throw std::invalid_argument(where() +
                                    "every phoneme needs the same number (<= 8) of tones");
      any_tones = true;
    } else {
      all_tones = false;
    }
    set.alphabet.letters.push_back(letter);
    set.phonemes.push_back(std::move(tones));
    if (set.alphabet.letters.size() > 1024)
      throw std::invalid_argument(where() + "more than 1024 letters");
  }
  if (set.alphabet.letters.size() < 2)
    throw std::invalid_argument(std::string(name) + ": an alphabet needs at least 2 letters");
  if (any_tones && !all_tones)
    throw std::invalid_argument(std::string(name) + ": give tones for every letter or for none");
  if (!any_tones) {
    set.phonemes =
        design_phonemes(set.alphabet.size(), profile.fragments_per_phoneme, profile.tone_count);
  } else {
    for (std::size_t i = 0; i < set.phonemes.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (set.phonemes[i] == set.phonemes[j])
          throw std::invalid_argument(std::string(name) + ": letters '" + set.alphabet.letters[j] +
                                      "' and '" + set.alphabet.letters[i] + "' share a phoneme");
  }
  return set;
}

PhonemeSet phoneme_set(const Profile& profile) {
  if (profile.mode != Mode::letters)
    throw std::invalid_argument("profile '" + profile.name + "' is not a letters profile");
  const auto names = builtin_alphabet_names();
  if (std::find(names.begin(), names.end(), profile.alphabet) != names.end()) {
    PhonemeSet set;
    set.alphabet = builtin_alphabet(profile.alphabet);
    set.phonemes =
        design_phonemes(set.alphabet.size(), profile.fragments_per_phoneme, profile.tone_count);
    return set;
  }
  std::ifstream file(profile.alphabet, std::ios::binary);
  if (!file)
    throw std::invalid_argument(
        "alphabet '" + profile.alphabet +
        "' is neither built in (binary, hex, latin, russian) nor a readable file");
  std::stringstream content;
  content << file.rdbuf();
  return parse_phoneme_set(content.str(), profile, profile.alphabet);
}

std::vector<Fragment> fragments_of(const Profile& profile, const PhonemeSet& set,
                                   std::size_t letter) {
  std::vector<Fragment> out;
  if (letter >= set.phonemes.size()) return out;
  for (auto tone : set.phonemes[letter])
    out.push_back({profile.amplitude, profile.tone_hz(tone), profile.symbol_duration_s()});
  return out;
}

}  // namespace argonaut::phonemes
