// bench-main: motion
// Distribution of the general spiral solve (5)-(7) (issue 13 "Motion"): 1000 random reachable
// targets, each the end pose of a random spiral (start and end wheel speeds uniform in
// [-w_max, w_max], both signs, T uniform in [0.1, 5] s, random start heading), solved back with
// the default options (w_max 20 rad/s, window [0.02, 20] s). Reports thread-CPU time per solve,
// p50/p90/p99/max, for one heading branch (extra_turns 0) and three (extra_turns 1), cost by
// |D0| = |w2 - w1| at the start, and checks every solution's end pose by forward integration.
// Run: build/release/tests/bench/bench_motion_solver [seed] [targets]   (defaults 20261217 1000)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "../motion/reference.hpp"
#include "argonaut/motion.hpp"

using namespace argonaut::motion;

namespace {
struct Uniform {  // the reference genrand_res53: the same numbers with every standard library
  double lo, hi;
  double operator()(std::mt19937& g) const {
    const double a = static_cast<double>(g() >> 5), b = static_cast<double>(g() >> 6);
    return lo + (hi - lo) * (a * 67108864.0 + b) / 9007199254740992.0;
  }
};
double cpu_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}
double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}
volatile double sink;
}  // namespace

int main(int argc, char** argv) {
  const unsigned seed =
      argc > 1 ? static_cast<unsigned>(std::strtoul(argv[1], nullptr, 10)) : 20261217u;
  const int n = argc > 2 ? std::atoi(argv[2]) : 1000;
  // --work: one three-branch solve per target, no timing and no forward integration: the work
  // counters per |D0| bin (and, under callgrind, the solver's instruction count alone).
  const bool work_only = argc > 3 && std::string(argv[3]) == "--work";
  // --dump: every solution (target index, T, end wheel speeds) of the three-branch solve, one a
  // line, to compare the solution sets of two versions of the solver target by target.
  const bool dump = argc > 3 && std::string(argv[3]) == "--dump";
  const DriveGeometry g{0.05, 0.15};
  SolverOptions o3;
  SolverOptions o1 = o3;
  o1.extra_turns = 0;
  const double wmax = o3.limits.max_rad_s;
  std::mt19937 rng(seed);
  const Uniform uw{-wmax, wmax}, uT{0.1, 5.0}, uh{-3.14159, 3.14159};
  if (work_only || dump) {
    const double edges[] = {0, 5, 15, 30, 60};
    SolveStats bin[4]{};
    int count[4]{}, solved = 0;
    std::size_t worst = 0;
    for (int i = 0; i < n; ++i) {
      const WheelSpeeds w0{uw(rng), uw(rng)}, w1{uw(rng), uw(rng)};
      const double T = uT(rng);
      const Pose start{0, 0, uh(rng)};
      const Pose target = Segment(g, start, w0, w1, T).end_pose();
      SolveStats st;
      const Solutions<Segment> sol = solve_spiral(g, start, w0, target, o3, st);
      solved += sol.ok();
      if (dump)
        for (const Segment& s : sol.all())
          std::printf("%d %.12g %.9g %.9g\n", i, s.duration_s(), s.end_wheels().left_rad_s,
                      s.end_wheels().right_rad_s);
      worst = std::max(worst, st.evaluations);
      const double d0 = std::abs(w0.right_rad_s - w0.left_rad_s);
      for (int b = 0; b < 4; ++b)
        if (d0 >= edges[b] && d0 < edges[b + 1]) {
          ++count[b];
          bin[b].evaluations += st.evaluations, bin[b].scan_evaluations += st.scan_evaluations;
          bin[b].moment_pieces += st.moment_pieces, bin[b].roots += st.roots;
        }
    }
    if (dump) return 0;
    std::printf(
        "work of %d three-branch solves (seed %u): solved %d, most evaluations in one %zu\n", n,
        seed, solved, worst);
    for (int b = 0; b < 4; ++b) {
      const double c = std::max(1, count[b]);
      std::printf(
          "  |D0| in [%2.0f, %2.0f): %4d targets; per solve %.1f evaluations (%.1f on the "
          "grid), %.1f roots, %.1f moment pieces\n",
          edges[b], edges[b + 1], count[b], static_cast<double>(bin[b].evaluations) / c,
          static_cast<double>(bin[b].scan_evaluations) / c, static_cast<double>(bin[b].roots) / c,
          static_cast<double>(bin[b].moment_pieces) / c);
    }
    return 0;
  }
  std::vector<double> t1, t3, d0s;
  int solved1 = 0, solved3 = 0, truth3 = 0, bad = 0, missed = 0;
  std::size_t sols3 = 0;
  for (int i = 0; i < n; ++i) {
    const WheelSpeeds w0{uw(rng), uw(rng)}, w1{uw(rng), uw(rng)};
    const double T = uT(rng);
    const Pose start{0, 0, uh(rng)};
    const Segment truth(g, start, w0, w1, T);
    const Pose target = truth.end_pose();
    // best of 3 repetitions: the machine is shared, descheduling only adds
    double best1 = 1e300, best3 = 1e300;
    Solutions<Segment> s1, s3;
    for (int rep = 0; rep < 3; ++rep) {
      double c = cpu_now_us();
      s1 = solve_spiral(g, start, w0, target, o1);
      best1 = std::min(best1, cpu_now_us() - c);
      c = cpu_now_us();
      s3 = solve_spiral(g, start, w0, target, o3);
      best3 = std::min(best3, cpu_now_us() - c);
    }
    sink = static_cast<double>(s1.count + s3.count);
    t1.push_back(best1), t3.push_back(best3);
    d0s.push_back(std::abs(w0.right_rad_s - w0.left_rad_s));
    solved1 += s1.ok(), solved3 += s3.ok();
    sols3 += s3.count;
    bool has_truth = false;
    for (const Segment& s : s3.all()) {
      // forward integration of (1) in long double, independent of the moments
      const auto ref = test::reference_end(g, start, w0, s.end_wheels(), s.duration_s());
      const double scale =
          std::max(1.0, std::hypot(target.x_m - start.x_m, target.y_m - start.y_m));
      const double dp = std::hypot(static_cast<double>(ref.x) - target.x_m,
                                   static_cast<double>(ref.y) - target.y_m);
      const double dh =
          std::remainder(static_cast<double>(ref.theta) - target.theta_rad, 2 * std::numbers::pi);
      if (!(dp <= 1e-6 * scale && std::abs(dh) <= 1e-6)) ++bad;
      if (std::abs(s.duration_s() - T) < 1e-6) has_truth = true;
    }
    truth3 += has_truth;
    // the drawn spiral's own heading change is a branch k = -1..1 and fewer than kMax solutions
    // came back, yet it is not among them: a root the bracketing grid missed
    const bool in_branches = std::abs(target.theta_rad - start.theta_rad) <= 3 * std::numbers::pi;
    if (in_branches && !has_truth && s3.count < Solutions<Segment>::kMax) ++missed;
  }
  std::printf(
      "general spiral solve, %d random reachable targets (seed %u), thread CPU per solve:\n", n,
      seed);
  std::printf("  one branch:    solved %d, p50 %.1f us, p90 %.1f us, p99 %.1f us, max %.1f us\n",
              solved1, pct(t1, 0.5), pct(t1, 0.9), pct(t1, 0.99), pct(t1, 1.0));
  std::printf("  three branches: solved %d, p50 %.1f us, p90 %.1f us, p99 %.1f us, max %.1f us\n",
              solved3, pct(t3, 0.5), pct(t3, 0.9), pct(t3, 0.99), pct(t3, 1.0));
  std::printf(
      "  three branches: %zu solutions, truth among them %d/%d (missed by the grid with "
      "fewer than %zu solutions and its branch searched: %d), end pose off by > 1e-6 "
      "(forward integration): %d\n",
      sols3, truth3, n, Solutions<Segment>::kMax, missed, bad);
  const double edges[] = {0, 5, 15, 30, 60};
  for (int b = 0; b < 4; ++b) {
    std::vector<double> a, c;
    for (std::size_t i = 0; i < d0s.size(); ++i)
      if (d0s[i] >= edges[b] && d0s[i] < edges[b + 1]) a.push_back(t1[i]), c.push_back(t3[i]);
    std::printf(
        "  |D0| in [%2.0f, %2.0f): %4zu targets; one branch p50 %.1f p99 %.1f us; three "
        "p50 %.1f p99 %.1f us\n",
        edges[b], edges[b + 1], a.size(), pct(a, 0.5), pct(a, 0.99), pct(c, 0.5), pct(c, 0.99));
  }
  return bad == 0 ? 0 : 1;
}
