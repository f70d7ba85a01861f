// Every estimator (GCC-PHAT, SRP-PHAT with one and with two sources, MUSIC, NormMUSIC and the
// cue locator) on arrays of 2, 4 and 8 microphones from 1 cm to 100 m across, at two frame
// lengths and rates: each either refuses the array in its constructor (std::invalid_argument
// naming the limit, exactly when the array is wider than max_aperture_m()) or gives a finite
// bearing, through both the one-shot and the streaming paths, without reading out of bounds
// (this test runs in the ASan build). Where the array is accepted and at least 5 cm across, the
// bearing of a synthetic plane wave is right within a stated tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "argonaut/direction.hpp"
#include "synth.hpp"

namespace argonaut::direction {
namespace {

constexpr double kApertures_m[] = {0.01, 0.02, 0.05, 0.2, 1.0, 1.8, 2.0, 2.7, 10.0, 100.0};
constexpr double kSourceAz_rad = 0.7;  // 40 degrees: off the axis of the pair and the circles

/// 2 microphones: a pair on the y axis; 4 and 8: a circle of diameter `aperture_m`.
ArrayGeometry array_of(std::size_t mics, double aperture_m) {
  return mics == 2 ? ArrayGeometry::pair(aperture_m) : ArrayGeometry::circle(mics, aperture_m / 2);
}

/// The smallest error between az and the truth, allowing a linear array's mirror image.
double error_deg(const ArrayGeometry& geo, double az) {
  return rad_to_deg(
      std::min(angle_distance(az, kSourceAz_rad), angle_distance(geo.mirror(az), kSourceAz_rad)));
}

struct Case {
  const char* estimator;
  std::size_t sources;
  bool cue;  ///< through CueLocator at the tones of a tone sequence
};
constexpr Case kCases[] = {{"GCC-PHAT", 1, false}, {"SRP-PHAT", 1, false},  {"SRP-PHAT", 2, false},
                           {"MUSIC", 1, false},    {"NormMUSIC", 1, false}, {"SRP-PHAT", 1, true}};

struct Rate {
  double rate_hz;
  std::size_t frame;
};
constexpr Rate kRates[] = {{48000, 1024}, {16000, 512}};

/// Bearing tolerance (degrees) on a clean plane wave, for the arrays that are judged: every
/// accepted array of at least 5 cm for the broadband estimators, 5 cm to 1 m for the cue
/// (narrowband at 10 tones: a pair 2 m wide has grating lobes a few degrees apart at each
/// tone, and 10 tones do not always single out the true one: at 16 kHz it took one 42 degrees
/// off). The 1-2 cm arrays (delays of 1-3 samples) must only give a finite bearing.
double tolerance_deg(std::size_t mics) {
  return mics == 2 ? 4.0 : 3.0;
}
bool judged(const Case& k, double aperture_m) {
  return aperture_m >= 0.05 && (!k.cue || aperture_m <= 1.0);
}

struct Counter final : DoaSink {
  std::size_t estimates = 0, doas = 0;
  bool finite = true;
  void on_estimate(const Estimate& e) noexcept override {
    ++estimates;
    for (const Doa& d : e.doas) {
      ++doas;
      finite = finite && std::isfinite(d.azimuth_rad) && d.confidence >= 0 && d.confidence <= 1;
    }
  }
};

TEST(Aperture, EveryEstimatorRefusesOrLocatesAtEveryAperture) {
  std::size_t accepted = 0, refused = 0, judged_count = 0;
  for (const Rate& r : kRates) {
    // 0.4 s of white noise (broadband) and a tone sequence (cue), the same for every array.
    const std::vector<float> noise = test::white(static_cast<std::size_t>(0.3 * r.rate_hz), 11);
    std::vector<float> tones;
    const std::vector<float> melody =
        test::tone_sequence(10, 0.04, 1000, 0.3 * r.rate_hz, r.rate_hz, 12, &tones);
    for (std::size_t mics : {2u, 4u, 8u}) {
      for (double aperture : kApertures_m) {
        const ArrayGeometry geo = array_of(mics, aperture);
        const double limit = max_aperture_m(r.frame, r.rate_hz, 20);
        for (const Case& k : kCases) {
          SCOPED_TRACE(std::string(k.estimator) + (k.cue ? " cue" : "") + " sources " +
                       std::to_string(k.sources) + ", " + std::to_string(mics) + " mics, " +
                       std::to_string(aperture) + " m, " + std::to_string(r.rate_hz) + " Hz");
          EstimatorConfig cfg = k.cue ? CueLocator::default_config(r.rate_hz) : EstimatorConfig{};
          cfg.sample_rate_hz = r.rate_hz;
          cfg.frame_samples = r.frame;
          cfg.hop_samples = r.frame / 2;
          cfg.band_high_hz = std::min(cfg.band_high_hz, 0.45 * r.rate_hz);
          cfg.max_sources = k.sources;
          std::unique_ptr<Estimator> est;
          std::unique_ptr<CueLocator> loc;
          try {
            if (k.cue)
              loc = std::make_unique<CueLocator>(geo, cfg, k.estimator);
            else
              est = make_estimator(k.estimator, geo, cfg);
          } catch (const std::invalid_argument& e) {
            ++refused;
            EXPECT_GT(geo.aperture_m(), limit) << "refused an array within the limit: " << e.what();
            EXPECT_NE(std::string(e.what()).find("m across"), std::string::npos) << e.what();
            continue;
          }
          ++accepted;
          EXPECT_LE(geo.aperture_m(), limit) << "accepted an array wider than the limit";
          const audio::Buffer buf = test::plane_wave(geo, k.cue ? melody : noise, kSourceAz_rad,
                                                     r.rate_hz, speed_of_sound_m_s(20));
          double az = 0;
          bool found = false;
          if (k.cue) {
            Cue cue;
            cue.first_frame = 0;
            cue.end_frame = static_cast<std::int64_t>(buf.frames());
            cue.sample_rate_hz = r.rate_hz;
            cue.band_low_hz = 900;
            cue.band_high_hz = 0.31 * r.rate_hz;
            for (float t : tones)
              if (cue.tone_count < Cue::kMaxTones) cue.tones_hz[cue.tone_count++] = t;
            const auto ev = loc->locate(buf, cue);
            if (ev) {
              found = true;
              az = ev->azimuth_array_rad;
              EXPECT_TRUE(std::isfinite(ev->confidence));
            }
          } else {
            audio::BlockCutter whole(buf);
            const audio::BlockView* all = whole.next(buf.frames());
            ASSERT_NE(all, nullptr);
            const auto doas = est->locate(*all, 0, buf.frames());
            if (!doas.empty()) {
              found = true;
              az = doas.front().azimuth_rad;
            }
            // The streaming path on the first 4 frames of the same audio, in odd blocks.
            Counter sink;
            audio::BlockCutter cut(buf);
            for (std::size_t done = 0; done < 4 * r.frame;) {
              const audio::BlockView* v = cut.next(333);
              if (!v) break;
              done += v->frames;
              ASSERT_FALSE(est->process(*v, sink));
            }
            EXPECT_GT(sink.estimates, 0u);
            EXPECT_TRUE(sink.finite);
          }
          ASSERT_TRUE(std::isfinite(az));
          if (judged(k, aperture)) {
            ++judged_count;
            ASSERT_TRUE(found) << "no bearing on a clean plane wave";
            EXPECT_LE(error_deg(geo, az), tolerance_deg(mics))
                << "bearing " << rad_to_deg(az) << " deg";
          }
        }
      }
    }
  }
  // The sweep covers both outcomes.
  EXPECT_GT(accepted, 100u);
  EXPECT_GT(refused, 50u);
  EXPECT_GT(judged_count, 100u);
}

TEST(Aperture, RefusalNamesTheLimit) {
  EstimatorConfig cfg;  // 1024 samples at 48 kHz: 1.80 m at 20 degC
  EXPECT_NEAR(max_aperture_m(1024, 48000, 20), 252 * speed_of_sound_m_s(20) / 48000, 1e-9);
  try {
    (void)make_estimator("SRP-PHAT", ArrayGeometry::pair(100), cfg);
    FAIL() << "a 100 m pair was accepted with 1024-sample frames";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("100 m across"), std::string::npos) << m;
    EXPECT_NE(m.find("more than the 1.8 m"), std::string::npos) << m;
    EXPECT_NE(m.find("1024 samples"), std::string::npos) << m;
  }
  // The array of the issue, microphones at (+-1, 0) and (0, +-1): 2 m across, refused at
  // 1024 samples and 48 kHz, accepted with 2048-sample frames.
  const ArrayGeometry cross({{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}});
  EXPECT_THROW((void)SrpPhat(cross, cfg), std::invalid_argument);
  cfg.frame_samples = 2048;
  cfg.max_sources = 2;
  EXPECT_NO_THROW((void)SrpPhat(cross, cfg));
}

TEST(Aperture, ArrayJsonRejectsNonFiniteDuplicateAndCoincidentMicrophones) {
  auto rejects = [](const char* json, const char* needle) {
    try {
      (void)ArrayGeometry::from_json(json);
      ADD_FAILURE() << "accepted " << json;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << json << ": " << e.what();
    }
  };
  rejects(R"({"mics": [[0, 0, 0], [NaN, 0, 0]]})", "not JSON");
  rejects(R"({"mics": [[0, 0, 0], [1e999, 0, 0]]})", "");
  rejects(R"({"mics": [[0, 0, 0], [-1e999, 0, 0]]})", "");
  rejects(R"({"mics": [[0.1, 0, 0], [0.1, 0, 0]]})", "closer than 1 mm");
  rejects(R"({"mics": [[0.1, 0, 0], [0.1, 0.0005, 0]]})", "closer than 1 mm");
  rejects(R"({"mics": [[0, 0, 0], [0, 0, 0.5]]})", "no horizontal extent");
  rejects(R"({"mics": [[0, 0, 0], [0.1, 0, 0], [0.1, 0, 0]]})", "microphones 1 and 2");
  rejects(R"({"mics": [[0, 0, 0], [0.1, 0, "x"]]})", "non-number");
  rejects(R"({"mics": [[0, 0, 0], [0.1, 0, 0]], "mount": {"yaw_deg": 1e999}})", "");
  // Coordinates so large that distances overflow are refused by the estimators' aperture
  // limit, not read as a working array.
  const auto huge = ArrayGeometry::from_json(R"({"mics": [[-1e200, 0, 0], [1e200, 0, 0]]})");
  EXPECT_THROW((void)make_estimator("SRP-PHAT", huge), std::invalid_argument);
}

}  // namespace
}  // namespace argonaut::direction
