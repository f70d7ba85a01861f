#include <stdexcept>
#include <string>

#include "argonaut/direction/estimator.hpp"
#include "argonaut/direction/gcc_phat.hpp"
#include "argonaut/direction/music.hpp"
#include "argonaut/direction/srp_phat.hpp"

namespace argonaut::direction {

std::unique_ptr<Estimator> make_estimator(std::string_view name, const ArrayGeometry& geometry,
                                          const EstimatorConfig& config) {
  if (name == "SRP" || name == "SRP-PHAT" || name == "srp")
    return std::make_unique<SrpPhat>(geometry, config);
  if (name == "GCC" || name == "GCC-PHAT" || name == "gcc")
    return std::make_unique<GccPhat>(geometry, config);
  if (name == "MUSIC" || name == "music")
    return std::make_unique<Music>(geometry, config, MusicOptions{.normalise = false});
  if (name == "NormMUSIC" || name == "normmusic")
    return std::make_unique<Music>(geometry, config, MusicOptions{.normalise = true});
  throw std::invalid_argument("unknown estimator \"" + std::string(name) +
                              "\" (SRP-PHAT, GCC-PHAT, MUSIC, NormMUSIC)");
}

}  // namespace argonaut::direction
