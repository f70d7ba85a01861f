#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gtest/gtest.h>

#include "argonaut/motion.hpp"

using namespace argonaut::motion;

namespace {
const DriveGeometry kG{0.05, 0.15};
const WheelLimits kLim{20};

std::vector<Pose> ten_poses() {
  std::vector<Pose> poses;
  for (int i = 1; i <= 10; ++i)
    poses.push_back(
        {0.6 * i, 0.4 * std::sin(0.8 * i), std::atan(0.4 * 0.8 * std::cos(0.8 * i) / 0.6)});
  return poses;
}
Trajectory ten_pose_path() {
  SolverOptions o;
  o.limits.max_rad_s = 0.8 * kLim.max_rad_s;  // leave headroom for the feedback
  const auto poses = ten_poses();
  auto plan = plan_through(kG, {}, {0, 0}, poses, 0.4, o);
  EXPECT_TRUE(plan.ok());
  return plan.trajectory;
}
}  // namespace

TEST(MotionController, NominalPlantTracksWithin10Microns) {
  const Trajectory ref = ten_pose_path();
  const SimResult r = simulate_closed_loop(kG, ref, kLim, {}, {}, 0.01);
  EXPECT_LE(r.max_tracking_error_m, 1e-5) << r.max_tracking_error_m;
  EXPECT_LE(r.max_wheel_rad_s, kLim.max_rad_s);
}

TEST(MotionController, RadiusErrorWithExternalLocaliserUnder1mm) {
  Trajectory ref;
  ref.append(Segment(kG, {}, {0, 0}, {7, 9}, 1.0));
  ref.append(Segment(kG, ref.segments().back().end_pose(), {7, 9}, {7, 9}, 20.0));
  PlantModel plant;
  plant.left_radius_error = 0.02;
  const SimResult fb = simulate_closed_loop(kG, ref, kLim, {}, plant, 0.01);
  EXPECT_LE(fb.steady_cross_track_m, 1e-3) << fb.steady_cross_track_m;
  ControllerConfig pure;
  pure.position_feedback = false;
  const SimResult dir = simulate_closed_loop(kG, ref, kLim, pure, plant, 0.01);
  EXPECT_GT(dir.steady_cross_track_m, 5 * fb.steady_cross_track_m);
  plant.external_localiser = false;
  const SimResult odo = simulate_closed_loop(kG, ref, kLim, {}, plant, 0.01);
  EXPECT_GT(odo.odometry_drift_m, 0.01);  // odometry alone cannot see the radius error
  RecordProperty("pure_direction_steady_m", std::to_string(dir.steady_cross_track_m));
  RecordProperty("odometry_drift_m", std::to_string(odo.odometry_drift_m));
}

TEST(MotionController, NoChatteringAsErrorVanishes) {
  Trajectory ref;
  ref.append(Segment::line(kG, {}, 4.0, 0.4));
  const Pose start{0, 0.0, 0.02};
  auto flips_of = [](const SimResult& r, std::size_t& min_gap) {
    int flips = 0;
    double prev = 0;
    std::size_t last = 0;
    min_gap = 1000000;
    for (std::size_t i = 0; i + 1 < r.samples.size(); ++i) {
      const double d = r.samples[i].command.right_rad_s - r.samples[i].command.left_rad_s;
      if (std::abs(d) > 1e-9 && prev * d < 0) {
        ++flips;
        if (flips > 1) min_gap = std::min(min_gap, i - last);
        last = i;
      }
      if (std::abs(d) > 1e-9) prev = d;
    }
    return flips;
  };
  // Pure direction tracker: the heading error decays without a single sign change.
  ControllerConfig pure;
  pure.position_feedback = false;
  std::size_t gap = 0;
  const SimResult rp = simulate_closed_loop(kG, ref, kLim, pure, {}, 0.01, 0, &start);
  EXPECT_EQ(flips_of(rp, gap), 0);
  // With position feedback the lateral loop may overshoot slowly, but never alternates from one
  // period to the next (chattering).
  const SimResult r = simulate_closed_loop(kG, ref, kLim, {}, {}, 0.01, 0, &start);
  flips_of(r, gap);
  EXPECT_GT(gap, 20u);
  const auto& last = r.samples[r.samples.size() - 2].command;
  EXPECT_NEAR(last.right_rad_s - last.left_rad_s, 0, 1e-3);
  TrackingController c(kG, kLim, {}, 0.01);
  // shape of (9) kept above the smoothing threshold
  EXPECT_NEAR(c.shaped(0.5), std::max(6 * 0.5, 1.5 * std::sqrt(0.5)), 1e-12);
  EXPECT_LT(c.shaped(c.smoothing_rad() / 2) * 0.01, c.smoothing_rad());
}

TEST(MotionController, PerWheelLimitKeepsCurvature) {
  Trajectory ref;
  ref.append(Segment(kG, {}, {18, 19}, {18, 19}, 2.0));
  const Pose start{0, 0.2, 0.3};  // big error: feedback wants more than the limit
  const SimResult r = simulate_closed_loop(kG, ref, kLim, {}, {}, 0.01, 0, &start);
  EXPECT_LE(r.max_wheel_rad_s, kLim.max_rad_s + 1e-12);
  TrackingController c(kG, kLim, {}, 0.01);
  const WheelCommand cmd = c.step(ref, 0.0, {0, 0.05, 0.0});
  EXPECT_LE(std::max(std::abs(cmd.wheels.left_rad_s), std::abs(cmd.wheels.right_rad_s)),
            20 + 1e-12);
}

TEST(MotionController, TenPosePathWithImperfectPlant) {
  const Trajectory ref = ten_pose_path();
  PlantModel plant;
  plant.left_radius_error = 0.02;
  plant.wheel_noise_rad_s = 0.2;
  plant.localiser_noise_m = 0.002;
  plant.localiser_noise_rad = 0.002;
  const SimResult r = simulate_closed_loop(kG, ref, kLim, {}, plant, 0.01);
  EXPECT_LE(r.rms_cross_track_m, 0.02);
  EXPECT_LE(r.max_cross_track_m, 0.05);
  EXPECT_LE(r.max_wheel_rad_s, kLim.max_rad_s + 1e-12);
}

TEST(MotionController, BadParametersThrow) {
  ControllerConfig c;
  c.k1_1_s = -1;
  EXPECT_THROW(TrackingController(kG, kLim, c, 0.01), std::invalid_argument);
  EXPECT_THROW(TrackingController(kG, kLim, {}, 0.0), std::invalid_argument);
  EXPECT_THROW(TrackingController(kG, WheelLimits{0}, {}, 0.01), std::invalid_argument);
}
