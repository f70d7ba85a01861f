// Geometry, TDOA and each estimator against analytic plane and spherical waves.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "../../direction/src/pairs.hpp"  // white box: the coherent-to-diffuse estimate
#include "argonaut/direction.hpp"
#include "synth.hpp"

namespace argonaut::direction {
namespace {

constexpr double kRate = 48000;

double deg(double rad) {
  return rad_to_deg(rad);
}
double err_deg(double a, double b) {
  return deg(angle_distance(a, b));
}

TEST(Geometry, SpeedOfSoundFromTemperature) {
  EXPECT_NEAR(speed_of_sound_m_s(20), 343.2, 0.1);
  EXPECT_NEAR(speed_of_sound_m_s(0), 331.3, 1e-9);
  EXPECT_THROW((void)speed_of_sound_m_s(150), std::invalid_argument);
}

TEST(Geometry, WrapAndDistance) {
  EXPECT_NEAR(wrap_pi(3 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrap_pi(-std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(angle_distance(deg_to_rad(179), deg_to_rad(-179)), deg_to_rad(2), 1e-12);
}

TEST(Geometry, FactoriesAndTdoaMatchAnalyticDelays) {
  const auto sq = ArrayGeometry::square(0.15);
  ASSERT_EQ(sq.size(), 4u);
  EXPECT_FALSE(sq.is_linear());
  EXPECT_NEAR(sq.aperture_m(), 0.15 * std::sqrt(2.0), 1e-12);
  // Source straight ahead (+x): mics 0 and 3 (x = +h) hear it h / c earlier than 1 and 2.
  const double c = 343.0;
  EXPECT_NEAR(sq.tdoa_s(0, 1, 0.0, c), -0.15 / c, 1e-15);
  EXPECT_NEAR(sq.tdoa_s(0, 3, 0.0, c), 0.0, 1e-15);
  // From +y: mic 0 (y = +h) hears it before mic 3.
  EXPECT_NEAR(sq.tdoa_s(0, 3, std::numbers::pi / 2, c), -0.15 / c, 1e-15);
  const auto ci = ArrayGeometry::circle(8, 0.1);
  EXPECT_NEAR(ci.mic(2).y, 0.1, 1e-12);
  EXPECT_NEAR(ci.aperture_m(), 0.2, 1e-12);
  const auto pr = ArrayGeometry::pair(0.2);
  EXPECT_TRUE(pr.is_linear());
  EXPECT_NEAR(std::abs(pr.axis_rad()), std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(pr.mirror(deg_to_rad(30)), deg_to_rad(150), 1e-12);
  EXPECT_TRUE(pr.on_reported_side(deg_to_rad(30)));
  EXPECT_FALSE(pr.on_reported_side(deg_to_rad(150)));
  EXPECT_THROW(ArrayGeometry({{0, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(ArrayGeometry({{0, 0, 0}, {0, 0, 0.0001}}), std::invalid_argument);
}

TEST(Geometry, JsonRoundTripAndErrors) {
  const auto g = ArrayGeometry::from_json(
      R"({"name": "x", "mics": [[0.1, 0, 0], [0, 0.1, 0], [-0.1, 0, 0]],
          "mount": {"x_m": 0.2, "yaw_deg": 90}})");
  EXPECT_EQ(g.size(), 3u);
  EXPECT_NEAR(g.mount().yaw_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(g.mount().x_m, 0.2, 1e-12);
  const auto back = ArrayGeometry::from_json(g.to_json());
  EXPECT_NEAR(back.mic(1).y, 0.1, 1e-9);
  EXPECT_NEAR(array_to_robot(0.0, g.mount()), std::numbers::pi / 2, 1e-12);
  EXPECT_THROW((void)ArrayGeometry::from_json("{"), std::invalid_argument);
  EXPECT_THROW((void)ArrayGeometry::from_json(R"({"mic": []})"), std::invalid_argument);
  EXPECT_THROW((void)ArrayGeometry::from_json(R"({"mics": [[0, "a", 0], [1, 0, 0]]})"),
               std::invalid_argument);
  EXPECT_THROW((void)ArrayGeometry::from_json_file("/nonexistent/a.json"), std::invalid_argument);
}

// The coherent-to-diffuse ratio is recovered exactly from the model's coherence
// (n + CDR e^{j phi}) / (1 + CDR) for any direction phase phi and diffuse coherence n, and a
// purely diffuse field gives 0.
TEST(GccPhat, CoherentToDiffuseRatioOfTheModel) {
  for (const float n : {0.0f, 0.3f, 0.8f, 0.95f})
    for (const float phi : {0.0f, 0.5f, 1.5f, 3.0f}) {
      EXPECT_NEAR(detail::coherent_to_diffuse(n, 0.0f, n), 0.0f, 1e-3f) << n;
      for (const float cdr : {0.1f, 1.0f, 10.0f, 50.0f}) {
        const std::complex<float> x = (n + cdr * std::polar(1.0f, phi)) / (1.0f + cdr);
        EXPECT_NEAR(detail::coherent_to_diffuse(x.real(), x.imag(), n), cdr, 0.02f * cdr + 1e-3f)
            << "n " << n << " phi " << phi << " cdr " << cdr;
      }
    }
  // Full coherence (one frame): finite and large.
  const float one = detail::coherent_to_diffuse(1.0f, 0.0f, 0.2f);
  EXPECT_TRUE(std::isfinite(one));
  EXPECT_GT(one, 100.0f);
}

TEST(GccPhat, PairDelayMatchesAnalyticTdoa) {
  const auto pr = ArrayGeometry::pair(0.2);
  const auto src = test::white(24000, 1);
  for (double az_deg : {-70.0, -20.0, 0.0, 35.0, 80.0}) {
    const double az = deg_to_rad(az_deg);
    const auto buf = test::plane_wave(pr, src, az, kRate);
    GccPhat est(pr);
    const float* ptrs[2] = {buf.channel[0].data(), buf.channel[1].data()};
    audio::BlockView v{std::span<const float* const>(ptrs, 2), buf.frames(), kRate};
    const auto doas = est.locate(v, 0, buf.frames());
    ASSERT_EQ(doas.size(), 1u) << az_deg;
    const double expected = pr.tdoa_s(0, 1, az, est.speed_of_sound());
    EXPECT_NEAR(est.tdoas_s()[0] * kRate, expected * kRate, 0.05) << az_deg;
    EXPECT_TRUE(doas[0].mirrored);
    EXPECT_LT(err_deg(doas[0].azimuth_rad, az), 1.0) << az_deg;
  }
  // From behind: reported as the mirror image, flagged.
  const auto buf = test::plane_wave(pr, src, deg_to_rad(150), kRate);
  GccPhat est(pr);
  const float* ptrs[2] = {buf.channel[0].data(), buf.channel[1].data()};
  audio::BlockView v{std::span<const float* const>(ptrs, 2), buf.frames(), kRate};
  const auto doas = est.locate(v, 0, buf.frames());
  ASSERT_EQ(doas.size(), 1u);
  EXPECT_LT(err_deg(doas[0].azimuth_rad, deg_to_rad(30)), 1.0);
}

struct Case {
  const char* name;
  ArrayGeometry geo;
};

std::vector<Case> arrays() {
  return {{"square", ArrayGeometry::square(0.15)}, {"circle8", ArrayGeometry::circle(8, 0.1)}};
}

audio::BlockView view_of(const audio::Buffer& b, std::vector<const float*>& ptrs) {
  ptrs.clear();
  for (const auto& ch : b.channel) ptrs.push_back(ch.data());
  return {std::span<const float* const>(ptrs.data(), ptrs.size()), b.frames(), b.sample_rate_hz};
}

TEST(Estimators, PlaneWaveAllAzimuths) {
  const auto src = test::white(6000, 2);
  const char* names[] = {"SRP-PHAT", "GCC-PHAT", "NormMUSIC", "MUSIC"};
  for (const auto& a : arrays()) {
    std::vector<std::unique_ptr<Estimator>> est;
    for (const char* name : names) est.push_back(make_estimator(name, a.geo));
    double worst[4] = {};
    for (double az_deg = -175; az_deg <= 180; az_deg += 25) {
      const double az = deg_to_rad(az_deg);
      const auto buf = test::plane_wave(a.geo, src, az, kRate);
      std::vector<const float*> ptrs;
      for (std::size_t k = 0; k < est.size(); ++k) {
        const auto doas = est[k]->locate(view_of(buf, ptrs), 0, buf.frames());
        ASSERT_FALSE(doas.empty()) << a.name << " " << names[k] << " " << az_deg;
        worst[k] = std::max(worst[k], err_deg(doas[0].azimuth_rad, az));
        EXPECT_FALSE(doas[0].mirrored);
        EXPECT_GT(doas[0].confidence, 0.8f) << a.name << " " << names[k] << " " << az_deg;
      }
    }
    for (std::size_t k = 0; k < est.size(); ++k)
      EXPECT_LT(worst[k], 1.0) << a.name << " " << names[k];
  }
}

TEST(Estimators, SphericalWaveOneMetre) {
  const auto src = test::white(12000, 3);
  const auto geo = ArrayGeometry::square(0.15);
  SrpPhat est(geo);
  for (double az_deg : {10.0, 100.0, -120.0}) {
    const double az = deg_to_rad(az_deg);
    const auto buf = test::spherical_wave(geo, src, {std::cos(az), std::sin(az), 0.2}, kRate);
    std::vector<const float*> ptrs;
    const auto doas = est.locate(view_of(buf, ptrs), 0, buf.frames());
    ASSERT_FALSE(doas.empty());
    EXPECT_LT(err_deg(doas[0].azimuth_rad, az), 2.0) << az_deg;
  }
}

TEST(Estimators, PairMirroredSrp) {
  const auto geo = ArrayGeometry::pair(0.2);
  const auto src = test::white(12000, 4);
  SrpPhat est(geo);
  for (double az_deg : {-60.0, 20.0, 120.0}) {
    const double az = deg_to_rad(az_deg);
    const auto buf = test::plane_wave(geo, src, az, kRate);
    std::vector<const float*> ptrs;
    const auto doas = est.locate(view_of(buf, ptrs), 0, buf.frames());
    ASSERT_FALSE(doas.empty());
    EXPECT_TRUE(doas[0].mirrored);
    const double e =
        std::min(err_deg(doas[0].azimuth_rad, az), err_deg(doas[0].azimuth_rad, geo.mirror(az)));
    EXPECT_LT(e, 1.5) << az_deg;
    EXPECT_TRUE(geo.on_reported_side(doas[0].azimuth_rad));
  }
}

TEST(Estimators, TwoSimultaneousSources) {
  const auto geo = ArrayGeometry::square(0.15);
  EstimatorConfig cfg;
  cfg.max_sources = 2;
  const double a1 = deg_to_rad(40), a2 = deg_to_rad(-75);
  const auto b1 = test::plane_wave(geo, test::white(24000, 5), a1, kRate);
  const auto b2 = test::plane_wave(geo, test::white(24000, 6), a2, kRate);
  audio::Buffer mix = b1;
  for (std::size_t c = 0; c < mix.channels(); ++c)
    for (std::size_t i = 0; i < mix.frames(); ++i) mix.channel[c][i] += b2.channel[c][i];
  for (const char* name : {"SRP-PHAT", "NormMUSIC"}) {
    auto est = make_estimator(name, geo, cfg);
    std::vector<const float*> ptrs;
    const auto doas = est->locate(view_of(mix, ptrs), 0, mix.frames());
    ASSERT_EQ(doas.size(), 2u) << name;
    const double e1 = std::min(err_deg(doas[0].azimuth_rad, a1), err_deg(doas[1].azimuth_rad, a1));
    const double e2 = std::min(err_deg(doas[0].azimuth_rad, a2), err_deg(doas[1].azimuth_rad, a2));
    EXPECT_LT(e1, 5.0) << name;
    EXPECT_LT(e2, 5.0) << name;
  }
}

TEST(Estimators, NarrowbandMusicAtTones) {
  const auto geo = ArrayGeometry::circle(8, 0.1);
  std::vector<float> tones;
  const auto src = test::tone_sequence(8, 0.05, 1000, 4000, kRate, 7, &tones);
  const double az = deg_to_rad(-130);
  const auto buf = test::plane_wave(geo, src, az, kRate);
  Music est(geo, {}, MusicOptions{.normalise = true, .tones_hz = tones});
  std::vector<const float*> ptrs;
  const auto doas = est.locate(view_of(buf, ptrs), 0, buf.frames());
  ASSERT_FALSE(doas.empty());
  EXPECT_LT(err_deg(doas[0].azimuth_rad, az), 2.0);
  // SRP-PHAT restricted to the same tones through a Band.
  SrpPhat srp(geo);
  const auto d2 = srp.locate(view_of(buf, ptrs), 0, buf.frames(), Band{.tones_hz = tones});
  ASSERT_FALSE(d2.empty());
  EXPECT_LT(err_deg(d2[0].azimuth_rad, az), 2.0);
}

struct Sink final : DoaSink {
  std::vector<test::Collected> got;
  void on_estimate(const Estimate& e) noexcept override {
    got.push_back({e.time_s(), std::vector<Doa>(e.doas.begin(), e.doas.end())});
  }
};

TEST(Estimators, StreamingHopsAnyBlockSize) {
  const auto geo = ArrayGeometry::square(0.15);
  const auto buf = test::plane_wave(geo, test::white(48000, 8), deg_to_rad(60), kRate);
  for (std::size_t block : {1u, 100u, 768u, 5000u}) {
    SrpPhat est(geo);
    Sink sink;
    audio::BlockCutter cut(buf);
    while (auto* v = cut.next(block)) ASSERT_FALSE(est.process(*v, sink));
    const std::size_t hops = (buf.frames() - 1024) / 768 + 1;
    EXPECT_EQ(sink.got.size(), hops) << block;
    std::size_t good = 0;
    for (const auto& c : sink.got)
      good += !c.doas.empty() && err_deg(c.doas[0].azimuth_rad, deg_to_rad(60)) < 2.0;
    EXPECT_GE(good, hops - 2) << block;
  }
}

}  // namespace
}  // namespace argonaut::direction
