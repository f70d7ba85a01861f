// Levels, noise, clipping, quantisation, clock drift, delay and mixing.
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "argonaut/audio/channel_sim.hpp"
#include "dsp.hpp"
#include "resample_core.hpp"

namespace argonaut::audio {

SampleSpan active_span(std::span<const float> x, double sample_rate_hz) {
  if (x.empty() || !(sample_rate_hz > 0)) return {};
  const auto window =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(0.005 * sample_rate_hz)));
  const std::size_t windows = (x.size() + window - 1) / window;
  std::vector<double> power(windows, 0.0);
  double loudest = 0;
  for (std::size_t w = 0; w < windows; ++w) {
    const std::size_t b = w * window, e = std::min(x.size(), b + window);
    double s = 0;
    for (std::size_t i = b; i < e; ++i) s += static_cast<double>(x[i]) * x[i];
    power[w] = s / static_cast<double>(e - b);
    loudest = std::max(loudest, power[w]);
  }
  if (!(loudest > 0)) return {};
  const double threshold = loudest * 1e-4;  // 40 dB below the loudest window
  std::size_t first = 0, last = windows - 1;
  while (power[first] < threshold) ++first;
  while (power[last] < threshold) --last;
  return {first * window, std::min(x.size(), (last + 1) * window)};
}

double active_power(std::span<const float> x, double sample_rate_hz) {
  const SampleSpan s = active_span(x, sample_rate_hz);
  if (s.end <= s.begin) return 0.0;
  double sum = 0;
  for (std::size_t i = s.begin; i < s.end; ++i) sum += static_cast<double>(x[i]) * x[i];
  return sum / static_cast<double>(s.end - s.begin);
}

double noise_variance_for_snr(double signal_power, double snr_db) noexcept {
  return signal_power / std::pow(10.0, snr_db / 10.0);
}

namespace {

// One channel of zero-mean noise with exactly `variance` over the buffer (measured and rescaled,
// so short buffers are not off by the estimator's spread).
void make_noise(std::vector<double>& out, double variance, NoiseColour colour, std::mt19937_64& rng,
                double sample_rate_hz) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (double& v : out) v = normal(rng);
  if (colour == NoiseColour::pink) {
    // Paul Kellet's refined pink filter: -3 dB/octave within +-0.05 dB above ~10 Hz (44.1 kHz).
    double b0 = 0, b1 = 0, b2 = 0, b3 = 0, b4 = 0, b5 = 0, b6 = 0;
    for (double& v : out) {
      const double w = v;
      b0 = 0.99886 * b0 + w * 0.0555179;
      b1 = 0.99332 * b1 + w * 0.0750759;
      b2 = 0.96900 * b2 + w * 0.1538520;
      b3 = 0.86650 * b3 + w * 0.3104856;
      b4 = 0.55000 * b4 + w * 0.5329522;
      b5 = -0.7616 * b5 - w * 0.0168980;
      v = b0 + b1 + b2 + b3 + b4 + b5 + b6 + w * 0.5362;
      b6 = w * 0.115926;
    }
  } else if (colour == NoiseColour::brown) {
    // Leaky integrator: -6 dB/octave above a 5 Hz corner (a pure random walk would wander off).
    const double leak = std::exp(-2.0 * std::numbers::pi * 5.0 / sample_rate_hz);
    double y = 0;
    for (double& v : out) {
      y = leak * y + v;
      v = y;
    }
  }
  if (out.empty()) return;
  double mean = 0;
  for (double v : out) mean += v;
  mean /= static_cast<double>(out.size());
  double var = 0;
  for (double& v : out) {
    v -= mean;
    var += v * v;
  }
  var /= static_cast<double>(out.size());
  const double scale = var > 0 ? std::sqrt(variance / var) : 0.0;
  for (double& v : out) v *= scale;
}

}  // namespace

void add_noise(Buffer& buffer, double variance, NoiseColour colour, std::uint64_t seed) {
  if (!(variance >= 0) || !std::isfinite(variance))
    throw std::invalid_argument("add_noise: variance must be >= 0, got " +
                                std::to_string(variance));
  if (variance == 0) return;
  std::vector<double> n(buffer.frames());
  const double rate = buffer.sample_rate_hz > 0 ? buffer.sample_rate_hz : 48000.0;
  for (std::size_t c = 0; c < buffer.channels(); ++c) {
    std::mt19937_64 rng(detail::mix_seed(seed, c));
    make_noise(n, variance, colour, rng, rate);
    auto& ch = buffer.channel[c];
    for (std::size_t i = 0; i < ch.size() && i < n.size(); ++i)
      ch[i] = static_cast<float>(ch[i] + n[i]);
  }
}

void clip_below_peak(Buffer& buffer, double db_below_peak) {
  if (!(db_below_peak >= 0))
    throw std::invalid_argument("clip_below_peak: db_below_peak must be >= 0");
  float peak = 0;
  for (const auto& c : buffer.channel)
    for (float v : c) peak = std::max(peak, std::abs(v));
  const auto level = static_cast<float>(peak * std::pow(10.0, -db_below_peak / 20.0));
  for (auto& c : buffer.channel)
    for (float& v : c) v = std::clamp(v, -level, level);
}

void quantise(Buffer& buffer, int bits) {
  if (bits < 2 || bits > 32)
    throw std::invalid_argument("quantise: bits must be in [2, 32], got " + std::to_string(bits));
  const double scale = std::ldexp(1.0, bits - 1);
  for (auto& c : buffer.channel)
    for (float& v : c) {
      const double q =
          std::clamp(std::nearbyint(static_cast<double>(v) * scale), -scale, scale - 1.0);
      v = static_cast<float>(q / scale);
    }
}

Buffer apply_clock_drift(const Buffer& in, double drift) {
  if (!(std::abs(drift) <= 0.1))
    throw std::invalid_argument("apply_clock_drift: |drift| must be <= 0.1, got " +
                                std::to_string(drift));
  if (drift == 0) return in;
  // The sender emits N samples in N / (fs (1 + drift)) receiver seconds: resample from a nominal
  // input rate of (1 + drift) to an output rate of 1 (soxr takes the ratio only).
  Buffer out;
  out.sample_rate_hz = in.sample_rate_hz;
  const auto frames =
      static_cast<std::size_t>(std::llround(static_cast<double>(in.frames()) / (1.0 + drift)));
  for (const auto& c : in.channel)
    out.channel.push_back(detail::resample_mono(c, 1.0 + drift, 1.0, frames));
  return out;
}

Buffer delay(const Buffer& in, double delay_s) {
  if (!(delay_s >= 0) || !std::isfinite(delay_s))
    throw std::invalid_argument("delay: delay_s must be >= 0, got " + std::to_string(delay_s));
  const double d = delay_s * in.sample_rate_hz;
  const double whole = std::floor(d);
  const double frac = d - whole;
  const auto shift = static_cast<std::size_t>(whole);
  Buffer out;
  out.sample_rate_hz = in.sample_rate_hz;
  if (frac < 1e-9) {
    for (const auto& c : in.channel) {
      std::vector<float> o(c.size() + shift, 0.0f);
      std::copy(c.begin(), c.end(), o.begin() + static_cast<std::ptrdiff_t>(shift));
      out.channel.push_back(std::move(o));
    }
    return out;
  }
  std::vector<float> kernel(detail::kSincTaps, 0.0f);
  // kernel[k] = h(k - (kSincHalf - 1) - frac): a delay of (kSincHalf - 1) + frac samples.
  detail::add_fractional_impulse(kernel, detail::kSincHalf - 1 + frac, 1.0);
  const std::size_t lead = detail::kSincHalf - 1;
  for (const auto& c : in.channel) {
    const std::size_t n = c.size() + shift + detail::kSincHalf;
    std::vector<float> o(n, 0.0f);
    for (std::size_t i = 0; i < c.size(); ++i) {
      const float x = c[i];
      if (x == 0.0f) continue;
      for (std::size_t k = 0; k < kernel.size(); ++k) {
        const std::size_t j = i + shift + k;  // j - lead is where tap k lands
        if (j >= lead && j - lead < n) o[j - lead] += x * kernel[k];
      }
    }
    out.channel.push_back(std::move(o));
  }
  return out;
}

void mix_into(Buffer& a, const Buffer& b, std::size_t offset, double gain) {
  if (b.channels() == 0) return;
  if (a.channels() == 0) {
    a.channel.assign(b.channels(), {});
    if (a.sample_rate_hz <= 0) a.sample_rate_hz = b.sample_rate_hz;
  }
  if (b.channels() != 1 && b.channels() != a.channels())
    throw std::invalid_argument("mix_into: " + std::to_string(b.channels()) + " channels into " +
                                std::to_string(a.channels()));
  const std::size_t need = offset + b.frames();
  if (a.frames() < need)
    for (auto& c : a.channel) c.resize(need, 0.0f);
  const auto g = static_cast<float>(gain);
  for (std::size_t c = 0; c < a.channels(); ++c) {
    const auto& src = b.channel[b.channels() == 1 ? 0 : c];
    float* dst = a.channel[c].data() + offset;
    for (std::size_t i = 0; i < src.size(); ++i) dst[i] += g * src[i];
  }
}

}  // namespace argonaut::audio
