// Each estimator on rooms simulated by audio's ShoeboxRoom (image sources + diffuse tail), with
// diffuse noise, asserted error bounds; a moving source through the tracker.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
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
    for (std::size_t i = 0; i < frames; ++i) s += static_cast<double>(n.channel[a][i]) * n.channel[b][i];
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
  EXPECT_LT(corr(1, 2), expected);  // 2.8 cm apart: less coherent
  EXPECT_GT(corr(1, 2), 0.0);
  const auto again = audio::diffuse_noise(mics, frames, kRate, 5);
  EXPECT_EQ(again.channel[2], n.channel[2]);  // seeded
  EXPECT_THROW((void)audio::diffuse_noise({}, 10, kRate, 1), std::invalid_argument);
}

}  // namespace
}  // namespace argonaut::direction
