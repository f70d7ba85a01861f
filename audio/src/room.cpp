// Shoebox room: image sources (Allen & Berkley 1979) up to a hand-over time, then a seeded
// diffuse tail. See channel_sim.hpp and docs/AUDIO.md for the model's choices.
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "argonaut/audio/channel_sim.hpp"
#include "dsp.hpp"

namespace argonaut::audio {
namespace {

constexpr double kLn1e6 = 13.815510557964274;  // ln(10^6): 60 dB of energy
constexpr int kMovingOrder = 1;                // render_moving: orders that move
constexpr std::size_t kMaxImages = 20000;      // per microphone, sets the automatic t_h
constexpr int kTailWaves = 128;                // plane waves in the diffuse tail
constexpr double kCrossfadeS = 0.01;           // images fade out and the tail fades in over 10 ms

// Polyphase table of the 64-tap Hann-windowed sinc, 1024 fractional phases (nearest phase:
// delay error <= 1/2048 sample), each phase normalised to unit DC gain.
struct SincTable {
  static constexpr int kPhases = 1024;
  std::vector<float> taps;  // (kPhases + 1) x kSincTaps
  SincTable() : taps(static_cast<std::size_t>(kPhases + 1) * detail::kSincTaps, 0.0f) {
    for (int p = 0; p <= kPhases; ++p) {
      std::span<float> row(taps.data() + static_cast<std::size_t>(p) * detail::kSincTaps,
                           detail::kSincTaps);
      // Delay (kSincHalf - 1) + frac puts tap k at h(k - (kSincHalf - 1) - frac).
      detail::add_fractional_impulse(row, detail::kSincHalf - 1 + static_cast<double>(p) / kPhases,
                                     1.0);
    }
  }
  const float* row(double frac) const noexcept {
    const auto p = static_cast<std::size_t>(std::lround(frac * kPhases));
    return taps.data() + p * detail::kSincTaps;
  }
};

const SincTable& sinc_table() {
  static const SincTable table;
  return table;
}

void add_impulse(std::span<float> out, double delay_samples, double gain) {
  const double base = std::floor(delay_samples);
  const float* h = sinc_table().row(delay_samples - base);
  const auto first = static_cast<std::int64_t>(base) - (detail::kSincHalf - 1);
  const auto g = static_cast<float>(gain);
  const auto n = static_cast<std::int64_t>(out.size());
  for (int k = 0; k < detail::kSincTaps; ++k) {
    const std::int64_t i = first + k;
    if (i >= 0 && i < n) out[static_cast<std::size_t>(i)] += g * h[k];
  }
}

double distance(const Vec3& a, const Vec3& b) {
  const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Image coordinate along one axis for index m (|m| reflections): even m translates the source,
// odd m mirrors it.
double image_coord(int m, double length, double s) {
  return m * length + ((m % 2 == 0) ? s : length - s);
}

Vec3 image_of(const std::array<int, 3>& m, const Vec3& size, const Vec3& s) {
  return {image_coord(m[0], size.x, s.x), image_coord(m[1], size.y, s.y),
          image_coord(m[2], size.z, s.z)};
}

int order_of(const std::array<int, 3>& m) {
  return std::abs(m[0]) + std::abs(m[1]) + std::abs(m[2]);
}

double min_gain_distance(double r) {
  return std::max(r, 0.01);
}  // 1 cm: keeps 1/r finite

bool inside(const Vec3& p, const Vec3& size) {
  return p.x >= 0 && p.y >= 0 && p.z >= 0 && p.x <= size.x && p.y <= size.y && p.z <= size.z;
}

struct Image {
  std::array<int, 3> m;
  int order;
};

// Everything impulse_responses() decides before drawing the tail.
struct Plan {
  double t_h = 0;             // hand-over time, s
  double length_s = 0;        // response length, s
  std::vector<Image> images;  // candidate images (filtered per mic by arrival <= t_h)
};

}  // namespace

ShoeboxRoom::ShoeboxRoom(const RoomConfig& config) : config_(config) {
  const Vec3& s = config.size_m;
  if (!(s.x > 0) || !(s.y > 0) || !(s.z > 0))
    throw std::invalid_argument("ShoeboxRoom: size must be > 0 in every axis");
  if (!(config.rt60_s >= 0) || !std::isfinite(config.rt60_s))
    throw std::invalid_argument("ShoeboxRoom: rt60_s must be >= 0, got " +
                                std::to_string(config.rt60_s));
  if (!(config.speed_of_sound_m_s > 0))
    throw std::invalid_argument("ShoeboxRoom: speed_of_sound_m_s must be > 0");
  if (config.max_order < -1) throw std::invalid_argument("ShoeboxRoom: max_order must be >= -1");
  if (config.rt60_s > 0) {
    const double volume = s.x * s.y * s.z;
    const double surface = 2 * (s.x * s.y + s.y * s.z + s.x * s.z);
    // Eyring: RT60 = 24 ln(10) V / (-c S ln(1 - alpha)); beta = sqrt(1 - alpha).
    const double ln_one_minus_alpha =
        -24.0 * std::numbers::ln10 * volume / (config.speed_of_sound_m_s * surface * config.rt60_s);
    beta_ = std::sqrt(std::exp(ln_one_minus_alpha));
  }
}

namespace {

Plan make_plan(const RoomConfig& cfg, const Vec3& source, std::span<const Vec3> mics, double beta) {
  Plan plan;
  const double c = cfg.speed_of_sound_m_s;
  const Vec3& size = cfg.size_m;
  double max_direct = 0;
  for (const Vec3& m : mics) max_direct = std::max(max_direct, distance(source, m) / c);
  if (cfg.rt60_s == 0) {
    plan.images.push_back({{0, 0, 0}, 0});
    plan.t_h = max_direct + 1.0;  // no tail
    plan.length_s = max_direct;
    return plan;
  }
  const double volume = size.x * size.y * size.z;
  // Automatic hand-over: 0.3 RT60 (at least 30 ms), capped so that about kMaxImages images
  // arrive before it: N(t) = 4 pi (c t)^3 / (3 V).
  const double t_cap =
      std::cbrt(static_cast<double>(kMaxImages) * 3.0 * volume / (4.0 * std::numbers::pi)) / c;
  double t_h = std::min(std::max(0.3 * cfg.rt60_s, 0.03), t_cap);
  t_h = std::max(t_h, max_direct + 0.002);
  const int max_order = cfg.max_order;
  if (max_order >= 0) {
    // Complete up to the first arrival of an image of order max_order + 1 at any microphone.
    const int o = max_order + 1;
    double first_excluded = std::numeric_limits<double>::infinity();
    for (int mx = -o; mx <= o; ++mx)
      for (int my = -(o - std::abs(mx)); my <= o - std::abs(mx); ++my) {
        const int rest = o - std::abs(mx) - std::abs(my);
        for (int mz : {-rest, rest}) {
          const Vec3 img = image_of({mx, my, mz}, size, source);
          for (const Vec3& m : mics)
            first_excluded = std::min(first_excluded, distance(img, m) / c);
          if (rest == 0) break;
        }
      }
    t_h = std::min(t_cap, first_excluded);
  }
  plan.t_h = t_h;
  plan.length_s = t_h + cfg.rt60_s * (75.0 / 60.0);  // the tail ends 75 dB below its start
  double mic_extent = 0;
  for (const Vec3& m : mics) mic_extent = std::max(mic_extent, distance(source, m));
  const double r_max = c * (t_h + kCrossfadeS) + mic_extent;
  const int nx = static_cast<int>(std::ceil(r_max / size.x)) + 1;
  const int ny = static_cast<int>(std::ceil(r_max / size.y)) + 1;
  const int nz = static_cast<int>(std::ceil(r_max / size.z)) + 1;
  for (int mx = -nx; mx <= nx; ++mx)
    for (int my = -ny; my <= ny; ++my)
      for (int mz = -nz; mz <= nz; ++mz) {
        const std::array<int, 3> m{mx, my, mz};
        const int order = order_of(m);
        if (max_order >= 0 && order > max_order) continue;
        if (distance(image_of(m, size, source), source) > r_max + mic_extent) continue;
        plan.images.push_back({m, order});
      }
  (void)beta;
  return plan;
}

// Quasi-uniform directions (Fibonacci sphere), randomly rotated.
std::vector<Vec3> tail_directions(int count, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  double q[4];
  double norm = 0;
  for (double& v : q) {
    v = normal(rng);
    norm += v * v;
  }
  norm = std::sqrt(norm);
  for (double& v : q) v /= norm;
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                          {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                          {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};
  std::vector<Vec3> dirs;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double uz = 1.0 - 2.0 * (i + 0.5) / count;
    const double rad = std::sqrt(1.0 - uz * uz);
    const double phi = golden * i;
    const double u[3] = {rad * std::cos(phi), rad * std::sin(phi), uz};
    dirs.push_back({r[0][0] * u[0] + r[0][1] * u[1] + r[0][2] * u[2],
                    r[1][0] * u[0] + r[1][1] * u[1] + r[1][2] * u[2],
                    r[2][0] * u[0] + r[2][1] * u[1] + r[2][2] * u[2]});
  }
  return dirs;
}

// Unit-variance diffuse noise for every microphone, `frames` long: a sum of plane waves with
// independent white spectra, each delayed by its direction's projection of the microphone
// position, so the coherence between two microphones approximates sinc(2 pi f d / c).
std::vector<std::vector<float>> diffuse_noise(std::span<const Vec3> mics, std::size_t frames,
                                              double fs, double c, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::size_t n = detail::fft_size(std::max<std::size_t>(frames, 16));
  detail::RealFft fft(n);
  const std::size_t bins = fft.bins();
  const int waves = mics.size() > 1 ? kTailWaves : 1;
  const std::vector<Vec3> dirs = tail_directions(waves, rng);
  Vec3 centre{};
  for (const Vec3& m : mics) {
    centre.x += m.x / static_cast<double>(mics.size());
    centre.y += m.y / static_cast<double>(mics.size());
    centre.z += m.z / static_cast<double>(mics.size());
  }
  std::vector<std::vector<std::complex<double>>> spectra(
      mics.size(), std::vector<std::complex<double>>(bins, 0.0));
  std::normal_distribution<double> normal(0.0, std::sqrt(0.5));
  std::vector<std::complex<double>> wave(bins);
  for (int k = 0; k < waves; ++k) {
    for (std::size_t b = 0; b < bins; ++b) wave[b] = {normal(rng), normal(rng)};
    wave[0] = {wave[0].real() * std::sqrt(2.0), 0.0};
    wave[bins - 1] = {wave[bins - 1].real() * std::sqrt(2.0), 0.0};
    for (std::size_t m = 0; m < mics.size(); ++m) {
      const Vec3 d{mics[m].x - centre.x, mics[m].y - centre.y, mics[m].z - centre.z};
      const double tau = (dirs[k].x * d.x + dirs[k].y * d.y + dirs[k].z * d.z) / c;
      const double step = -2.0 * std::numbers::pi * fs * tau / static_cast<double>(n);
      const std::complex<double> rot(std::cos(step), std::sin(step));
      std::complex<double> z(1.0, 0.0);
      auto& spec = spectra[m];
      for (std::size_t b = 0; b < bins; ++b) {
        spec[b] += wave[b] * z;
        z *= rot;
        if ((b & 1023) == 1023) z /= std::abs(z);  // keep the rotation on the unit circle
      }
    }
  }
  std::vector<std::vector<float>> out;
  const double scale = 1.0 / std::sqrt(static_cast<double>(n) * waves);
  for (std::size_t m = 0; m < mics.size(); ++m) {
    for (std::size_t b = 0; b < bins; ++b) {
      fft.spectrum()[b][0] = static_cast<float>(spectra[m][b].real());
      fft.spectrum()[b][1] = static_cast<float>(spectra[m][b].imag());
    }
    // The Nyquist bin must be real for c2r; DC too.
    fft.spectrum()[bins - 1][1] = 0.0f;
    fft.spectrum()[0][1] = 0.0f;
    fft.inverse();
    std::vector<float> x(frames);
    for (std::size_t i = 0; i < frames; ++i) x[i] = static_cast<float>(fft.real()[i] * scale);
    out.push_back(std::move(x));
  }
  return out;
}

std::uint64_t hash_position(const Vec3& p) {
  std::uint64_t h = 0;
  for (double v : {p.x, p.y, p.z}) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    h = detail::mix_seed(h ^ bits, 7);
  }
  return h;
}

// Zero-phase (forward-backward) 2nd-order Butterworth high-pass. Image sources with positive
// reflection coefficients pile up into a slowly varying positive offset once they overlap (an
// artefact of frequency-independent walls that Allen & Berkley also removed with a high-pass);
// it would dominate the energy and stop the response from decaying.
void high_pass(std::vector<float>& x, double cutoff_hz, double fs) {
  const double w = 2 * std::numbers::pi * cutoff_hz / fs;
  const double alpha = std::sin(w) / (2 * std::numbers::sqrt2 / 2);  // Q = 1/sqrt(2)
  const double cw = std::cos(w);
  const double a0 = 1 + alpha;
  const double b0 = (1 + cw) / 2 / a0, b1 = -(1 + cw) / a0, b2 = (1 + cw) / 2 / a0;
  const double a1 = -2 * cw / a0, a2 = (1 - alpha) / a0;
  auto pass = [&](auto begin, auto end) {
    double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
    for (auto it = begin; it != end; ++it) {
      const double in = *it;
      const double out = b0 * in + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
      x2 = x1;
      x1 = in;
      y2 = y1;
      y1 = out;
      *it = static_cast<float>(out);
    }
  };
  pass(x.begin(), x.end());
  pass(x.rbegin(), x.rend());
}

constexpr double kHighPassHz = 50.0;

// The response with images of order >= min_order (min_order 0: everything). The tail is always
// included and its level always comes from all reflections, so responses built with different
// min_order add up consistently.
std::vector<std::vector<float>> build_responses(const RoomConfig& cfg, double beta,
                                                const Vec3& source, std::span<const Vec3> mics,
                                                double fs, int min_order) {
  const double c = cfg.speed_of_sound_m_s;
  const Plan plan = make_plan(cfg, source, mics, beta);
  const auto frames = static_cast<std::size_t>(std::ceil(plan.length_s * fs)) +
                      static_cast<std::size_t>(detail::kSincTaps);
  std::vector<std::vector<float>> out(mics.size(), std::vector<float>(frames, 0.0f));
  const bool want_direct = cfg.direct_path && min_order == 0;
  for (std::size_t m = 0; m < mics.size() && want_direct; ++m) {
    const double r = distance(source, mics[m]);
    add_impulse(out[m], r / c * fs, 1.0 / min_gain_distance(r));
  }
  if (cfg.rt60_s == 0) return out;

  // Reflections: all of them (for the tail's level) and those the caller wants.
  const bool separate = min_order > 1;
  std::vector<std::vector<float>> all(mics.size(), std::vector<float>(frames, 0.0f));
  std::vector<std::vector<float>> wanted(separate ? mics.size() : 0,
                                         std::vector<float>(frames, 0.0f));
  const double log_beta = std::log(beta);
  std::size_t in_window = 0;
  const double window_s = std::max(0.01, 0.3 * plan.t_h);
  for (std::size_t m = 0; m < mics.size(); ++m) {
    for (const Image& im : plan.images) {
      if (im.order == 0) continue;
      const double r = distance(image_of(im.m, cfg.size_m, source), mics[m]);
      const double t = r / c;
      if (t > plan.t_h + kCrossfadeS) continue;
      double gain = std::exp(log_beta * im.order) / min_gain_distance(r);
      if (t > plan.t_h) gain *= std::cos(0.5 * std::numbers::pi * (t - plan.t_h) / kCrossfadeS);
      if (t >= plan.t_h - window_s && t <= plan.t_h) ++in_window;
      add_impulse(all[m], t * fs, gain);
      if (separate && im.order >= min_order) add_impulse(wanted[m], t * fs, gain);
    }
    high_pass(all[m], kHighPassHz, fs);
    if (separate) high_pass(wanted[m], kHighPassHz, fs);
  }
  // Tail level at t_h, per sample: matched to the (high-passed) reflections just before t_h, or,
  // with too few of them (a small max_order), the statistical density 4 pi c / V of a diffuse
  // field with 1/r spreading, decaying as exp(-ln(1e6) t / RT60).
  const double k_decay = kLn1e6 / cfg.rt60_s;
  double level = 0;
  const auto wb = static_cast<std::size_t>(std::max(0.0, (plan.t_h - window_s) * fs));
  const auto we = std::min(frames, static_cast<std::size_t>(plan.t_h * fs));
  if (in_window >= 30 * mics.size() && we > wb) {
    double energy = 0, env_sum = 0;
    for (std::size_t m = 0; m < mics.size(); ++m)
      for (std::size_t i = wb; i < we; ++i) energy += static_cast<double>(all[m][i]) * all[m][i];
    for (std::size_t i = wb; i < we; ++i)
      env_sum += std::exp(-k_decay * (static_cast<double>(i) / fs - plan.t_h));
    level = energy / static_cast<double>(mics.size()) / std::max(env_sum, 1e-30);
  } else {
    const Vec3& s = cfg.size_m;
    level = 4.0 * std::numbers::pi * c / (s.x * s.y * s.z * fs) * std::exp(-k_decay * plan.t_h);
  }
  const auto& reflections = separate ? wanted : all;
  for (std::size_t m = 0; m < mics.size(); ++m)
    for (std::size_t i = 0; i < frames; ++i) out[m][i] += reflections[m][i];

  const std::uint64_t seed = detail::mix_seed(cfg.seed ^ hash_position(source), 11);
  const auto noise = diffuse_noise(mics, frames, fs, c, seed);
  const auto start = static_cast<std::size_t>(std::ceil(plan.t_h * fs));
  for (std::size_t m = 0; m < mics.size(); ++m)
    for (std::size_t i = start; i < frames; ++i) {
      const double t = static_cast<double>(i) / fs;
      double env = std::sqrt(level) * std::exp(-0.5 * k_decay * (t - plan.t_h));
      const double u = (t - plan.t_h) / kCrossfadeS;
      if (u < 1.0) env *= std::sin(0.5 * std::numbers::pi * u);
      out[m][i] += static_cast<float>(env * noise[m][i]);
    }
  return out;
}

void check_positions(const RoomConfig& cfg, const Vec3& source, std::span<const Vec3> mics) {
  if (mics.empty()) throw std::invalid_argument("ShoeboxRoom: no microphones");
  if (cfg.rt60_s == 0) return;
  if (!inside(source, cfg.size_m))
    throw std::invalid_argument("ShoeboxRoom: the source is outside the room");
  for (const Vec3& m : mics)
    if (!inside(m, cfg.size_m))
      throw std::invalid_argument("ShoeboxRoom: a microphone is outside the room");
}

// FFT convolution of one signal with several responses (one FFT size, plans made once).
Buffer convolve(std::span<const float> x, const std::vector<std::vector<float>>& responses,
                double fs) {
  std::size_t longest = 0;
  for (const auto& h : responses) longest = std::max(longest, h.size());
  Buffer out;
  out.sample_rate_hz = fs;
  if (x.empty() || longest == 0) {
    out.channel.assign(responses.size(), std::vector<float>(x.size() + longest, 0.0f));
    return out;
  }
  const std::size_t frames = x.size() + longest - 1;
  const std::size_t n = detail::fft_size(frames);
  detail::RealFft fft(n);
  std::fill(fft.real(), fft.real() + n, 0.0f);
  std::copy(x.begin(), x.end(), fft.real());
  fft.forward();
  std::vector<std::complex<float>> sx(fft.bins());
  for (std::size_t b = 0; b < fft.bins(); ++b) sx[b] = {fft.spectrum()[b][0], fft.spectrum()[b][1]};
  const auto scale = static_cast<float>(1.0 / static_cast<double>(n));
  for (const auto& h : responses) {
    std::fill(fft.real(), fft.real() + n, 0.0f);
    std::copy(h.begin(), h.end(), fft.real());
    fft.forward();
    for (std::size_t b = 0; b < fft.bins(); ++b) {
      const std::complex<float> y =
          sx[b] * std::complex<float>(fft.spectrum()[b][0], fft.spectrum()[b][1]);
      fft.spectrum()[b][0] = y.real();
      fft.spectrum()[b][1] = y.imag();
    }
    fft.inverse();
    std::vector<float> y(frames);
    for (std::size_t i = 0; i < frames; ++i) y[i] = fft.real()[i] * scale;
    out.channel.push_back(std::move(y));
  }
  return out;
}

Vec3 position_at(std::span<const Waypoint> path, double t, std::size_t& hint) {
  if (t <= path.front().t_s) return path.front().position_m;
  if (t >= path.back().t_s) return path.back().position_m;
  if (hint >= path.size() - 1 || path[hint].t_s > t) hint = 0;
  while (hint + 1 < path.size() - 1 && path[hint + 1].t_s <= t) ++hint;
  const Waypoint& a = path[hint];
  const Waypoint& b = path[hint + 1];
  const double span = b.t_s - a.t_s;
  const double u = span > 0 ? (t - a.t_s) / span : 1.0;
  return {a.position_m.x + u * (b.position_m.x - a.position_m.x),
          a.position_m.y + u * (b.position_m.y - a.position_m.y),
          a.position_m.z + u * (b.position_m.z - a.position_m.z)};
}

}  // namespace

double measure_rt60(std::span<const float> ir, double sample_rate_hz) {
  if (ir.empty() || !(sample_rate_hz > 0)) return 0;
  std::vector<double> edc(ir.size());
  double acc = 0;
  for (std::size_t i = ir.size(); i-- > 0;) {
    acc += static_cast<double>(ir[i]) * ir[i];
    edc[i] = acc;
  }
  if (!(acc > 0)) return 0;
  auto fit = [&](double hi_db, double lo_db) -> double {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    std::size_t count = 0;
    bool reached = false;
    for (std::size_t i = 0; i < edc.size(); ++i) {
      const double db = 10.0 * std::log10(std::max(edc[i] / acc, 1e-300));
      if (db < lo_db) {
        reached = true;
        break;
      }
      if (db > hi_db) continue;
      const double t = static_cast<double>(i) / sample_rate_hz;
      sx += t;
      sy += db;
      sxx += t * t;
      sxy += t * db;
      ++count;
    }
    if (!reached || count < 4) return 0;
    const auto n = static_cast<double>(count);
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);  // dB per second
    return slope < 0 ? -60.0 / slope : 0;
  };
  const double t30 = fit(-5.0, -35.0);
  return t30 > 0 ? t30 : fit(-5.0, -25.0);
}

std::vector<std::vector<float>> ShoeboxRoom::impulse_responses(Vec3 source,
                                                               std::span<const Vec3> mics,
                                                               double sample_rate_hz) const {
  if (!(sample_rate_hz > 0)) throw std::invalid_argument("ShoeboxRoom: sample rate must be > 0");
  check_positions(config_, source, mics);
  return build_responses(config_, beta_, source, mics, sample_rate_hz, 0);
}

Buffer ShoeboxRoom::render(const Buffer& source_mono, Vec3 source,
                           std::span<const Vec3> mics) const {
  if (source_mono.channels() != 1)
    throw std::invalid_argument("ShoeboxRoom::render: the source must be mono");
  const auto responses = impulse_responses(source, mics, source_mono.sample_rate_hz);
  return convolve(source_mono.channel[0], responses, source_mono.sample_rate_hz);
}

Buffer ShoeboxRoom::render_moving(const Buffer& source_mono, std::span<const Waypoint> path,
                                  std::span<const Vec3> mics) const {
  if (source_mono.channels() != 1)
    throw std::invalid_argument("ShoeboxRoom::render_moving: the source must be mono");
  if (path.empty()) throw std::invalid_argument("ShoeboxRoom::render_moving: empty path");
  for (std::size_t i = 1; i < path.size(); ++i)
    if (!(path[i].t_s >= path[i - 1].t_s))
      throw std::invalid_argument("ShoeboxRoom::render_moving: waypoints out of time order");
  const double fs = source_mono.sample_rate_hz;
  if (!(fs > 0)) throw std::invalid_argument("ShoeboxRoom::render_moving: sample rate <= 0");
  for (const Waypoint& w : path) check_positions(config_, w.position_m, mics);
  if (path.size() == 1) return render(source_mono, path.front().position_m, mics);

  const std::vector<float>& x = source_mono.channel[0];
  const double c = config_.speed_of_sound_m_s;
  const Vec3& size = config_.size_m;
  std::size_t hint = 0;
  const Vec3 middle = position_at(path, 0.5 * source_mono.duration_s(), hint);

  // Static part: orders above kMovingOrder and the tail, from the middle position.
  Buffer out;
  if (config_.rt60_s > 0) {
    const auto responses = build_responses(config_, beta_, middle, mics, fs, kMovingOrder + 1);
    out = convolve(x, responses, fs);
  } else {
    out.sample_rate_hz = fs;
    out.channel.assign(mics.size(), {});
  }

  // Moving part: direct path and first-order images, per output sample.
  std::vector<Image> images;
  if (config_.direct_path) images.push_back({{0, 0, 0}, 0});
  if (config_.rt60_s > 0)
    for (int axis = 0; axis < 3; ++axis)
      for (int sign : {-1, 1}) {
        std::array<int, 3> m{0, 0, 0};
        m[static_cast<std::size_t>(axis)] = sign;
        images.push_back({m, 1});
      }
  double max_delay = 0;
  for (const Waypoint& w : path)
    for (const Vec3& mic : mics)
      for (const Image& im : images)
        max_delay = std::max(max_delay, distance(image_of(im.m, size, w.position_m), mic) / c);
  const std::size_t frames =
      std::max(out.frames(), x.size() + static_cast<std::size_t>(std::ceil(max_delay * fs)) +
                                 static_cast<std::size_t>(detail::kSincTaps));
  for (auto& ch : out.channel) ch.resize(frames, 0.0f);

  const SincTable& table = sinc_table();
  constexpr std::size_t kGrid = 8;  // retarded time solved every kGrid samples, linear between
  const auto n_in = static_cast<std::int64_t>(x.size());
  std::vector<float> moving_reflections(frames);
  for (std::size_t m = 0; m < mics.size(); ++m) {
    std::fill(moving_reflections.begin(), moving_reflections.end(), 0.0f);
    for (const Image& im : images) {
      // Reflections are high-passed like the static ones (see high_pass()).
      float* y = im.order == 0 ? out.channel[m].data() : moving_reflections.data();
      const double beta_o = std::pow(beta_, im.order);
      std::size_t h = 0;
      auto solve = [&](double t, double& te, double& gain) {
        // Retarded time: t - te = |image(te) - mic| / c, by fixed-point iteration (contracts by
        // v/c per step).
        double r = distance(image_of(im.m, size, position_at(path, t, h)), mics[m]);
        te = t - r / c;
        for (int it = 0; it < 4; ++it) {
          r = distance(image_of(im.m, size, position_at(path, te, h)), mics[m]);
          te = t - r / c;
        }
        gain = beta_o / min_gain_distance(r);
      };
      double te0 = 0, g0 = 0, te1 = 0, g1 = 0;
      solve(0.0, te0, g0);
      for (std::size_t base = 0; base < frames; base += kGrid) {
        solve(static_cast<double>(base + kGrid) / fs, te1, g1);
        const std::size_t end = std::min(frames, base + kGrid);
        for (std::size_t i = base; i < end; ++i) {
          const double u = static_cast<double>(i - base) / kGrid;
          const double pos = (te0 + u * (te1 - te0)) * fs;  // source sample index
          const double fl = std::floor(pos);
          const auto i0 = static_cast<std::int64_t>(fl);
          if (i0 + detail::kSincHalf < 0 || i0 - detail::kSincHalf >= n_in) continue;
          // y = sum_j x[j] h(pos - j); row[k] = h(k - (kSincHalf - 1) - frac) and h is even,
          // so x[j] with j = i0 - (kSincHalf - 1) + k takes row[k].
          const float* row = table.row(pos - fl);
          double acc = 0;
          for (int k = 0; k < detail::kSincTaps; ++k) {
            const std::int64_t j = i0 - (detail::kSincHalf - 1) + k;
            if (j >= 0 && j < n_in)
              acc += static_cast<double>(row[k]) * x[static_cast<std::size_t>(j)];
          }
          y[i] += static_cast<float>(acc * (g0 + u * (g1 - g0)));
        }
        te0 = te1;
        g0 = g1;
      }
    }
    if (config_.rt60_s > 0) {
      high_pass(moving_reflections, kHighPassHz, fs);
      for (std::size_t i = 0; i < frames; ++i) out.channel[m][i] += moving_reflections[i];
    }
  }
  return out;
}

}  // namespace argonaut::audio
