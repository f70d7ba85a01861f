// Helpers shared by the phoneme subcommands.
#pragma once

#include <string>
#include <vector>

#include <argonaut/phonemes.hpp>

#include "command.hpp"

namespace argonaut::tools {

/// The profile named by --profile P and --alphabet A, unchecked (resolve_profile() checks it).
inline phonemes::Profile profile_of_options(const std::string& profile,
                                            const std::string& alphabet) {
  if (alphabet.empty()) return phonemes::profile_by_name(profile.empty() ? "default" : profile);
  std::string base = profile.empty() ? "letters" : profile;
  if (base.rfind("letters", 0) != 0)
    throw std::invalid_argument("--alphabet selects letter mode; profile '" + base + "' is coded");
  const auto colon = base.find(':');
  if (colon != std::string::npos) base = base.substr(0, colon);
  const auto at = base.find('@');
  std::string channel = at == std::string::npos ? "" : base.substr(at);
  if (at != std::string::npos) base = base.substr(0, at);
  return phonemes::profile_by_name(base + channel + ":" + alphabet);
}

/// The profile for --profile P and --alphabet A: an alphabet selects letter mode. The alphabet
/// (a built-in name or a phoneme-set file) is loaded here, so that a bad one is a usage error
/// in every command, not a failure of each input.
/// @throws UsageError for unknown names, a coded profile with an alphabet, a bad alphabet.
inline phonemes::Profile resolve_profile(const std::string& profile, const std::string& alphabet) {
  try {
    phonemes::Profile p = profile_of_options(profile, alphabet);
    p.validate();
    if (p.mode == phonemes::Mode::letters) (void)phonemes::phoneme_set(p);
    return p;
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }
}

}  // namespace argonaut::tools
