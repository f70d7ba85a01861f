// bench-main: direction audio phonemes
// Direction-finding accuracy sweep (issue 3): rooms from audio's ShoeboxRoom, spherically
// diffuse noise (audio::diffuse_noise),
// sources at random azimuths 1-4 m away, 48 kHz, 1.3 s of white-noise bursts, speech
// (espeak-ng through audio::speech_babble) and tone sequences; RT60 0 / 0.3 / 0.6 s; SNR
// 20 / 10 / 0 dB against the received signal's active power; arrays: a 20 cm pair, a 15 cm
// square, an 8-mic circle of 10 cm radius. Prints the table in docs/DIRECTION.md, 0.3 s clips,
// two sources, a moving source, and the confidence calibration.
//   build/release/tests/bench/bench_direction [--trials N] [--estimator NAME] [--quick] [--verbose]
//       [--onset-decay S] [--no-diffuse-weighting] [--secondary-peak-ratio R]   (EstimatorConfig)
//       [--clean-peak-z Z] [--clean-strong-peak-z Z] [--clean-peak-ratio R]   (SRP-PHAT CLEAN)
//       [--room X,Y,Z] [--seed-offset N]              (other rooms and scenes)
//       [--fit]   (the fitting seeds instead of the scoring seeds; prints the fits)
//   build/release/tests/bench/bench_direction --cue [--fit] [--trials N]   (the cue path of
//       listen --array: default-profile phoneme messages through phonemes' receiver, CueLocator
//       narrowband at the tones over each reported frame's span; --fit fits the cue confidence
//       map on the fitting seeds, without it the library's map is scored on the scoring seeds)
// Seed ranges: see kFitTrial0 / kScoreTrial0, kTwoFitSeeds / kTwoScoreSeeds, kCueFitSeeds /
// kCueScoreSeeds below; docs/DIRECTION.md quotes the scoring runs only.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "../direction/synth.hpp"
#include "argonaut/audio/channel_sim.hpp"
#include "argonaut/direction.hpp"
#include "argonaut/phonemes/profile.hpp"
#include "argonaut/phonemes/receiver.hpp"
#include "argonaut/phonemes/synth.hpp"
#include "frame_cue.hpp"  // tools/argonaut: the frame-to-Cue conversion listen and demo ship

using namespace argonaut;
using namespace argonaut::direction;

namespace {

constexpr double kRate = 48000;
constexpr double kClip = 1.3;
// --room and --seed-offset: other rooms and other scenes than the documented sweep's, to check
// that a change is not fitted to this room.
Vec3 g_room{8, 6, 3};
std::uint64_t g_seed_offset = 0;

// Seed ranges. Fitted constants (the broadband confidence map in direction/src/estimator.cpp,
// SRP-PHAT's CLEAN thresholds clean_peak_z / clean_strong_peak_z / clean_peak_ratio) were
// fitted with `--fit` on the fitting seeds; the tables in docs/DIRECTION.md come from the
// scoring seeds (the default), disjoint from them. Single-source sweep: seed = 1000 ri + 100 s
// + trial0 + t + 7 (ri the RT60, s the signal, t < trials <= 50), trial0 = 0 to fit and 50 to
// score; two sources: seed = base + t (t < 2 trials), base 50000 to fit and 60000 to score.
// Every draw the bench makes itself is portable (test::unit_uniform on mt19937_64, whose output
// the standard fixes); audio's room tails and diffuse noise draw through
// std::normal_distribution, so a rerun on another standard library differs there.
constexpr std::uint64_t kFitTrial0 = 0, kScoreTrial0 = 50;
constexpr std::uint64_t kTwoFitSeeds = 50000, kTwoScoreSeeds = 60000;

struct ArrayCase {
  const char* name;
  ArrayGeometry geo;
};

struct Scene {
  audio::Buffer clean;  // roomed signal at the mics
  std::vector<Vec3> mics;
  double truth = 0;       // azimuth in the array frame
  std::size_t onset = 0;  // direct-sound arrival
  double power = 0;
};

std::vector<Vec3> place(const ArrayGeometry& geo, Vec3 at) {
  std::vector<Vec3> m;
  for (const Vec3& p : geo.mics()) m.push_back({at.x + p.x, at.y + p.y, at.z + p.z});
  return m;
}

audio::Buffer mono(std::vector<float> x) {
  audio::Buffer b(1, x.size(), kRate);
  b.channel[0] = std::move(x);
  return b;
}

std::vector<float> bursts(std::uint64_t seed) {
  auto x = test::white(static_cast<std::size_t>(kClip * kRate), seed, 0.1f);
  const auto on = static_cast<std::size_t>(0.15 * kRate),
             period = static_cast<std::size_t>(0.2 * kRate);
  for (std::size_t i = 0; i < x.size(); ++i)
    if (i % period >= on) x[i] = 0;
  return x;
}

std::vector<float> signal_of(int kind, std::uint64_t seed) {
  if (kind == 0) return bursts(seed);
  if (kind == 1) {
    auto b = audio::speech_babble(1, kClip, kRate, seed);
    auto x = b.channel[0];
    x.resize(static_cast<std::size_t>(kClip * kRate), 0.0f);
    return x;
  }
  return test::tone_sequence(26, 0.05, 800, 4000, kRate, seed);
}

Scene make_scene(const ArrayGeometry& geo, double rt60, const std::vector<float>& sig,
                 std::mt19937_64& rng, std::uint64_t seed) {
  const auto u = [](std::mt19937_64& r) { return test::unit_uniform(r); };
  const Vec3 room = g_room;
  for (;;) {
    const Vec3 c{room.x / 4 + room.x / 2 * u(rng), room.y / 4 + room.y / 2 * u(rng), 1.2};
    const double az = (2 * u(rng) - 1) * std::numbers::pi, r = 1 + 3 * u(rng);
    const Vec3 s{c.x + r * std::cos(az), c.y + r * std::sin(az), 1.0 + 0.6 * u(rng)};
    if (s.x < 0.5 || s.y < 0.5 || s.x > room.x - 0.5 || s.y > room.y - 0.5) continue;
    audio::RoomConfig rc;
    rc.size_m = room;
    rc.rt60_s = rt60;
    rc.speed_of_sound_m_s = speed_of_sound_m_s(20);
    rc.seed = seed;
    const audio::ShoeboxRoom sh(rc);
    Scene sc;
    sc.mics = place(geo, c);
    sc.clean = sh.render(mono(sig), s, sc.mics);
    sc.truth = std::atan2(s.y - c.y, s.x - c.x);
    const double dist = std::sqrt(r * r + (s.z - c.z) * (s.z - c.z));
    sc.onset = static_cast<std::size_t>(dist / rc.speed_of_sound_m_s * kRate);
    sc.power = audio::active_power(sc.clean.channel[0], kRate);
    return sc;
  }
}

audio::Buffer with_noise(const Scene& sc, const audio::Buffer& unit_noise, double snr_db) {
  audio::Buffer out = sc.clean;
  const auto g = static_cast<float>(std::sqrt(sc.power / std::pow(10.0, snr_db / 10)));
  for (std::size_t c = 0; c < out.channels(); ++c)
    for (std::size_t i = 0; i < out.frames(); ++i)
      out.channel[c][i] += g * unit_noise.channel[c][i];
  return out;
}

struct View {
  std::vector<const float*> p;
  audio::BlockView v;
  explicit View(const audio::Buffer& b) {
    for (const auto& ch : b.channel) p.push_back(ch.data());
    v = {std::span<const float* const>(p), b.frames(), b.sample_rate_hz};
  }
};

double error_deg(const ArrayGeometry& geo, const Doa& d, double truth) {
  double e = angle_distance(d.azimuth_rad, truth);
  if (d.mirrored) e = std::min(e, angle_distance(d.azimuth_rad, geo.mirror(truth)));
  return rad_to_deg(e);
}

struct Cell {
  int n = 0, w5 = 0, w10 = 0;
  std::vector<double> errs;
  void add(double e) {
    ++n;
    w5 += e < 5;
    w10 += e < 10;
    errs.push_back(e);
  }
  double median() {
    if (errs.empty()) return NAN;
    std::sort(errs.begin(), errs.end());
    return errs[errs.size() / 2];
  }
};

struct Calib {
  std::vector<std::pair<float, int>> q_ok;  // (quality, error < 10)
  std::vector<std::pair<float, int>> conf_ok;
};

struct CueSample {
  std::size_t mics = 0;
  std::size_t ri = 0, si = 0;
  bool decoded = false, ok = false;  ///< the receiver reported a frame; its CRC passed
  bool found = false;                ///< CueLocator gave a bearing
  float q = 0, conf = 0, broadband_conf = 0;
  double err = 180;
};

/// Maximum-likelihood logistic P(ok) = 1 / (1 + exp(-k (q - q0))) by grid search.
void fit_logistic(const std::vector<CueSample>& xs, double& q0_out, double& k_out) {
  double best_ll = -1e300;
  for (double q0 = -0.2; q0 <= 1.0; q0 += 0.005)
    for (double k = 1; k <= 80; k += 0.5) {
      double ll = 0;
      for (const auto& x : xs) {
        if (!x.found) continue;
        const double p = std::clamp(1 / (1 + std::exp(-k * (x.q - q0))), 1e-6, 1 - 1e-6);
        ll += x.err < 10 ? std::log(p) : std::log(1 - p);
      }
      if (ll > best_ll) best_ll = ll, q0_out = q0, k_out = k;
    }
}

/// The cue map's form: P(ok) = 1 / (1 + exp(-k s (q - q1 - q2 / s))), s = sqrt(mics - 1) (the
/// independent pairs): with more microphones diffuse noise's peak q falls as 1 / s and its
/// spread narrows as 1 / s. Maximum likelihood by grid search, coarse then fine.
double cue_map(double q, std::size_t mics, double q1, double q2, double k) {
  const double sq = std::sqrt(static_cast<double>(std::max<std::size_t>(mics, 2) - 1));
  return 1 / (1 + std::exp(-k * sq * (q - q1 - q2 / sq)));
}

void fit_cue_map(const std::vector<CueSample>& xs, double& q1_out, double& q2_out, double& k_out) {
  auto ll_of = [&](double q1, double q2, double k) {
    double ll = 0;
    for (const auto& x : xs) {
      if (!x.found) continue;
      const double p =
          std::clamp(cue_map(static_cast<double>(x.q), x.mics, q1, q2, k), 1e-6, 1 - 1e-6);
      ll += x.err < 10 ? std::log(p) : std::log(1 - p);
    }
    return ll;
  };
  double best = -1e300;
  for (double q1 = -0.3; q1 <= 0.8; q1 += 0.02)
    for (double q2 = 0; q2 <= 0.8; q2 += 0.02)
      for (double k = 2; k <= 80; k += 2) {
        const double ll = ll_of(q1, q2, k);
        if (ll > best) best = ll, q1_out = q1, q2_out = q2, k_out = k;
      }
  const double c1 = q1_out, c2 = q2_out, ck = k_out;
  for (double q1 = c1 - 0.02; q1 <= c1 + 0.02; q1 += 0.0025)
    for (double q2 = c2 - 0.02; q2 <= c2 + 0.02; q2 += 0.0025)
      for (double k = std::max(1.0, ck - 2); k <= ck + 2; k += 0.25) {
        const double ll = ll_of(q1, q2, k);
        if (ll > best) best = ll, q1_out = q1, q2_out = q2, k_out = k;
      }
}

void print_calibration(const char* title, const std::vector<CueSample>& xs, float CueSample::*conf,
                       bool frames_only) {
  std::printf(
      "\n%s\n| confidence | n | observed P(err < 10 deg) | median err deg |\n|---|---|---|---|\n",
      title);
  for (int b = 0; b < 10; ++b) {
    Cell c;
    for (const auto& x : xs) {
      // no frame, no cue; no bearing, nothing to calibrate (listen prints null)
      if (frames_only && (!x.decoded || !x.found)) continue;
      const double v = static_cast<double>(x.*conf);
      if (v >= b / 10.0 && (v < (b + 1) / 10.0 || (b == 9 && v <= 1.0))) c.add(x.err);
    }
    if (c.n)
      std::printf("| %.1f-%.1f | %d | %.2f | %.1f |\n", b / 10.0, (b + 1) / 10.0, c.n,
                  static_cast<double>(c.w10) / c.n, c.median());
  }
}

// The cue path's seed ranges (disjoint): `--cue --fit` fits the cue confidence map on the
// fitting seeds and prints it; `--cue` scores the library's map on the scoring seeds. Seed of
// array a, RT60 index ri, trial t: base + 1000 ri + t + g_seed_offset, t < trials <= 1000.
constexpr std::uint64_t kCueFitSeeds = 7;          // 7 .. 7 + 2999
constexpr std::uint64_t kCueScoreSeeds = 1000007;  // 1000007 .. 1000007 + 2999

/// The cue path as listen --array uses it: a default-profile phoneme message rendered in the
/// room, phonemes' receiver on channel 0, and CueLocator over the span and tones of each frame
/// the receiver reported, ok or damaged (listen --array gives damaged frames a bearing too).
/// Where the receiver reports nothing there is no cue and no bearing: nothing stands in.
/// Diffuse noise alone goes through the receiver the same way: a frame it reports there is a
/// false detection, and its bearing counts as wrong unless it lands near the scene's azimuth.
int run_cue(int trials, bool fit) {
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  const char* texts[] = {"B, come to me",  "hello robot", "stop",      "go left 2 m",
                         "where are you?", "battery low", "follow me", "ok"};
  const std::vector<ArrayCase> arrays = {{"2 mics 20 cm", ArrayGeometry::pair(0.2)},
                                         {"4 mics sq 15 cm", ArrayGeometry::square(0.15)},
                                         {"8 mics r 10 cm", ArrayGeometry::circle(8, 0.1)}};
  const double rt60s[] = {0.0, 0.3, 0.6};
  // 20 / 10 / 0 dB as the broadband sweep; -10 to -30 dB reach the receiver's limit.
  const double snrs[] = {20, 10, 0, -10, -20, -30};
  const auto t_start = std::chrono::steady_clock::now();
  const std::uint64_t base = fit ? kCueFitSeeds : kCueScoreSeeds;
  std::vector<CueSample> samples;  // one per reported frame
  std::vector<CueSample> scenes;   // one per scene and SNR: decoded or not
  std::size_t noise_runs = 0;
  std::vector<CueSample> noise_frames;
  for (const auto& ac : arrays) {
    CueLocator loc(ac.geo, CueLocator::default_config(kRate));
    for (std::size_t ri = 0; ri < 3; ++ri)
      for (int t = 0; t < trials; ++t) {
        const std::uint64_t seed = base + 1000 * ri + static_cast<std::uint64_t>(t) + g_seed_offset;
        std::mt19937_64 rng(seed);
        phonemes::Message m;
        m.from = 1;
        m.to = 2;
        m.text = texts[rng() % std::size(texts)];
        const auto msg = phonemes::synthesize(profile, m, kRate);
        // 0.2 s of silence before the call and 0.3 s after (the receiver hears it whole).
        std::vector<float> padded(static_cast<std::size_t>(0.2 * kRate), 0.0f);
        padded.insert(padded.end(), msg.channel[0].begin(), msg.channel[0].end());
        padded.resize(padded.size() + static_cast<std::size_t>(0.3 * kRate), 0.0f);
        const Scene sc = make_scene(ac.geo, rt60s[ri], padded, rng, seed);
        const auto noise = audio::diffuse_noise(sc.mics, sc.clean.frames(), kRate, seed + 5);
        // Every frame the receiver reports in `sound` gives one sample: the cue's bearing, raw
        // quality and both confidence maps (the broadband one as docs/DIRECTION.md gives it:
        // q0 0.28, k 7).
        const auto hear = [&](const audio::Buffer& sound, std::size_t si,
                              std::vector<CueSample>& into) {
          std::size_t reported = 0;
          for (const phonemes::Frame& f : phonemes::decode_buffer(profile, sound)) {
            CueSample x;
            x.mics = ac.geo.size();
            x.ri = ri;
            x.si = si;
            x.decoded = true;
            x.ok = f.ok;
            ++reported;
            if (const auto ev = loc.locate(sound, tools::cue_from_frame(f, kRate))) {
              const Doa& d = loc.last_doa();
              x.found = true;
              x.q = d.quality;
              x.conf = ev->confidence;
              x.broadband_conf = static_cast<float>(
                  1 / (1 + std::exp(-7 * (static_cast<double>(d.quality) - 0.28))));
              x.err = error_deg(ac.geo, d, sc.truth);
            }
            into.push_back(x);
          }
          return reported;
        };
        for (std::size_t si = 0; si < std::size(snrs); ++si) {
          CueSample scene;
          scene.mics = ac.geo.size();
          scene.ri = ri;
          scene.si = si;
          scene.decoded = hear(with_noise(sc, noise, snrs[si]), si, samples) > 0;
          scenes.push_back(scene);
        }
        {  // diffuse noise alone at the level of a 10 dB scene's noise
          audio::Buffer scaled = noise;
          const auto g = static_cast<float>(std::sqrt(sc.power / 10));
          for (std::size_t c = 0; c < scaled.channels(); ++c)
            for (std::size_t i = 0; i < scaled.frames(); ++i)
              scaled.channel[c][i] = g * noise.channel[c][i];
          ++noise_runs;
          hear(scaled, std::size(snrs), noise_frames);
        }
      }
    std::fflush(stdout);
  }
  std::vector<CueSample> all = samples;
  all.insert(all.end(), noise_frames.begin(), noise_frames.end());
  std::printf(
      "# cue path (listen --array): default profile, CueLocator SRP-PHAT narrowband at the 64 "
      "tones (+-1 bin), frames 1024 / hop 256, %d scenes per array and RT60, %s seeds %llu + "
      "1000 ri + t (t < %d), room %g x %g x %g m; only frames the receiver reported\n",
      trials, fit ? "fitting" : "scoring", static_cast<unsigned long long>(base + g_seed_offset),
      trials, g_room.x, g_room.y, g_room.z);
  std::size_t found = 0, ok10 = 0;
  for (const auto& x : all) found += x.found, ok10 += x.found && x.err < 10;
  std::printf(
      "reported frames: %zu (messages) + %zu (diffuse noise alone, %zu runs); with a "
      "bearing %zu, within 10 deg %zu\n",
      samples.size(), noise_frames.size(), noise_runs, found, ok10);
  if (fit) {
    double q0 = 0, k = 0;
    fit_logistic(all, q0, k);
    std::printf("\nlogistic fit, all reported frames (n = %zu): q0 = %.3f, k = %.1f\n", all.size(),
                q0, k);
    for (std::size_t mics : {2u, 4u, 8u}) {
      std::vector<CueSample> sub;
      for (const auto& x : all)
        if (x.mics == mics) sub.push_back(x);
      double a = 0, b = 0;
      fit_logistic(sub, a, b);
      std::printf("  %zu mics alone: q0 = %.3f, k = %.1f (n = %zu)\n", mics, a, b, sub.size());
    }
    double q1 = 0, q2 = 0, k1 = 0;
    fit_cue_map(all, q1, q2, k1);
    std::printf(
        "cue map fit (P = 1 / (1 + exp(-k s (q - q1 - q2 / s))), s = sqrt(mics - 1)): q1 = %.4f, "
        "q2 = %.4f, k = %.2f; midpoints q0 = %.3f (2 mics), %.3f (4), %.3f (8)\n",
        q1, q2, k1, q1 + q2, q1 + q2 / std::sqrt(3.0), q1 + q2 / std::sqrt(7.0));
    std::vector<float> qs;
    for (const auto& x : all)
      if (x.found) qs.push_back(x.q);
    std::sort(qs.begin(), qs.end());
    if (!qs.empty())
      std::printf(
          "quality of the reported frames' cues: min %.3f, 5th percentile %.3f, median "
          "%.3f; wrong (>= 10 deg):",
          static_cast<double>(qs.front()), static_cast<double>(qs[qs.size() / 20]),
          static_cast<double>(qs[qs.size() / 2]));
    for (const auto& x : all)
      if (x.found && x.err >= 10)
        std::printf(" q %.3f (%zu mics, err %.0f)", static_cast<double>(x.q), x.mics, x.err);
    std::printf("\n");
  } else {
    print_calibration(
        "the library's cue map (CueLocator) on the scoring seeds, every reported "
        "frame (messages at 20 to -30 dB and diffuse noise alone):",
        all, &CueSample::conf, true);
    for (std::size_t mics : {2u, 4u, 8u}) {
      std::vector<CueSample> sub;
      for (const auto& x : all)
        if (x.mics == mics) sub.push_back(x);
      char title[96];
      std::snprintf(title, sizeof title, "  %zu mics, the library's cue map:", mics);
      print_calibration(title, sub, &CueSample::conf, true);
    }
    print_calibration("the broadband map (q0 = 0.28, k = 7) for comparison:", all,
                      &CueSample::broadband_conf, true);
  }
  std::printf(
      "\naccuracy (within N deg counts the frames the receiver reported):\n"
      "| array | RT60 s | SNR dB | scenes | scenes with a frame | frames | within 5 deg | "
      "within 10 deg | median deg | median q |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (std::size_t a = 0; a < 3; ++a)
    for (std::size_t ri = 0; ri < 3; ++ri)
      for (std::size_t si = 0; si < std::size(snrs); ++si) {
        int n_scenes = 0, heard = 0;
        for (const auto& x : scenes)
          if (x.mics == arrays[a].geo.size() && x.ri == ri && x.si == si)
            ++n_scenes, heard += x.decoded;
        Cell c;
        std::vector<double> qs;
        for (const auto& x : samples)
          if (x.mics == arrays[a].geo.size() && x.ri == ri && x.si == si) {
            c.add(x.err);
            if (x.found) qs.push_back(static_cast<double>(x.q));
          }
        std::sort(qs.begin(), qs.end());
        const double q_med = qs.empty() ? NAN : qs[qs.size() / 2];
        if (c.n == 0) {
          std::printf("| %s | %.1f | %.0f | %d | 0 | 0 | - | - | - | - |\n", arrays[a].name,
                      rt60s[ri], snrs[si], n_scenes);
          continue;
        }
        std::printf("| %s | %.1f | %.0f | %d | %d | %d | %.0f %% | %.0f %% | %.1f | %.2f |\n",
                    arrays[a].name, rt60s[ri], snrs[si], n_scenes, heard, c.n, 100.0 * c.w5 / c.n,
                    100.0 * c.w10 / c.n, c.median(), q_med);
      }
  int high = 0;
  float cmax = 0;
  for (const auto& x : noise_frames)
    if (x.found) high += x.conf > 0.5f, cmax = std::max(cmax, x.conf);
  std::printf(
      "\ndiffuse noise alone (%zu runs): the receiver reported %zu frames, %d with confidence > "
      "0.5, max confidence %.3f\n",
      noise_runs, noise_frames.size(), high, static_cast<double>(cmax));
  std::printf("cue sweep time %.0f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 10;
  std::string estimator = "SRP-PHAT";
  bool quick = false, verbose = false, two_only = false, cue = false, fit = false;
  EstimatorConfig base;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--trials") && i + 1 < argc)
      trials = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--estimator") && i + 1 < argc)
      estimator = argv[++i];
    else if (!std::strcmp(argv[i], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[i], "--cue"))
      cue = true;
    else if (!std::strcmp(argv[i], "--fit"))
      fit = true;  // the fitting seeds, and print the fits

    else if (!std::strcmp(argv[i], "--verbose"))
      verbose = true;  // each two-source scene: truths and directions found
    else if (!std::strcmp(argv[i], "--two-sources-only"))
      two_only = true;
    else if (!std::strcmp(argv[i], "--onset-decay") && i + 1 < argc)
      base.onset_decay_s = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-diffuse-weighting"))
      base.diffuse_weighting = false;
    else if (!std::strcmp(argv[i], "--secondary-peak-ratio") && i + 1 < argc)
      base.secondary_peak_ratio = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--clean-peak-z") && i + 1 < argc)
      base.clean_peak_z = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--clean-strong-peak-z") && i + 1 < argc)
      base.clean_strong_peak_z = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--clean-peak-ratio") && i + 1 < argc)
      base.clean_peak_ratio = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--room") && i + 1 < argc)
      std::sscanf(argv[++i], "%lf,%lf,%lf", &g_room.x, &g_room.y, &g_room.z);
    else if (!std::strcmp(argv[i], "--seed-offset") && i + 1 < argc)
      g_seed_offset = std::strtoull(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::printf(
          "bench_direction [--trials N] [--estimator NAME] [--quick] [--verbose] "
          "[--two-sources-only] [--cue] [--fit (the fitting seeds)] "
          "[--onset-decay S] "
          "[--no-diffuse-weighting] [--secondary-peak-ratio R] [--clean-peak-z Z (0: ratio "
          "test alone)] [--clean-strong-peak-z Z] [--clean-peak-ratio R] [--room X,Y,Z (m, default "
          "8,6,3)] [--seed-offset N]\n");
      return 0;
    }
  }
  if (trials < 1 || trials > 50) {
    std::fprintf(stderr, "bench_direction: --trials must be 1..50 (the seed ranges' size)\n");
    return 2;
  }
  if (cue) return run_cue(trials, fit);
  const std::vector<ArrayCase> arrays = {{"2 mics 20 cm", ArrayGeometry::pair(0.2)},
                                         {"4 mics sq 15 cm", ArrayGeometry::square(0.15)},
                                         {"8 mics r 10 cm", ArrayGeometry::circle(8, 0.1)}};
  const double rt60s[] = {0.0, 0.3, 0.6};
  const double snrs[] = {20, 10, 0};
  const char* signals[] = {"bursts", "speech", "tones"};
  std::printf(
      "# direction accuracy: estimator %s, %d trials per cell, whole 1.3 s clips, onset decay %g "
      "s, diffuse weighting %s, room %g x %g x %g m, seed offset %llu\n",
      estimator.c_str(), trials, base.onset_decay_s, base.diffuse_weighting ? "on" : "off",
      g_room.x, g_room.y, g_room.z, static_cast<unsigned long long>(g_seed_offset));
  std::printf(
      "| array | RT60 s | SNR dB | signal | n | within 5 deg | within 10 deg | median deg |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  Calib calib;
  Cell clip_all, clip_pair, tones_all;
  int single_clips = 0, false_second = 0;
  std::vector<double> sweep_ms;
  const auto t_start = std::chrono::steady_clock::now();
  for (const auto& ac : arrays) {
    if (two_only) break;
    auto est = make_estimator(estimator, ac.geo, base);
    EstimatorConfig two_cfg = base;
    two_cfg.max_sources = 2;
    auto est2 = make_estimator(estimator, ac.geo, two_cfg);
    Cell worst_cells[3][3][3];
    for (std::size_t ri = 0; ri < 3; ++ri) {
      for (int s = 0; s < 3; ++s) {
        for (int t = 0; t < trials; ++t) {
          const std::uint64_t seed = 1000 * ri + 100 * static_cast<std::uint64_t>(s) +
                                     (fit ? kFitTrial0 : kScoreTrial0) +
                                     static_cast<std::uint64_t>(t) + 7 + g_seed_offset;
          std::mt19937_64 rng(seed);
          const auto sig = signal_of(s, seed);
          const Scene sc = make_scene(ac.geo, rt60s[ri], sig, rng, seed);
          const auto noise = audio::diffuse_noise(sc.mics, sc.clean.frames(), kRate, seed + 5);
          for (std::size_t si = 0; si < 3; ++si) {
            const auto buf = with_noise(sc, noise, snrs[si]);
            View v(buf);
            const auto doas = est->locate(v.v, 0, buf.frames());
            const double e = doas.empty() ? 180.0 : error_deg(ac.geo, doas[0], sc.truth);
            worst_cells[ri][si][s].add(e);
            if (!doas.empty()) {
              calib.q_ok.push_back({doas[0].quality, e < 10});
              calib.conf_ok.push_back({doas[0].confidence, e < 10});
            }
            if (s == 2) tones_all.add(e);
            // With max_sources = 2 on a single source: a second direction is a false source
            // unless it is the mirror image (linear array) or within 20 degrees.
            {
              const auto d2s = est2->locate(v.v, 0, buf.frames());
              ++single_clips;
              for (std::size_t k = 1; k < d2s.size(); ++k)
                if (error_deg(ac.geo, d2s[k], sc.truth) > 20) {
                  ++false_second;
                  break;
                }
            }
            // 0.3 s clip from the direct sound's arrival.
            const std::size_t b0 = std::min(sc.onset, buf.frames() - 1);
            const std::size_t b1 =
                std::min(buf.frames(), b0 + static_cast<std::size_t>(0.3 * kRate));
            const auto d2 = est->locate(v.v, b0, b1);
            const double e2 = d2.empty() ? 180.0 : error_deg(ac.geo, d2[0], sc.truth);
            clip_all.add(e2);
            if (ac.geo.size() == 2) clip_pair.add(e2);
            if (!d2.empty()) {
              calib.q_ok.push_back({d2[0].quality, e2 < 10});
              calib.conf_ok.push_back({d2[0].confidence, e2 < 10});
            }
          }
        }
        if (quick) break;
      }
    }
    for (std::size_t ri = 0; ri < 3; ++ri)
      for (std::size_t si = 0; si < 3; ++si) {
        Cell all;
        for (int s = 0; s < 3; ++s) {
          Cell& c = worst_cells[ri][si][s];
          if (c.n == 0) continue;
          std::printf("| %s | %.1f | %.0f | %s | %d | %.0f %% | %.0f %% | %.1f |\n", ac.name,
                      rt60s[ri], snrs[si], signals[s], c.n, 100.0 * c.w5 / c.n, 100.0 * c.w10 / c.n,
                      c.median());
          for (double e : c.errs) all.add(e);
        }
        std::printf(
            "| **%s** | **%.1f** | **%.0f** | **all** | %d | **%.0f %%** | **%.0f %%** | **%.1f** "
            "|\n",
            ac.name, rt60s[ri], snrs[si], all.n, 100.0 * all.w5 / all.n, 100.0 * all.w10 / all.n,
            all.median());
      }
    std::fflush(stdout);
  }
  std::printf("\n0.3 s clips: %.0f %% within 10 deg overall (n=%d), %.0f %% for 2 mics (n=%d)\n",
              100.0 * clip_all.w10 / std::max(1, clip_all.n), clip_all.n,
              100.0 * clip_pair.w10 / std::max(1, clip_pair.n), clip_pair.n);
  std::printf(
      "false second source (max_sources = 2 on one source, whole clips): %.0f %% of clips "
      "(n=%d)\n",
      100.0 * false_second / std::max(1, single_clips), single_clips);
  std::printf(
      "tone sequences (whole clips, all arrays and conditions): %.0f %% within 10 deg (n=%d)\n",
      100.0 * tones_all.w10 / std::max(1, tones_all.n), tones_all.n);

  // Two sources >= 30 degrees apart, white-noise bursts, RT60 0.3 s, SNR 10 dB.
  for (const auto& ac : arrays) {
    if (ac.geo.size() == 8) continue;
    EstimatorConfig cfg = base;
    cfg.max_sources = 2;
    auto est = make_estimator(estimator, ac.geo, cfg);
    int found = 0, total = 0;
    for (int t = 0; t < trials * 2; ++t) {
      const std::uint64_t seed =
          (fit ? kTwoFitSeeds : kTwoScoreSeeds) + static_cast<std::uint64_t>(t) + g_seed_offset;
      std::mt19937_64 rng(seed);
      const auto u = [](std::mt19937_64& r) { return test::unit_uniform(r); };
      const Vec3 c{g_room.x / 2, g_room.y / 2, 1.2};
      const double a1 = (2 * u(rng) - 1) * std::numbers::pi;
      const double sep = deg_to_rad(30 + 150 * u(rng));
      const double a2 = wrap_pi(a1 + (u(rng) < 0.5 ? sep : -sep));
      audio::RoomConfig rc;
      rc.size_m = g_room;
      rc.rt60_s = 0.3;
      rc.speed_of_sound_m_s = speed_of_sound_m_s(20);
      const audio::ShoeboxRoom room(rc);
      const auto mics = place(ac.geo, c);
      const double r1 = 1 + 1.5 * u(rng), r2 = 1 + 1.5 * u(rng);
      auto b = room.render(mono(test::white(static_cast<std::size_t>(kClip * kRate), seed, 0.1f)),
                           {c.x + r1 * std::cos(a1), c.y + r1 * std::sin(a1), 1.3}, mics);
      const auto b2 =
          room.render(mono(test::white(static_cast<std::size_t>(kClip * kRate), seed + 1, 0.1f)),
                      {c.x + r2 * std::cos(a2), c.y + r2 * std::sin(a2), 1.3}, mics);
      for (std::size_t ch = 0; ch < b.channels(); ++ch)
        for (std::size_t i = 0; i < std::min(b.frames(), b2.frames()); ++i)
          b.channel[ch][i] += b2.channel[ch][i];
      Scene sc;
      sc.clean = b;
      sc.mics = mics;
      sc.power = audio::active_power(b.channel[0], kRate);
      const auto noisy =
          with_noise(sc, audio::diffuse_noise(mics, b.frames(), kRate, seed + 3), 10);
      View v(noisy);
      const auto doas = est->locate(v.v, 0, noisy.frames());
      for (double truth : {a1, a2}) {
        ++total;
        bool ok = false;
        for (const Doa& d : doas) ok = ok || error_deg(ac.geo, d, truth) < 10;
        found += ok;
      }
      if (verbose) {
        std::printf("two %s truth %.0f %.0f r %.1f %.1f:", ac.name, rad_to_deg(a1), rad_to_deg(a2),
                    r1, r2);
        for (const Doa& d : doas) std::printf(" %.0f(q%.2f)", rad_to_deg(d.azimuth_rad), d.quality);
        std::printf("\n");
      }
    }
    std::printf(
        "two sources (>= 30 deg apart, RT60 0.3 s, SNR 10 dB), %s: %.0f %% of sources found within "
        "10 deg (n=%d)\n",
        ac.name, 100.0 * found / total, total);
  }

  // A moving source at 45 deg/s for 30 s (4 and 8 mics), RT60 0.3 s, SNR 20 dB, white noise.
  for (const auto& ac : arrays) {
    if (ac.geo.size() == 2 || two_only) continue;
    const double seconds = quick ? 6 : 30, r = 2.0;
    audio::RoomConfig rc;
    rc.size_m = g_room;
    rc.rt60_s = 0.3;
    rc.speed_of_sound_m_s = speed_of_sound_m_s(20);
    const audio::ShoeboxRoom room(rc);
    const Vec3 c{g_room.x / 2, g_room.y / 2, 1.2};
    std::vector<audio::Waypoint> path;
    for (int i = 0; i <= static_cast<int>(seconds * 10); ++i) {
      const double t = i / 10.0, az = deg_to_rad(45 * t);
      path.push_back({t, {c.x + r * std::cos(az), c.y + r * std::sin(az), 1.4}});
    }
    const auto mics = place(ac.geo, c);
    auto buf = room.render_moving(
        mono(test::white(static_cast<std::size_t>(seconds * kRate), 77, 0.1f)), path, mics);
    Scene sc;
    sc.clean = buf;
    sc.mics = mics;
    sc.power = audio::active_power(buf.channel[0], kRate);
    buf = with_noise(sc, audio::diffuse_noise(mics, buf.frames(), kRate, 78), 20);
    auto est = make_estimator(estimator, ac.geo, base);
    Tracker tracker(ac.geo);
    struct Sink final : DoaSink {
      Tracker* tr;
      double sq = 0, first = -1;
      int n = 0;
      std::vector<int> ids;
      void on_estimate(const Estimate& e) noexcept override {
        BearingEvent ev[4];
        const std::size_t k = tr->update(e, ev);
        for (std::size_t i = 0; i < k; ++i) {
          const double t = e.time_s();
          if (first < 0) first = t;
          const double truth = deg_to_rad(45 * (t - 2.0 / 343.2));
          const double d = rad_to_deg(angle_distance(ev[i].azimuth_array_rad, truth));
          sq += d * d;
          ++n;
          if (ids.empty() || ids.back() != ev[i].track) ids.push_back(ev[i].track);
        }
      }
    } sink;
    sink.tr = &tracker;
    audio::BlockCutter cut(buf);
    while (auto* v = cut.next(480)) (void)est->process(*v, sink);
    std::printf(
        "moving source 45 deg/s, %.0f s, %s: RMS error %.2f deg over %d events, %zu identity "
        "switches, "
        "first bearing %.0f ms after the direct sound arrives\n",
        seconds, ac.name, std::sqrt(sink.sq / std::max(1, sink.n)), sink.n,
        sink.ids.empty() ? 0 : sink.ids.size() - 1, 1000 * (sink.first - 2.0 / 343.2));
  }

  // Calibration: observed P(error < 10 deg) per confidence bin, and a logistic fit on quality.
  std::printf(
      "\nconfidence calibration (all single-source estimates above):\n| confidence | n | observed "
      "P(err < 10 deg) |\n|---|---|---|\n");
  for (int b = 0; b < 10; ++b) {
    int n = 0, ok = 0;
    for (auto [c, k] : calib.conf_ok)
      if (static_cast<double>(c) >= b / 10.0 &&
          (static_cast<double>(c) < (b + 1) / 10.0 || (b == 9 && c <= 1.0f)))
        ++n, ok += k;
    if (n)
      std::printf("| %.1f-%.1f | %d | %.2f |\n", b / 10.0, (b + 1) / 10.0, n,
                  static_cast<double>(ok) / n);
  }
  double best_ll = -1e300, bq0 = 0, bk = 0;
  for (double q0 = -0.2; q0 <= 1.0; q0 += 0.01)
    for (double k = 1; k <= 80; k += 1) {
      double ll = 0;
      for (auto [q, ok] : calib.q_ok) {
        const double p = std::clamp(1 / (1 + std::exp(-k * (q - q0))), 1e-6, 1 - 1e-6);
        ll += ok ? std::log(p) : std::log(1 - p);
      }
      if (ll > best_ll) best_ll = ll, bq0 = q0, bk = k;
    }
  std::printf("logistic fit of P(err < 10 deg) on quality: q0 = %.2f, k = %.0f (n = %zu)\n", bq0,
              bk, calib.q_ok.size());
  std::printf("sweep time %.0f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count());
  return 0;
}
