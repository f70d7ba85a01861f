// The general spiral solve (5)-(7): straight-line targets return the fastest solution first
// (issue 13), and a short form of bench_motion_solver's distribution gating on correctness and
// on evaluation counts (machine-independent work, not wall time).
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <vector>

#include "argonaut/motion.hpp"
#include "reference.hpp"

using namespace argonaut::motion;

namespace {
const DriveGeometry kG{0.05, 0.15};

// End pose by forward integration of (1) in long double (independent of the moments).
void expect_reaches(const Segment& s, const Pose& start, const WheelSpeeds& w0, const Pose& t,
                    double tol) {
  const auto ref = test::reference_end(kG, start, w0, s.end_wheels(), s.duration_s());
  EXPECT_NEAR(static_cast<double>(ref.x), t.x_m, tol);
  EXPECT_NEAR(static_cast<double>(ref.y), t.y_m, tol);
  EXPECT_NEAR(std::remainder(static_cast<double>(ref.theta) - t.theta_rad, 2 * std::numbers::pi), 0,
              tol);
}

void expect_sorted_within_limits(const Solutions<Segment>& sol, double wmax) {
  for (std::size_t i = 1; i < sol.count; ++i)
    EXPECT_LE(sol.items[i - 1].duration_s(), sol.items[i].duration_s());
  for (const Segment& s : sol.all()) {
    EXPECT_LE(std::abs(s.end_wheels().left_rad_s), wmax * (1 + 1e-12));
    EXPECT_LE(std::abs(s.end_wheels().right_rad_s), wmax * (1 + 1e-12));
  }
}
}  // namespace

// Straight on the axis from rest, |w| <= 40: the distance 2 m = T r (0 + w1) / 2 is covered
// fastest with w1 = 40, T = 2 / (0.05 * 20) = 2 s (the solver used to return 2.76 s).
TEST(MotionSolverSpiral, StraightOnTheAxisIsFastest) {
  SolverOptions o;
  o.limits.max_rad_s = 40;
  const Pose target{2.0, 0, 0};
  const auto sol = solve_spiral(kG, {}, {0, 0}, target, o);
  ASSERT_TRUE(sol.ok()) << to_string(sol.reason);
  EXPECT_NEAR(sol.best().duration_s(), 2.0, 1e-9);
  EXPECT_NEAR(sol.best().end_wheels().left_rad_s, 40, 1e-7);
  EXPECT_NEAR(sol.best().end_wheels().right_rad_s, 40, 1e-7);
  EXPECT_GE(sol.count, 2u);  // the slowest member of the family (T = 20 s, w1 = 4) follows
  EXPECT_NEAR(sol.items[sol.count - 1].duration_s(), 20.0, 1e-9);
  expect_sorted_within_limits(sol, 40);
  for (const Segment& s : sol.all()) expect_reaches(s, {}, {0, 0}, target, 1e-9);
}

// Straight backwards at -20 rad/s: -2 m = T r (-20 - 40) / 2 gives T = 4/3 s (was 20 s).
TEST(MotionSolverSpiral, StraightBackwardsIsFastest) {
  SolverOptions o;
  o.limits.max_rad_s = 40;
  const Pose target{-2.0, 0, 0};
  const auto sol = solve_spiral(kG, {}, {-20, -20}, target, o);
  ASSERT_TRUE(sol.ok()) << to_string(sol.reason);
  EXPECT_NEAR(sol.best().duration_s(), 4.0 / 3.0, 1e-9);
  EXPECT_NEAR(sol.best().end_wheels().left_rad_s, -40, 1e-7);
  expect_sorted_within_limits(sol, 40);
  for (const Segment& s : sol.all()) expect_reaches(s, {}, {-20, -20}, target, 1e-9);
}

// The same along a rotated, shifted axis (the frame change must not break the degeneracy test).
TEST(MotionSolverSpiral, StraightInAnyFrame) {
  SolverOptions o;
  o.limits.max_rad_s = 40;
  const Pose start{1.0, -0.5, 0.7};
  const Pose target{1.0 + 2 * std::cos(0.7), -0.5 + 2 * std::sin(0.7), 0.7};
  const auto sol = solve_spiral(kG, start, {0, 0}, target, o);
  ASSERT_TRUE(sol.ok()) << to_string(sol.reason);
  EXPECT_NEAR(sol.best().duration_s(), 2.0, 1e-9);
  for (const Segment& s : sol.all()) expect_reaches(s, start, {0, 0}, target, 1e-9);
}

// Turning from rest onto the target's arc: g(T) is identically zero too (v0 = 0, D0 = 0).
TEST(MotionSolverSpiral, FromRestOntoAnArcIsFastest) {
  SolverOptions o;
  o.extra_turns = 0;
  const Segment truth(kG, {}, {0, 0}, {5, 9}, 1.0);
  const auto sol = solve_spiral(kG, {}, {0, 0}, truth.end_pose(), o);
  ASSERT_TRUE(sol.ok()) << to_string(sol.reason);
  // fastest: the faster wheel at the limit, w1 = (5, 9) * 20 / 9, T = 9 / 20 s
  EXPECT_NEAR(sol.best().duration_s(), 9.0 / 20.0, 1e-9);
  EXPECT_NEAR(sol.best().end_wheels().right_rad_s, 20, 1e-7);
  for (const Segment& s : sol.all()) expect_reaches(s, {}, {0, 0}, truth.end_pose(), 1e-9);
}

// Short form of bench_motion_solver (fitting seed 7, not the bench's scoring seed): random
// reachable targets with start speeds of both signs up to the limit, three heading branches.
TEST(MotionSolverSpiral, RandomTargetsCorrectAndBoundedWork) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uw(-20, 20), uT(0.1, 5.0), uh(-3.1, 3.1);
  const SolverOptions o;
  int solved = 0, expected = 0;
  std::size_t evals = 0, max_evals = 0, scan = 0, roots = 0;
  constexpr int kTargets = 100;
  for (int i = 0; i < kTargets; ++i) {
    const WheelSpeeds w0{uw(rng), uw(rng)}, w1{uw(rng), uw(rng)};
    const double T = uT(rng);
    const Pose start{0, 0, uh(rng)};
    const Segment truth(kG, start, w0, w1, T);
    const Pose target = truth.end_pose();
    // heading branches base + 2 pi k, |k| <= 1, cover heading changes up to 3 pi
    const bool solvable = std::abs(target.theta_rad - start.theta_rad) <= 3 * std::numbers::pi;
    expected += solvable;
    SolveStats st;
    const auto sol = solve_spiral(kG, start, w0, target, o, st);
    evals += st.evaluations;
    scan += st.scan_evaluations;
    roots += st.roots;
    max_evals = std::max(max_evals, st.evaluations);
    solved += solvable && sol.ok();
    expect_sorted_within_limits(sol, 20);
    const double scale = std::max(1.0, std::hypot(target.x_m, target.y_m));
    for (const Segment& s : sol.all()) expect_reaches(s, start, w0, target, 1e-6 * scale);
  }
  EXPECT_EQ(solved, expected);
  EXPECT_GE(expected, kTargets * 9 / 10);
  // Work bounds measured on this seed (see docs/PERFORMANCE.md): a regression in the scan or
  // the root refinement shows here as counts, whatever the machine's load.
  std::printf("evaluations: total %zu (scan %zu), most in one solve %zu; roots %zu\n", evals, scan,
              max_evals, roots);
  EXPECT_LE(evals, 7600u);     // 6932 measured (11071 with the geometric grid before)
  EXPECT_LE(max_evals, 150u);  // 128 measured (217 before)
}

// The closed-form moments the solver evaluates agree with the Taylor moments Segment uses.
TEST(MotionSolverSpiral, FastMomentsMatchTaylor) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ua(-400, 400), ub(-400, 400);
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const double k = i % 3 == 0 ? 0.02 : 1;  // a third of the draws with |A|, |B| <= 8
    const double A = k * ua(rng);
    const double B = i % 2 ? k * ub(rng) : -A * std::uniform_real_distribution<>(0, 1)(rng);
    const auto f = detail::fresnel_moments_fast(A, B), t = detail::fresnel_moments(A, B);
    const double e = std::max(std::abs(f.m0 - t.m0), std::abs(f.m1 - t.m1));
    worst = std::max(worst, e);
    ASSERT_LE(e, 1e-12) << "A=" << A << " B=" << B;
  }
  std::printf("fast moments: worst difference from the Taylor moments %.2e\n", worst);
}

// The Fresnel auxiliary function h(x) = e^{-i pi x^2 / 2} ((1 + i) / 2 - F(x)) behind the closed
// form moments comes from a compiled table of Chebyshev pieces (motion/src/fresnel_table.inc:
// built at compile time, so no call builds anything). This fits the table again from the Taylor
// moments (the fit the table was made with) and checks that the compiled function agrees with
// the fit and with h itself. To regenerate the table: ARGONAUT_PRINT_FRESNEL_TABLE=1
// build/release/tests/motion/motion_solver_spiral_test --gtest_filter='*FresnelTable*'
TEST(MotionSolverSpiral, FresnelTableMatchesItsFit) {
  using cd = std::complex<double>;
  constexpr int kPieces = detail::kFresnelChebPieces, kDegree = detail::kFresnelChebDegree;
  constexpr double kWidth = detail::kFresnelChebWidth;
  auto h = [](double x) {
    const cd F = x > 0 ? detail::fresnel_moments(std::numbers::pi, 0.0, x).m0 : cd(0, 0);
    return std::polar(1.0, -std::numbers::pi * x * x / 2) * (cd(0.5, 0.5) - F);
  };
  std::vector<cd> fit;
  for (int p = 0; p < kPieces; ++p) {
    std::vector<cd> f(kDegree);
    for (int k = 0; k < kDegree; ++k)
      f[static_cast<std::size_t>(k)] =
          h((p + 0.5 * (std::cos(std::numbers::pi * (k + 0.5) / kDegree) + 1)) * kWidth);
    for (int j = 0; j < kDegree; ++j) {
      cd sum(0, 0);
      for (int k = 0; k < kDegree; ++k)
        sum +=
            f[static_cast<std::size_t>(k)] * std::cos(std::numbers::pi * j * (k + 0.5) / kDegree);
      fit.push_back(sum * (2.0 / kDegree) * (j == 0 ? 0.5 : 1.0));
    }
  }
  if (std::getenv("ARGONAUT_PRINT_FRESNEL_TABLE")) {
    for (std::size_t i = 0; i < fit.size(); ++i)
      std::printf("{%a, %a},%s", fit[i].real(), fit[i].imag(), i % 2 ? "\n" : " ");
  }
  ASSERT_EQ(fit.size(), detail::fresnel_cheb_table().size());
  double worst_coef = 0, worst_h = 0;
  for (std::size_t i = 0; i < fit.size(); ++i)
    worst_coef = std::max(worst_coef, std::abs(fit[i] - detail::fresnel_cheb_table()[i]));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(0, kPieces * kWidth + 2);
  for (int i = 0; i < 2000; ++i) {
    const double x = ux(rng);
    worst_h = std::max(worst_h, std::abs(detail::fresnel_aux(x) - h(x)));
  }
  std::printf("fresnel table: worst coefficient difference %.2e, worst |h - table| %.2e\n",
              worst_coef, worst_h);
  EXPECT_LE(worst_coef, 1e-15);
  EXPECT_LE(worst_h, 5e-14);  // measured 9.9e-15, the Taylor reference's own rounding included
}
