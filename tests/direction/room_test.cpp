// Each estimator on rooms simulated by audio's ShoeboxRoom (image sources + diffuse tail), with
// diffuse noise, asserted error bounds; a moving source through the tracker.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "argonaut/audio/channel_sim.hpp"
#include "argonaut/direction.hpp"
#include "synth.hpp"

namespace argonaut::direction {
namespace {

constexpr double kRate = 48000;
double err_deg(double a, double b) {
  return rad_to_deg(angle_distance(a, b));
}

audio::BlockView view_of(const audio::Buffer& b, std::vector<const float*>& ptrs) {
  ptrs.clear();
  for (const auto& ch : b.channel) ptrs.push_back(ch.data());
  return {std::span<const float* const>(ptrs.data(), ptrs.size()), b.frames(), b.sample_rate_hz};
}

std::vector<Vec3> place(const ArrayGeometry& geo, Vec3 at) {
  std::vector<Vec3> m;
  for (const Vec3& p : geo.mics()) m.push_back({at.x + p.x, at.y + p.y, at.z + p.z});
  return m;
}

/// Renders white noise from azimuth az at distance r into a 7 x 6 x 3 m room, adds diffuse
/// noise at snr_db against the received signal's power.
audio::Buffer render(const ArrayGeometry& geo, double az, double r, double rt60, double snr_db,
                     std::uint64_t seed, double seconds = 0.5) {
  audio::RoomConfig rc;
  rc.size_m = {7, 6, 3};
  rc.rt60_s = rt60;
  rc.speed_of_sound_m_s = speed_of_sound_m_s(20);
  rc.seed = seed;
  const audio::ShoeboxRoom room(rc);
  const Vec3 centre{3.2, 2.8, 1.2};
  audio::Buffer src(1, static_cast<std::size_t>(seconds * kRate), kRate);
  src.channel[0] = test::white(src.frames(), seed, 0.1f);
  const Vec3 pos{centre.x + r * std::cos(az), centre.y + r * std::sin(az), 1.4};
  audio::Buffer out = room.render(src, pos, place(geo, centre));
  double p = 0;
  for (const auto& ch : out.channel)
    for (float v : ch) p += static_cast<double>(v) * v;
  p /= static_cast<double>(out.channels() * out.frames());
  const auto noise = audio::diffuse_noise(place(geo, centre), out.frames(), kRate, seed + 99);
  const auto g = static_cast<float>(std::sqrt(p / std::pow(10.0, snr_db / 10)));
  for (std::size_t c = 0; c < out.channels(); ++c)
    for (std::size_t i = 0; i < out.frames(); ++i) out.channel[c][i] += g * noise.channel[c][i];
  return out;
}

/// Renders `source` from azimuth az at distance r in a room of the given size, with diffuse
/// noise at snr_db against the received signal's active power (microphone 0).
audio::Buffer render_signal(const ArrayGeometry& geo, const std::vector<float>& source, Vec3 size,
                            Vec3 centre, double az, double r, double rt60, double snr_db,
                            std::uint64_t seed) {
  audio::RoomConfig rc;
  rc.size_m = size;
  rc.rt60_s = rt60;
  rc.speed_of_sound_m_s = speed_of_sound_m_s(20);
  rc.seed = seed;
  const audio::ShoeboxRoom room(rc);
  audio::Buffer src(1, source.size(), kRate);
  src.channel[0] = source;
  const Vec3 pos{centre.x + r * std::cos(az), centre.y + r * std::sin(az), 1.5};
  audio::Buffer out = room.render(src, pos, place(geo, centre));
  const double p = audio::active_power(out.channel[0], kRate);
  const auto noise = audio::diffuse_noise(place(geo, centre), out.frames(), kRate, seed + 99);
  const auto g = static_cast<float>(std::sqrt(p / std::pow(10.0, snr_db / 10)));
  for (std::size_t c = 0; c < out.channels(); ++c)
    for (std::size_t i = 0; i < out.frames(); ++i) out.channel[c][i] += g * noise.channel[c][i];
  return out;
}

struct WeightingScores {
  double sum_err_deg[4] = {};
  int within5[4] = {};
};

/// Plain SRP-PHAT (both weightings off), onset weighting only, diffuse weighting only, both
/// (the default) on the same rooms: a 4-mic square in a 6 x 5 x 2.7 m room, `trials` sources
/// 1.2-1.9 m away at azimuths 45 degrees apart.
WeightingScores score_weightings(const std::function<std::vector<float>(std::uint64_t)>& signal,
                                 double rt60, double snr_db, int trials) {
  const auto geo = ArrayGeometry::square(0.15);
  EstimatorConfig plain, onset_only, diffuse_only, both;
  plain.onset_decay_s = 0, plain.diffuse_weighting = false;
  onset_only.diffuse_weighting = false;
  diffuse_only.onset_decay_s = 0;
  SrpPhat est[4] = {SrpPhat(geo, plain), SrpPhat(geo, onset_only), SrpPhat(geo, diffuse_only),
                    SrpPhat(geo, both)};
  WeightingScores sc;
  for (int t = 0; t < trials; ++t) {
    const double az = deg_to_rad(-165 + 45.0 * t);
    const auto seed = 300 + static_cast<std::uint64_t>(t);
    const auto buf = render_signal(geo, signal(seed), {6, 5, 2.7}, {2.8, 2.4, 1.2}, az,
                                   1.2 + 0.1 * t, rt60, snr_db, seed);
    std::vector<const float*> p;
    for (int k = 0; k < 4; ++k) {
      const auto doas = est[k].locate(view_of(buf, p), 0, buf.frames());
      const double e = doas.empty() ? 180.0 : err_deg(doas[0].azimuth_rad, az);
      sc.sum_err_deg[k] += e;
      sc.within5[k] += e < 5 ? 1 : 0;
    }
  }
  for (int k = 0; k < 4; ++k)
    std::printf(
        "weighting %d (plain, onset, diffuse, both): mean error %.2f deg, %d of %d within "
        "5 deg\n",
        k, sc.sum_err_deg[k] / trials, sc.within5[k], trials);
  return sc;
}

// Direct-path (onset) weighting on the sound that suffers most from reverberation: a tone
// sequence (each tone a steady sinusoid whose room response is a standing-wave pattern) at
// RT60 0.5 s with diffuse noise at 10 dB. Each tone's onset carries the direct sound.
TEST(Room, OnsetWeightingBeatsPlainPhatOnTonesInReverberation) {
  const auto sc = score_weightings(
      [](std::uint64_t seed) { return test::tone_sequence(16, 0.05, 800, 4000, kRate, seed); }, 0.5,
      10, 8);
  EXPECT_LT(sc.sum_err_deg[1], 0.5 * sc.sum_err_deg[0]);  // onset alone
  EXPECT_GT(sc.within5[1], sc.within5[0]);
  EXPECT_LT(sc.sum_err_deg[3], 0.5 * sc.sum_err_deg[0]);  // the default
  EXPECT_GE(sc.within5[3], sc.within5[0]);
}

// Two white-noise sources 40-160 degrees apart (received levels within 3 dB) in an 8 x 6 x 3 m
// room at RT60 0.3 s with diffuse noise at 10 dB, max_sources = 2: the default (onset and
// diffuse weighting; beam-pattern subtraction between peaks, as for plain) finds every one, and
// no fewer than plain SRP-PHAT.
TEST(Room, TwoSourcesBothFound) {
  const auto geo = ArrayGeometry::square(0.15);
  EstimatorConfig plain, dflt;
  plain.onset_decay_s = 0, plain.diffuse_weighting = false;
  plain.max_sources = dflt.max_sources = 2;
  SrpPhat est[2] = {SrpPhat(geo, plain), SrpPhat(geo, dflt)};
  int found[2] = {}, total = 0;
  const Vec3 centre{4, 3, 1.2};
  for (int t = 0; t < 8; ++t) {
    const auto seed = 400 + static_cast<std::uint64_t>(t);
    const double a1 = deg_to_rad(-170 + 43.0 * t), a2 = a1 + deg_to_rad(40 + 17.0 * t);
    const double r1 = 1.4 + 0.05 * t, r2 = 1.9 - 0.05 * t;  // levels within 3 dB
    auto buf = render_signal(geo, test::white(static_cast<std::size_t>(0.6 * kRate), seed),
                             {8, 6, 3}, centre, a1, r1, 0.3, 60, seed);
    const auto b2 =
        render_signal(geo, test::white(static_cast<std::size_t>(0.6 * kRate), seed + 50), {8, 6, 3},
                      centre, a2, r2, 0.3, 60, seed + 50);
    for (std::size_t c = 0; c < buf.channels(); ++c)
      for (std::size_t i = 0; i < std::min(buf.frames(), b2.frames()); ++i)
        buf.channel[c][i] += b2.channel[c][i];
    const double p = audio::active_power(buf.channel[0], kRate);
    const auto noise = audio::diffuse_noise(place(geo, centre), buf.frames(), kRate, seed + 7);
    const auto g = static_cast<float>(std::sqrt(p / 10.0));
    for (std::size_t c = 0; c < buf.channels(); ++c)
      for (std::size_t i = 0; i < buf.frames(); ++i) buf.channel[c][i] += g * noise.channel[c][i];
    std::vector<const float*> ptrs;
    total += 2;
    for (int k = 0; k < 2; ++k) {
      const auto doas = est[k].locate(view_of(buf, ptrs), 0, buf.frames());
      for (double truth : {a1, a2}) {
        bool ok = false;
        for (const Doa& d : doas) ok = ok || err_deg(d.azimuth_rad, truth) < 10;
        found[k] += ok ? 1 : 0;
      }
    }
  }
  std::printf("two sources: plain %d, default %d of %d found within 10 deg\n", found[0], found[1],
              total);
  EXPECT_GE(found[1], found[0]);
  EXPECT_EQ(found[1], total);
}

TEST(Room, EachEstimatorWithinBounds) {
  const auto geo = ArrayGeometry::square(0.15);
  const char* names[] = {"SRP-PHAT", "GCC-PHAT", "NormMUSIC"};
  const double bound_deg[] = {5, 10, 5};
  std::vector<std::unique_ptr<Estimator>> est;
  for (const char* name : names) est.push_back(make_estimator(name, geo));
  int good[3] = {}, total = 0;
  for (int trial = 0; trial < 6; ++trial) {  // each room rendered once, for every estimator
    const double az = deg_to_rad(-170 + 57.0 * trial);
    const auto buf = render(geo, az, 1.5, 0.3, 10, 100 + static_cast<std::uint64_t>(trial));
    std::vector<const float*> p;
    ++total;
    for (std::size_t k = 0; k < 3; ++k) {
      const auto doas = est[k]->locate(view_of(buf, p), 0, buf.frames());
      good[k] += !doas.empty() && err_deg(doas[0].azimuth_rad, az) < bound_deg[k];
    }
  }
  for (std::size_t k = 0; k < 3; ++k) EXPECT_GE(good[k], total - 1) << names[k];
}

TEST(Room, PairMirrorAllowed) {
  const auto geo = ArrayGeometry::pair(0.2);
  SrpPhat est(geo);
  int good = 0;
  for (int trial = 0; trial < 5; ++trial) {
    const double az = deg_to_rad(-150 + 70.0 * trial);
    const auto buf = render(geo, az, 2.0, 0.3, 20, 200 + static_cast<std::uint64_t>(trial));
    std::vector<const float*> p;
    const auto doas = est.locate(view_of(buf, p), 0, buf.frames());
    if (doas.empty()) continue;
    EXPECT_TRUE(doas[0].mirrored);
    good += std::min(err_deg(doas[0].azimuth_rad, az),
                     err_deg(doas[0].azimuth_rad, geo.mirror(az))) < 10;
  }
  EXPECT_GE(good, 4);
}

TEST(Room, MovingSourceTrackedWithOneIdentity) {
  const auto geo = ArrayGeometry::circle(8, 0.1);
  audio::RoomConfig rc;
  rc.size_m = {7, 6, 3};
  rc.rt60_s = 0.3;
  rc.speed_of_sound_m_s = speed_of_sound_m_s(20);
  const audio::ShoeboxRoom room(rc);
  const Vec3 centre{3.5, 3.0, 1.2};
  const double seconds = 3, rate_deg_s = 45, r = 2.0;
  std::vector<audio::Waypoint> path;
  for (int i = 0; i <= 30; ++i) {
    const double t = seconds * i / 30.0, az = deg_to_rad(-60 + rate_deg_s * t);
    path.push_back({t, {centre.x + r * std::cos(az), centre.y + r * std::sin(az), 1.4}});
  }
  audio::Buffer src(1, static_cast<std::size_t>(seconds * kRate), kRate);
  src.channel[0] = test::white(src.frames(), 7, 0.1f);
  const auto buf = room.render_moving(src, path, place(geo, centre));
  SrpPhat est(geo);
  Tracker tracker(geo);
  struct Sink final : DoaSink {
    Tracker* tr;
    double sq = 0;
    int n = 0;
    double first_t = -1;
    void on_estimate(const Estimate& e) noexcept override {
      BearingEvent ev[4];
      const std::size_t k = tr->update(e, ev);
      const double t = e.time_s();
      for (std::size_t i = 0; i < k; ++i) {
        if (first_t < 0) first_t = t;
        if (t < 0.3 || t > 2.9) continue;  // skip the render's start and end
        // The sound heard at t left the source r / c earlier.
        const double truth = deg_to_rad(-60 + 45 * (t - 2.0 / 343.2));
        const double e_deg = rad_to_deg(angle_distance(ev[i].azimuth_array_rad, truth));
        sq += e_deg * e_deg;
        ++n;
      }
    }
  } sink;
  sink.tr = &tracker;
  audio::BlockCutter cut(buf);
  while (auto* v = cut.next(480)) ASSERT_FALSE(est.process(*v, sink));
  ASSERT_GT(sink.n, 100);
  EXPECT_LT(std::sqrt(sink.sq / sink.n), 5.0);
  EXPECT_LE(tracker.tracks_started(), 2u);
  EXPECT_LT(sink.first_t, 0.1 + 2.0 / 343.2 + 1024 / kRate);
}

}  // namespace
}  // namespace argonaut::direction

namespace argonaut::direction {
namespace {

// audio::diffuse_noise: unit variance, and the zero-lag correlation between two microphones d
// apart is the mean over the band of the diffuse coherence sinc(2 pi f d / c).
TEST(Room, DiffuseNoiseHasTheDiffuseCoherence) {
  const std::vector<Vec3> mics{{0, 0, 0}, {0.02, 0, 0}, {0, 0.02, 0}, {0, 0, 1.0}};
  const std::size_t frames = 1 << 16;
  const auto n = audio::diffuse_noise(mics, frames, kRate, 5);
  ASSERT_EQ(n.channels(), mics.size());
  ASSERT_EQ(n.frames(), frames);
  auto corr = [&](std::size_t a, std::size_t b) {
    double s = 0;
    for (std::size_t i = 0; i < frames; ++i)
      s += static_cast<double>(n.channel[a][i]) * n.channel[b][i];
    return s / static_cast<double>(frames);
  };
  for (std::size_t c = 0; c < mics.size(); ++c) EXPECT_NEAR(corr(c, c), 1.0, 0.03) << c;
  double expected = 0;  // mean of sinc over 0..fs/2 for d = 2 cm
  const int steps = 4000;
  for (int k = 1; k < steps; ++k) {
    const double x = 2 * std::numbers::pi * (kRate / 2) * k / steps * 0.02 / 343.0;
    expected += std::sin(x) / x / steps;
  }
  EXPECT_NEAR(corr(0, 1), expected, 0.03);
  EXPECT_NEAR(corr(0, 2), expected, 0.03);
  EXPECT_NEAR(corr(0, 3), 0.0, 0.03);  // 1 m apart: incoherent but for the lowest bins
  EXPECT_LT(corr(1, 2), expected);     // 2.8 cm apart: less coherent
  EXPECT_GT(corr(1, 2), 0.0);
  const auto again = audio::diffuse_noise(mics, frames, kRate, 5);
  EXPECT_EQ(again.channel[2], n.channel[2]);  // seeded
  EXPECT_THROW((void)audio::diffuse_noise({}, 10, kRate, 1), std::invalid_argument);
}

// The cue path's own confidence map (docs/DIRECTION.md, "Confidence"): a message-like tone
// sequence on the default phoneme profile's grid (66.7 Hz spacing, 667-4867 Hz, 15 ms
// fragments), 4-mic square, RT60 0.2 s, 20 dB diffuse noise: CueLocator's bearing is right and
// confident; diffuse noise alone over the same span and tones is not.
TEST(Cue, ConfidenceHighOnACleanRoomCueAndLowOnDiffuseNoise) {
  const auto geo = ArrayGeometry::square(0.15);
  const Vec3 size{8, 6, 3}, centre{3.7, 2.9, 1.2};
  CueLocator loc(geo, CueLocator::default_config(kRate));
  int confident = 0, noise_confident = 0;
  const double azimuths[] = {-150, -80, -20, 35, 100, 170};
  for (std::size_t t = 0; t < std::size(azimuths); ++t) {
    const std::uint64_t seed = 300 + t;
    std::mt19937_64 rng(seed);
    const auto frag = static_cast<std::size_t>(0.015 * kRate);
    std::vector<float> sig(80 * frag, 0.0f);
    for (std::size_t f = 0; f < 80; ++f) {
      const double hz = (10.0 + static_cast<double>(rng() % 64)) * (16000.0 / 240);
      for (std::size_t i = 0; i < frag; ++i) {
        const double ramp =
            std::min(1.0, static_cast<double>(std::min(i, frag - 1 - i)) / (0.0015 * kRate));
        sig[f * frag + i] = static_cast<float>(
            0.3 * ramp *
            std::sin(2 * std::numbers::pi * hz * static_cast<double>(f * frag + i) / kRate));
      }
    }
    const double az = deg_to_rad(azimuths[t]), r = 2.0;
    const auto buf = render_signal(geo, sig, size, centre, az, r, 0.2, 20, seed);
    Cue cue;
    const double dist = std::hypot(r, 0.3);
    cue.first_frame = static_cast<std::int64_t>(dist / speed_of_sound_m_s(20) * kRate);
    cue.end_frame = cue.first_frame + static_cast<std::int64_t>(sig.size());
    cue.sample_rate_hz = kRate;
    cue.band_low_hz = 633;
    cue.band_high_hz = 4900;
    for (std::size_t k = 0; k < 64; ++k)
      cue.tones_hz[cue.tone_count++] =
          static_cast<float>((10.0 + static_cast<double>(k)) * 16000.0 / 240);
    const auto b = loc.locate(buf, cue);
    ASSERT_TRUE(b) << "azimuth " << azimuths[t];
    EXPECT_LT(err_deg(b->azimuth_array_rad, az), 5.0) << "azimuth " << azimuths[t];
    confident += b->confidence > 0.8f;
    // Diffuse noise alone at the same level over the same span and tones.
    const auto noise = audio::diffuse_noise(place(geo, centre), buf.frames(), kRate, seed + 7);
    audio::Buffer n(geo.size(), buf.frames(), kRate);
    for (std::size_t c = 0; c < geo.size(); ++c)
      for (std::size_t i = 0; i < buf.frames(); ++i) n.channel[c][i] = 0.05f * noise.channel[c][i];
    const auto nb = loc.locate(n, cue);
    if (nb) {
      EXPECT_LT(nb->confidence, 0.5f) << "noise alone, seed " << seed;
      noise_confident += nb->confidence > 0.3f;
      std::printf("noise alone, seed %llu: confidence %.3f (q %.3f)\n",
                  static_cast<unsigned long long>(seed), static_cast<double>(nb->confidence),
                  static_cast<double>(loc.last_doa().quality));
    }
  }
  EXPECT_EQ(confident, static_cast<int>(std::size(azimuths)));
  EXPECT_LE(noise_confident, 1);
}

}  // namespace
}  // namespace argonaut::direction
