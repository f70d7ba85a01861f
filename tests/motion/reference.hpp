// Independent high-precision integration of (1) for tests and benchmarks: long double composite
// Gauss-Legendre (10 points) over pieces on which the heading changes by at most 0.05 rad,
// integrating x' = v cos theta, y' = v sin theta with v(t), theta(t) of the linear wheel-speed law.
#pragma once

#include <cmath>

#include "argonaut/motion/spiral.hpp"

namespace argonaut::motion::test {

struct RefPose {
  long double x, y, theta;
};

inline RefPose reference_end(const DriveGeometry& g, const Pose& p0, const WheelSpeeds& w0,
                             const WheelSpeeds& w1, double T_s, double t_end_s = -1) {
  using L = long double;
  const L r = g.wheel_radius_m, a = g.half_track_m, T = T_s;
  const L te = t_end_s < 0 ? T : static_cast<L>(t_end_s);
  const L l0 = w0.left_rad_s, r0 = w0.right_rad_s, l1 = w1.left_rad_s, r1 = w1.right_rad_s;
  auto wl = [&](L t) { return l0 + (l1 - l0) * t / T; };
  auto wr = [&](L t) { return r0 + (r1 - r0) * t / T; };
  // theta(t) = theta0 + r/(2a) int (wr - wl): exact quadratic
  const L d0 = r0 - l0, fm = (r1 - l1) - d0;
  auto theta = [&](L t) {
    return static_cast<L>(p0.theta_rad) + r * d0 / (2 * a) * t + r * fm / (4 * a * T) * t * t;
  };
  const L rate = std::fabs(r * d0 / (2 * a)) + std::fabs(r * fm / (2 * a));
  long n = static_cast<long>(std::ceil(rate * te / 0.05L)) + 4;
  static const L xg[5] = {0.1488743389816312108848260L, 0.4333953941292471907992659L,
                          0.6794095682990244062343274L, 0.8650633666889845107320967L,
                          0.9739065285171717200779640L};
  static const L wg[5] = {0.2955242247147528701738930L, 0.2692667193099963550912269L,
                          0.2190863625159820439955349L, 0.1494513491505805931457763L,
                          0.0666713443086881375935688L};
  L x = 0, y = 0;
  const L h = te / n;
  for (long j = 0; j < n; ++j) {
    const L c = (j + 0.5L) * h;
    for (int k = 0; k < 5; ++k)
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        const L t = c + sgn * xg[k] * h / 2;
        const L v = r * (wl(t) + wr(t)) / 2, th = theta(t);
        x += wg[k] * h / 2 * v * std::cos(th);
        y += wg[k] * h / 2 * v * std::sin(th);
      }
  }
  return {static_cast<L>(p0.x_m) + x, static_cast<L>(p0.y_m) + y, theta(te)};
}

}  // namespace argonaut::motion::test
