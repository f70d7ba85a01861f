#include "argonaut/phonemes/synth.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "frame_layout.hpp"

namespace argonaut::phonemes {

namespace {

std::size_t rendered_frames(const Profile& p, std::span<const std::uint16_t> symbols,
                            const FrameShape& shape, std::size_t fragments, double rate_hz) {
  const double n_internal = static_cast<double>(p.symbol_samples);
  const std::size_t last_start =
      symbols.empty() ? 0 : detail::symbol_start_samples(p, shape, fragments, symbols.size() - 1);
  const double duration_s =
      (static_cast<double>(last_start) + (symbols.empty() ? 0 : n_internal)) / p.internal_rate_hz;
  return static_cast<std::size_t>(std::ceil(duration_s * rate_hz));
}

audio::Buffer render(const Profile& p, std::span<const std::uint16_t> symbols,
                     const FrameShape& shape, std::size_t fragments, double rate_hz) {
  if (!(rate_hz > 0)) throw std::invalid_argument("sample rate must be > 0");
  if (p.band_high_hz() >= 0.5 * rate_hz)
    throw std::invalid_argument("profile '" + p.name + "' needs a sample rate above " +
                                std::to_string(static_cast<int>(2 * p.band_high_hz())) +
                                " Hz, got " + std::to_string(rate_hz));
  const std::size_t total = rendered_frames(p, symbols, shape, fragments, rate_hz);
  audio::Buffer out(1, total, rate_hz);
  auto& y = out.channel[0];
  const double symbol_s = p.symbol_duration_s();
  const double ramp_s = p.ramp_s;
  for (std::size_t j = 0; j < symbols.size(); ++j) {
    const double t0 = static_cast<double>(detail::symbol_start_samples(p, shape, fragments, j)) /
                      p.internal_rate_hz;
    const double w = 2 * std::numbers::pi * p.tone_hz(symbols[j]);
    const auto first = static_cast<std::size_t>(std::ceil(t0 * rate_hz));
    const auto end =
        std::min(total, static_cast<std::size_t>(std::ceil((t0 + symbol_s) * rate_hz)));
    for (std::size_t n = first; n < end; ++n) {
      const double t = static_cast<double>(n) / rate_hz;
      const double u = t - t0;
      if (u < 0 || u >= symbol_s) continue;
      double gain = 1.0;
      if (ramp_s > 0) {
        const double edge = std::min(u, symbol_s - u);
        if (edge < ramp_s) gain = 0.5 - 0.5 * std::cos(std::numbers::pi * edge / ramp_s);
      }
      // Phase referenced to the frame start: the waveform is the same at every rate.
      y[n] += static_cast<float>(p.amplitude * gain * std::sin(w * t));
    }
  }
  return out;
}

}  // namespace

audio::Buffer synthesize_symbols(const Profile& p, std::span<const std::uint16_t> symbols,
                                 double rate_hz) {
  FrameShape shape;
  shape.preamble = symbols.size();  // plain symbols: no guards
  return render(p, symbols, shape, 0, rate_hz);
}

namespace {
struct Layout {
  std::vector<std::uint16_t> symbols;
  FrameShape shape;
  std::size_t fragments = 0;
};
Layout layout_of(const Profile& p, const Message& message) {
  p.validate();
  Layout l;
  l.symbols = channel_symbols(p, message);
  std::size_t length = message.text.size();
  if (p.mode == Mode::letters) {
    const PhonemeSet set = phoneme_set(p);
    length = set.alphabet.encode(message.text).size();
    l.fragments = detail::letter_fragments(set);
  }
  l.shape = frame_shape(p, length, message.segment.segmented());
  return l;
}
}  // namespace

audio::Buffer synthesize(const Profile& p, const Message& message, double rate_hz) {
  const Layout l = layout_of(p, message);
  return render(p, l.symbols, l.shape, l.fragments, rate_hz);
}

std::size_t synthesized_frames(const Profile& p, const Message& message, double rate_hz) {
  if (!(rate_hz > 0)) throw std::invalid_argument("sample rate must be > 0");
  const Layout l = layout_of(p, message);
  return rendered_frames(p, l.symbols, l.shape, l.fragments, rate_hz);
}

}  // namespace argonaut::phonemes
