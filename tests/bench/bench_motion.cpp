// bench-main: motion
// Figures for docs/MOTION.md: spiral accuracy sweep against a long-double integration of (1),
// solver and evaluation speed (one core), controller and robot-train figures.
// Run: build/release/tests/bench/bench_motion
#include <chrono>
#include <cstring>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "../motion/reference.hpp"
#include "argonaut/motion.hpp"

using namespace argonaut::motion;
using Clock = std::chrono::steady_clock;

namespace {
// Uniform on [lo, hi) from 53 bits of mt19937 (the reference genrand_res53): the same numbers
// with every standard library, which std::uniform_real_distribution does not promise.
struct Uniform {
  double lo, hi;
  double operator()(std::mt19937& g) const {
    const double a = static_cast<double>(g() >> 5), b = static_cast<double>(g() >> 6);
    return lo + (hi - lo) * (a * 67108864.0 + b) / 9007199254740992.0;
  }
};
}  // namespace

// Thread CPU time per call: the machine is shared (2 cores, several builds), so wall-clock
// figures include time spent descheduled; CPU time is what one core spends on the call.
double cpu_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}
double g_wall_us = 0;  // wall-clock of the last time_us, for reference
template <typename F>
double time_us(F&& f, int reps) {
  for (int i = 0; i < reps / 10 + 1; ++i) f(i);
  const auto w0 = Clock::now();
  const double t0 = cpu_now_us();
  for (int i = 0; i < reps; ++i) f(i);
  g_wall_us = std::chrono::duration<double, std::micro>(Clock::now() - w0).count() / reps;
  return (cpu_now_us() - t0) / reps;
}
static volatile double sink;

int main(int argc, char** argv) {
  const bool speed_only = argc > 1 && std::strcmp(argv[1], "speed") == 0;
  // 1. accuracy sweep
  std::mt19937 rng(11);
  const Uniform ur{0.02, 0.2}, ua{0.05, 0.5}, uw{-50, 50}, uT{0.01, 20};
  double worst_pos = 0, worst_th = 0;
  for (int i = 0; i < (speed_only ? 0 : 2000); ++i) {
    const DriveGeometry g{ur(rng), ua(rng)};
    WheelSpeeds w0{uw(rng), uw(rng)}, w1{uw(rng), uw(rng)};
    if (i % 4 == 1) {  // tiny and zero F-: |F-| from 0 and 1e-9 upward
      const double fm = (i % 8 == 1) ? 0.0 : std::pow(10.0, -9 + 12.0 * (i % 97) / 96.0);
      w1 = {w0.left_rad_s + 0.3, w0.right_rad_s + 0.3 + fm};
    }
    if (i % 4 == 2) {  // |F-| up to 1e3 (beyond the wheel-speed range)
      const double fm = std::pow(10.0, 3.0 * (i % 31) / 30.0);
      w1 = {w0.left_rad_s - fm / 2, w0.right_rad_s + fm / 2};
    }
    const double T = uT(rng);
    const Segment s(g, {0, 0, 0.3}, w0, w1, T);
    const auto ref = test::reference_end(g, {0, 0, 0.3}, w0, w1, T);
    const double scale = std::max(1.0, s.length_m());
    worst_pos = std::max(worst_pos, std::hypot(s.end_pose().x_m - static_cast<double>(ref.x),
                                               s.end_pose().y_m - static_cast<double>(ref.y)) /
                                        scale);
    worst_th =
        std::max(worst_th, std::abs(s.end_pose().theta_rad - static_cast<double>(ref.theta)));
  }
  if (!speed_only)
    std::printf(
      "spiral end point: worst position error / max(1, length) = %.2e m, heading %.2e rad "
      "(2000 random spirals, r 0.02-0.2, a 0.05-0.5, |w| <= 50, T <= 20 s, |F-| 0..1e3)\n",
      worst_pos, worst_th);

  // 2. speed
  const DriveGeometry g{0.05, 0.15};
  const Segment typical(g, {}, {6, 8}, {9, 5}, 2.0);
  const double t_eval = time_us(
      [&](int i) { sink = detail::fresnel_moments(1.3 + 1e-9 * i, 0.7).m0.real(); }, 2000000);
  const double t_seg = time_us(
      [&](int i) {
        sink = Segment(g, {0, 0, 1e-9 * i}, {6, 8}, {9, 5}, 2.0).end_pose().x_m;
      },
      1000000);
  SolverOptions o;
  const Pose target{0.8, 0.4, 3 * std::numbers::pi / 4};
  SolverOptions o0 = o;
  o0.extra_turns = 0;
  const double t_eq = time_us(
      [&](int i) {
        sink = static_cast<double>(solve_equal_start(g, {}, 5.0 + 1e-9 * i, target, o0).count);
      },
      200000);
  const Pose tg = typical.end_pose();
  const double t_gen = time_us(
      [&](int i) {
        sink = static_cast<double>(solve_spiral(g, {0, 0, 1e-12 * i}, {6, 8}, tg, o0).count);
      },
      20000);
  const double t_gen_turns = time_us(
      [&](int i) {
        sink = static_cast<double>(solve_spiral(g, {0, 0, 1e-12 * i}, {6, 8}, tg, o).count);
      },
      20000);
  const double t_two = time_us(
      [&](int i) {
        sink = static_cast<double>(
            solve_two_spiral(g, {0, 0, 1e-12 * i}, {6, 8}, {1.2, 0.6, -0.5}, {12, 9}, o0).count);
      },
      5000);
  std::vector<Pose> poses;
  for (int i = 1; i <= 10; ++i)
    poses.push_back(
        {0.6 * i, 0.4 * std::sin(0.8 * i), std::atan(0.4 * 0.8 * std::cos(0.8 * i) / 0.6)});
  SolverOptions oc;
  oc.limits.max_rad_s = 16;
  const double t_comp = time_us(
      [&](int i) {
        sink = plan_through(g, {0, 0, 1e-12 * i}, {0, 0}, poses, 0.4, oc).trajectory.duration_s();
      },
      500);
  const double t_comp_wall = g_wall_us;
  std::printf(
      "speed (thread CPU time per call): fresnel moments %.3f us; spiral end point (Segment) "
      "%.3f us; equal-start solve (8) %.3f us; general single-spiral solve %.2f us (k=0), %.2f us "
      "(k in -1..1); two-spiral solve %.2f us; composite 10 poses %.1f us (wall-clock %.1f us)\n",
      t_eval, t_seg, t_eq, t_gen, t_gen_turns, t_two, t_comp, t_comp_wall);

  // 2b. composite quality: a grid of goals around a robot at rest
  {
    SolverOptions og;
    og.max_time_s = 60;
    const double R = default_turn_radius_m(g, 0.4, og.limits), sl = 0.5 * R;
    int n = 0, fails = 0;
    double worst = 0, sum = 0, t_total = 0;
    for (double x = -2; x <= 2.01; x += 0.5)
      for (double y = -2; y <= 2.01; y += 0.5)
        for (int h = 0; h < 8; ++h) {
          if (std::hypot(x, y) < 0.3) continue;
          const Pose q{x, y, -std::numbers::pi + h * std::numbers::pi / 4};
          ++n;
          const double c0 = cpu_now_us();
          const auto p = plan_through(g, {}, {0, 0}, std::vector<Pose>{q}, 0.4, og);
          t_total += cpu_now_us() - c0;
          if (!p.ok()) {
            ++fails;
            continue;
          }
          const Pose q1{x - sl * std::cos(q.theta_rad), y - sl * std::sin(q.theta_rad),
                        q.theta_rad};
          const double ratio =
              p.trajectory.length_m() / (2 * sl + dubins_csc({sl, 0, 0}, q1, R).length_m());
          worst = std::max(worst, ratio);
          sum += ratio;
        }
    const auto ex = plan_through(g, {}, {0, 0}, std::vector<Pose>{{1, 0.5, 1.57}}, 0.4, og);
    const auto help = plan_through(g, {}, {0, 0},
                                   std::vector<Pose>{{1, 0.4, 0.8}, {2, 1.2, 0.4}, {3, 1.2, 0}},
                                   0.4, og);
    std::printf(
        "composite quality: %d goals (x, y in -2..2 step 0.5, 8 headings, from and to rest): "
        "%d unreachable; path length / shortest forward route (Dubins, R = %.2f m): mean %.3f, "
        "worst %.3f; %.0f us per plan; (1, 0.5, 1.57): %s %.2f m; help example: %.2f m\n",
        n, fails, R, sum / std::max(1, n - fails), worst, t_total / n, ex.ok() ? "ok" : "FAILED",
        ex.trajectory.length_m(), help.trajectory.length_m());
  }

  // 2c. obstacles
  {
    const std::vector<Polygon> box{Polygon{{{1.0, -0.5}, {2.0, -0.5}, {2.0, 0.5}, {1.0, 0.5}}}};
    ObstacleOptions oo;
    oo.clearance_m = 0.2;
    oo.solver.max_time_s = 60;
    ObstaclePlan op;
    const double t_obs = time_us(
        [&](int i) { op = plan_around(g, {0, 1e-12 * i, 0}, {0, 0}, {3, 0, 0}, box, oo); }, 50);
    const std::vector<Polygon> room{Polygon{{{2, -1}, {4, -1}}}, Polygon{{{4, -1}, {4, 1}}},
                                    Polygon{{{4, 1}, {2, 1}}}, Polygon{{{2, 1}, {2, -1}}}};
    const ObstaclePlan walled = plan_around(g, {}, {0, 0}, {3, 0, 0}, room, oo);
    std::printf(
        "obstacles: 1 m box across the way, clearance 0.2 m: %s, %.2f m path, clearance kept "
        "%.4f m (fine sampling %.4f m), %.0f us CPU; goal walled in: %s\n",
        op.ok() ? "ok" : to_string(op.status), op.trajectory.length_m(), op.min_clearance_m,
        min_clearance_m(op.trajectory, box, 0.001), t_obs, to_string(walled.status));
  }
  {  // 100 random scenes: three boxes (0.2-0.8 m) between (0,0,0) and (5,0,0), clearance 0.15 m
    std::mt19937 rs(3);
    const Uniform ux{0.8, 4.2}, uy{-1.5, 1.5}, us{0.2, 0.8};
    int count[5] = {0, 0, 0, 0, 0};
    double worst = 1e9, t_max = 0, t_sum = 0;
    for (int k = 0; k < 100; ++k) {
      std::vector<Polygon> obs;
      for (int j = 0; j < 3; ++j) {
        const double x = ux(rs), y = uy(rs), w = us(rs), h = us(rs);
        obs.push_back({{{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}}});
      }
      ObstacleOptions oo;
      oo.clearance_m = 0.15;
      oo.solver.max_time_s = 60;
      const double c0 = cpu_now_us();
      const ObstaclePlan p = plan_around(g, {0, 0, 0}, {0, 0}, {5, 0, 0}, obs, oo);
      const double dt = cpu_now_us() - c0;
      t_max = std::max(t_max, dt), t_sum += dt;
      ++count[static_cast<int>(p.status)];
      if (p.ok()) worst = std::min(worst, min_clearance_m(p.trajectory, obs, 0.001));
    }
    std::printf(
        "obstacles, 100 random scenes (3 boxes, clearance 0.15 m): ok %d, no_route %d, "
        "no_smooth_path %d, blocked %d; worst clearance of the ok ones %.4f m (1 mm sampling); "
        "CPU mean %.1f ms, max %.1f ms\n",
        count[0], count[3], count[4], count[1] + count[2], worst, t_sum / 100e3, t_max / 1e3);
  }
  if (speed_only) return 0;

  // 3. controller
  const auto plan = plan_through(g, {}, {0, 0}, poses, 0.4, oc);
  const WheelLimits lim{20};
  const SimResult nominal = simulate_closed_loop(g, plan.trajectory, lim, {}, {}, 0.01);
  Trajectory circle;
  circle.append(Segment(g, {}, {0, 0}, {7, 9}, 1.0));
  circle.append(Segment(g, circle.segments().back().end_pose(), {7, 9}, {7, 9}, 20.0));
  PlantModel pm;
  pm.left_radius_error = 0.02;
  const SimResult fb = simulate_closed_loop(g, circle, lim, {}, pm, 0.01);
  ControllerConfig pure;
  pure.position_feedback = false;
  const SimResult dir = simulate_closed_loop(g, circle, lim, pure, pm, 0.01);
  pm.external_localiser = false;
  const SimResult odo = simulate_closed_loop(g, circle, lim, {}, pm, 0.01);
  PlantModel noisy;
  noisy.left_radius_error = 0.02;
  noisy.wheel_noise_rad_s = 0.2;
  noisy.localiser_noise_m = 0.002;
  noisy.localiser_noise_rad = 0.002;
  const SimResult path10 = simulate_closed_loop(g, plan.trajectory, lim, {}, noisy, 0.01);
  std::printf(
      "controller @100 Hz: nominal max tracking error %.2e m; 2%% left-radius error, "
      "ideal localiser: steady cross-track %.2e m (pure direction tracker %.2e m); "
      "odometry only: drift %.3f m after %.0f s\n",
      nominal.max_tracking_error_m, fb.steady_cross_track_m, dir.steady_cross_track_m,
      odo.odometry_drift_m, circle.duration_s());
  std::printf(
      "10-pose path, 2%% radius error + wheel noise 0.2 rad/s + localiser noise 2 mm/2 mrad: "
      "RMS cross-track %.4f m, max %.4f m, max wheel %.2f rad/s (limit 20)\n",
      path10.rms_cross_track_m, path10.max_cross_track_m, path10.max_wheel_rad_s);

  // 4. robot train
  {
    TrainGeometry tg10{g, 10, 0.1, 0.3};
    Trajectory c2;
    const WheelSpeeds w = inverse_kinematics(g, {0.4, 0.4 / 1.5});
    c2.append(Segment(g, {}, w, w, 300));
    const TrainRun run = simulate_train(tg10, c2, 0.01, 10.0);
    double worst = 0;
    const auto& last = run.poses.back();
    double rp = std::hypot(last[0].x_m, last[0].y_m - 1.5);
    for (std::size_t i = 1; i < last.size(); ++i) {
      const double ri = std::hypot(last[i].x_m, last[i].y_m - 1.5);
      worst = std::max(worst, std::abs(ri * ri - (rp * rp + 0.01 - 0.09)));
      rp = ri;
    }
    std::printf(
        "train steady circle (10 carts, c=0.1, d=0.3): off-tracking law residual %.2e m^2\n",
        worst);
    const auto lp = plan_through(g, {}, {8, 8},
                                 [&] {
                                   std::vector<Pose> p;
                                   for (int i = 1; i <= 10; ++i)
                                     p.push_back({2.1 * i, 1.4 * std::sin(0.8 * i),
                                                  std::atan(0.4 * 0.8 * std::cos(0.8 * i) / 0.6)});
                                   return p;
                                 }(),
                                 0.4, o, {8, 8});
    TrainGeometry t10{g, 10, 0.2, 0.2};
    const TrainRun a = simulate_train(t10, lp.trajectory, 0.005, 1e9);
    const TrainRun b = simulate_train(t10, lp.trajectory, 0.00125, 1e9);
    double d = 0;
    for (std::size_t i = 0; i < 10; ++i)
      d = std::max(d, std::hypot(a.poses.back()[i].x_m - b.poses.back()[i].x_m,
                                 a.poses.back()[i].y_m - b.poses.back()[i].y_m));
    std::printf("train state, 10 carts over %.1f m: RK4 5 ms vs 1.25 ms differ by %.2e m\n",
                lp.trajectory.length_m(), d);
    // 90-degree turn, then a long straight; deviation of each cart from the lead's path as a
    // function of the distance that cart itself has travelled since it left the turn (crossed
    // y = 1, the end of the lead's quarter turn at (2, 1)).
    for (std::size_t n : {4u, 10u}) {
      const double bb = 0.2;
      TrainGeometry tt{g, n, bb, bb};
      const double wc = 0.3 / g.wheel_radius_m;
      SolverOptions ol = o;
      ol.max_time_s = 60;
      const double train_len = static_cast<double>(n) * 2 * bb;
      const std::vector<Pose> ps{{1.0, 0, 0},
                                 {2.0, 1.0, std::numbers::pi / 2},
                                 {2.0, 1.0 + 42 * bb + train_len, std::numbers::pi / 2}};
      const auto p2 = plan_through(g, {}, {wc, wc}, ps, 0.3, ol, {wc, wc});
      if (!p2.ok()) {
        std::printf("90-degree turn, %zu carts: plan FAILED (%s)\n", n, to_string(p2.reason));
        continue;
      }
      const TrainRun tr = simulate_train(tt, p2.trajectory, 0.005, 0.02);
      std::printf("90-degree turn, %zu carts, c=d=b=0.2 (lead path %.1f m): deviation / b\n", n,
                  p2.trajectory.length_m());
      std::printf("  cart   max      at 0 b    5 b      10 b     20 b     30 b     40 b after leaving the turn\n");
      for (std::size_t i = 1; i < n; ++i) {
        std::printf("  %2zu  %.2e", i + 1, tr.max_offtrack_m[i] / bb);
        std::size_t k0 = tr.t_s.size();
        for (std::size_t k = 0; k < tr.t_s.size(); ++k)
          if (tr.poses[k][i].y_m >= 1.0) {
            k0 = k;
            break;
          }
        for (double after : {0.0, 5.0, 10.0, 20.0, 30.0, 40.0}) {
          bool found = false;
          for (std::size_t k = k0; k < tr.t_s.size() && !found; ++k)
            if (tr.poses[k][i].y_m >= 1.0 + after * bb) {
              std::printf(" %.2e", tr.offtrack_m[k][i] / bb);
              found = true;
            }
          if (!found) std::printf("    -    ");
        }
        std::printf("\n");
      }
    }
  }
  return 0;
}
