// The whole channel: emitters -> (drift, placement, room or free field) -> mix -> noise -> clip ->
// quantise.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "argonaut/audio/channel_sim.hpp"
#include "argonaut/audio/resample.hpp"
#include "dsp.hpp"

namespace argonaut::audio {

Buffer simulate(const ChannelConfig& config, std::span<const Emitter> emitters) {
  const double fs = config.output_rate_hz;
  if (!(fs > 0)) throw std::invalid_argument("simulate: output_rate_hz must be > 0");
  if (config.mics.empty()) throw std::invalid_argument("simulate: no microphones");
  if (!(config.lead_in_s >= 0) || !(config.lead_out_s >= 0))
    throw std::invalid_argument("simulate: lead_in_s and lead_out_s must be >= 0");
  if (config.snr_db && emitters.empty())
    throw std::invalid_argument("simulate: snr_db needs emitter 0 as the reference");

  // Free field: the same propagation model (1/r gain, r/c delay) without walls.
  RoomConfig free_field;
  free_field.rt60_s = 0;
  const ShoeboxRoom room(config.room ? *config.room : free_field);

  Buffer out(config.mics.size(), 0, fs);
  double reference_power = 0;
  for (std::size_t e = 0; e < emitters.size(); ++e) {
    const Emitter& em = emitters[e];
    if (em.signal.channels() != 1)
      throw std::invalid_argument("simulate: emitter " + std::to_string(e) + " is not mono");
    if (!(em.start_s >= 0))
      throw std::invalid_argument("simulate: emitter " + std::to_string(e) + " starts before 0");
    Buffer sig = em.signal.sample_rate_hz == fs ? em.signal : resample(em.signal, fs);
    if (e == 0) reference_power = active_power(sig.channel[0], fs) * em.gain * em.gain;
    if (em.clock_drift != 0) sig = apply_clock_drift(sig, em.clock_drift);
    const Buffer heard = em.path.empty() ? room.render(sig, em.position_m, config.mics)
                                         : room.render_moving(sig, em.path, config.mics);
    const auto offset =
        static_cast<std::size_t>(std::llround((config.lead_in_s + em.start_s) * fs));
    mix_into(out, heard, offset, em.gain);
  }
  const auto total = out.frames() + static_cast<std::size_t>(std::llround(config.lead_out_s * fs));
  if (emitters.empty())
    out = Buffer(
        config.mics.size(),
        static_cast<std::size_t>(std::llround((config.lead_in_s + config.lead_out_s) * fs)), fs);
  else
    for (auto& c : out.channel) c.resize(total, 0.0f);

  if (config.snr_db) {
    const double variance = noise_variance_for_snr(reference_power, *config.snr_db);
    add_noise(out, variance, config.noise_colour, detail::mix_seed(config.seed, 1));
  }
  if (config.clip_db_below_peak) clip_below_peak(out, *config.clip_db_below_peak);
  if (config.quantise_bits) quantise(out, *config.quantise_bits);
  return out;
}

}  // namespace argonaut::audio
