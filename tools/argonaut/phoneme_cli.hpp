// Helpers shared by the phoneme subcommands.
#pragma once

#include <string>
#include <vector>

#include <argonaut/phonemes.hpp>

namespace argonaut::tools {

/// The profile for --profile P and --alphabet A: an alphabet selects letter mode.
/// @throws std::invalid_argument for unknown names or a coded profile with an alphabet.
inline phonemes::Profile resolve_profile(const std::string& profile, const std::string& alphabet) {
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

}  // namespace argonaut::tools
