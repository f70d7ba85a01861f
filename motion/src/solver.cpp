// Spiral synthesis (5)-(8), two-spiral moves, reachability regions and composite paths.
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "argonaut/motion/solver.hpp"

namespace argonaut::motion {

using cd = std::complex<double>;

const char* to_string(Reason r) noexcept {
  switch (r) {
    case Reason::ok:
      return "ok";
    case Reason::start_over_limit:
      return "start or final wheel speeds exceed the wheel limit";
    case Reason::turn_too_fast:
      return "the heading change needs |w2 - w1| > 2 w_max within the time window";
    case Reason::no_solution_in_window:
      return "the end-point equations have no solution in the feasible time window";
    case Reason::wheel_limit:
      return "every solution needs a wheel speed over the limit";
    case Reason::degenerate:
      return "the target is off the only line reachable from this start";
  }
  return "unknown";
}

void SolverOptions::validate() const {
  limits.validate();
  if (!(std::isfinite(min_time_s) && std::isfinite(max_time_s) && min_time_s > 0 &&
        max_time_s >= min_time_s))
    throw std::invalid_argument("motion: time window must satisfy 0 < min <= max, got [" +
                                std::to_string(min_time_s) + ", " + std::to_string(max_time_s) +
                                "] s");
  if (extra_turns < 0 || extra_turns > 8)
    throw std::invalid_argument("motion: extra_turns must be in [0, 8], got " +
                                std::to_string(extra_turns));
}

namespace {

double cross(cd a, cd b) noexcept {
  return a.real() * b.imag() - a.imag() * b.real();
}
double dot(cd a, cd b) noexcept {
  return a.real() * b.real() + a.imag() * b.imag();
}

void check_inputs(const DriveGeometry& g, const Pose& s, const Pose& t, const SolverOptions& o) {
  g.validate();
  o.validate();
  validate_pose(s, "start");
  validate_pose(t, "target");
}
void check_speeds(const WheelSpeeds& w, const char* what) {
  if (!std::isfinite(w.left_rad_s) || !std::isfinite(w.right_rad_s))
    throw std::invalid_argument(std::string("motion: ") + what + " wheel speeds must be finite");
}
bool over(const WheelSpeeds& w, double m) noexcept {
  const double tol = m * (1 + 1e-12);
  return std::abs(w.left_rad_s) > tol || std::abs(w.right_rad_s) > tol;
}

/// Lower bound of T from |c - e T| <= 2 w_max T (c = 4 a dtheta / r, e the time-weighted start
/// and end D): the wheel-speed difference needed to turn by dtheta (derived from (5)-(6)).
double min_time_for_turn(double c, double e, double wmax) noexcept {
  if (c == 0) return 0;
  const double den = c > 0 ? e + 2 * wmax : 2 * wmax - e;
  if (!(den > 0)) return std::numeric_limits<double>::infinity();
  return std::abs(c) / den;
}

/// Finds every sign change of f on [lo, hi] (geometric or linear grid of n points) and refines
/// it with the Illinois method. Calls out(T) for each root.
/// rel_tol: the bracket is refined until it is that small relative to the root, or until
/// |f| <= f_tol.
template <typename F, typename Out>
void find_roots(F&& f, double lo, double hi, int n, Out&& out, double rel_tol = 1e-15,
                double f_tol = 0) {
  if (!(hi >= lo)) return;
  const bool geo = hi > 4 * lo && lo > 0;
  auto at = [&](int i) {
    const double u = static_cast<double>(i) / (n - 1);
    return geo ? lo * std::pow(hi / lo, u) : lo + (hi - lo) * u;
  };
  double t0 = lo, f0 = f(lo);
  if (f0 == 0) out(lo);
  for (int i = 1; i < n; ++i) {
    const double t1 = i == n - 1 ? hi : at(i);
    const double f1 = f(t1);
    if (f1 == 0) {
      out(t1);
    } else if (f0 * f1 < 0) {
      double a = t0, fa = f0, b = t1, fb = f1;
      int side = 0;
      for (int it = 0; it < 100 && std::abs(b - a) > rel_tol * std::abs(b); ++it) {
        const double c = (fb * a - fa * b) / (fb - fa);
        const double fc = f(c);
        if (std::abs(fc) <= f_tol) {
          a = b = c;
          break;
        }
        if (fc * fb < 0) {
          a = b, fa = fb;
          b = c, fb = fc;
          if (side == -1) fa /= 2;
          side = -1;
        } else {
          b = c, fb = fc;
          if (side == 1) fa /= 2;
          side = 1;
        }
      }
      out(std::abs(fa) < std::abs(fb) ? a : b);
    }
    t0 = t1, f0 = f1;
  }
}

template <typename T>
void push(Solutions<T>& s, const T& item) {
  if (s.count < Solutions<T>::kMax) s.items[s.count++] = item;
}
template <typename T>
double duration(const T& x) {
  return x.duration_s();
}
template <typename T>
void finish(Solutions<T>& s) {
  std::sort(s.items.begin(), s.items.begin() + static_cast<std::ptrdiff_t>(s.count),
            [](const T& a, const T& b) { return duration(a) < duration(b); });
  if (s.count) s.reason = Reason::ok;
}

// The general solve's bracketing grid (solve_spiral): at least kGridMin points, at most kGridMax,
// steps of at most kGridStepB in B, each halved at most kGridHalvings times where g may dip to
// zero between two points of one sign.
// kGridStepB = 6 (1.5 rad of the integrand's phase per step) was chosen on fitting seeds 1-4 of
// bench_motion_solver (1000 targets each): against the denser geometric grid before, no
// solution lost and 15 found that it missed; steps of 12 lose some.
constexpr int kGridMin = 6, kGridMax = 64, kGridHalvings = 3;
constexpr double kGridStepB = 6.0;

bool lands(const Pose& e, const Pose& t, double scale) noexcept {
  return std::hypot(e.x_m - t.x_m, e.y_m - t.y_m) <= 1e-7 * std::max(1.0, scale) &&
         std::abs(wrap_angle_rad(e.theta_rad - t.theta_rad)) <= 1e-7;
}

}  // namespace

namespace detail {
namespace {
// h(x) = e^{-i pi x^2 / 2} ((1 + i) / 2 - F(x)), F(x) = int_0^x e^{i pi t^2 / 2} dt (x >= 0):
// smooth and slowly varying (~ i / (pi x) for large x), so it interpolates well where the
// Fresnel integral itself oscillates. The table was fitted to the Taylor moments at the
// Chebyshev nodes of each piece (MotionSolverSpiral.FresnelTableMatchesItsFit fits it again and
// prints it): compiled in, it costs no start-up and no first call builds it.
constexpr int kChebPieces = kFresnelChebPieces, kChebDegree = kFresnelChebDegree;
constexpr double kChebWidth = kFresnelChebWidth, kChebEnd = kChebPieces * kChebWidth;
constexpr std::array<cd, static_cast<std::size_t>(kChebPieces* kChebDegree)> kCheb = {{
#include "fresnel_table.inc"
}};
}  // namespace

std::span<const cd> fresnel_cheb_table() noexcept {
  return kCheb;
}

namespace {
// h(x) beyond the table: int_x^inf e^{i pi t^2/2} dt = e^{i pi x^2/2} (i / (pi x)) sum_n
// (2n-1)!! (1 / (i pi x^2))^n; at x >= 6 the smallest term is below e^-56, reached long before
// the series diverges.
cd fresnel_aux_series(double x) noexcept {
  const double z = std::numbers::pi * x * x;
  cd term(1, 0), sum(1, 0);
  for (int n = 1; n < 40; ++n) {
    term *= cd(0, -(2 * n - 1) / z);  // (2n-1) / (i z)
    sum += term;
    if (std::abs(term) < 1e-17) break;
  }
  return cd(0, 1 / (std::numbers::pi * x)) * sum;
}
const cd* cheb_piece(double x, double& t) noexcept {  // x in [0, kChebEnd)
  const int p = std::min(kChebPieces - 1, static_cast<int>(x / kChebWidth));
  t = 2 * (x / kChebWidth - p) - 1;
  return kCheb.data() + static_cast<std::ptrdiff_t>(p) * kChebDegree;
}
/// h(x0) and h(x1) (x0, x1 >= 0) together: within the table the two Clenshaw recurrences run
/// in one loop (independent chains: twice the work in little more than the time of one).
void fresnel_aux2(double x0, double x1, cd& h0, cd& h1) noexcept {
  if (!(x0 < kChebEnd && x1 < kChebEnd)) {
    h0 = fresnel_aux(x0), h1 = fresnel_aux(x1);
    return;
  }
  double t0 = 0, t1 = 0;
  const cd* c0 = cheb_piece(x0, t0);
  const cd* c1 = cheb_piece(x1, t1);
  cd a1(0, 0), a2(0, 0), b1(0, 0), b2(0, 0);
  for (int j = kChebDegree - 1; j >= 1; --j) {
    const cd a0 = c0[j] + 2 * t0 * a1 - a2;
    const cd b0 = c1[j] + 2 * t1 * b1 - b2;
    a2 = a1, a1 = a0;
    b2 = b1, b1 = b0;
  }
  h0 = c0[0] + t0 * a1 - a2;
  h1 = c1[0] + t1 * b1 - b2;
}
}  // namespace

cd fresnel_aux(double x) noexcept {  // h(x), x >= 0
  if (!(x < kChebEnd)) return fresnel_aux_series(x);
  double t = 0;
  const cd* c = cheb_piece(x, t);
  cd b1(0, 0), b2(0, 0);  // Clenshaw
  for (int j = kChebDegree - 1; j >= 1; --j) {
    const cd b0 = c[j] + 2 * t * b1 - b2;
    b2 = b1, b1 = b0;
  }
  return c[0] + t * b1 - b2;
}

bool closed_form_moments(double A, double B) noexcept {
  return std::abs(A) >= 0.5 && std::abs(A) >= 0.125 * std::abs(B);
}

namespace {
/// fresnel_moments_fast given e1 = e^{i (A/2 + B)}, the integrand's phase factor at tau = 1 (in
/// the general solve A/2 + B is the heading change of the branch: one sincos per branch
/// instead of one per evaluation).
Moments moments_fast(double A, double B, cd e1_in) noexcept {
  const double bmax = std::max(std::abs(B), std::abs(A + B));
  // |A| >= 1/2 keeps the two Fresnel ends >= 0.4 apart (little cancellation in their
  // difference); |A| >= |B| / 8 bounds the growth of m0's error through m1 = (... - B m0) / A
  // to 8x: MotionSolverSpiral.FastMomentsMatchTaylor finds 3.7e-14 against the Taylor moments
  // (5e-15 with the former |A| >= 1, |A| >= |B| / 2, which left more evaluations to Taylor).
  if (!(closed_form_moments(A, B)) || !std::isfinite(A) || !std::isfinite(B) ||
      bmax > kMaxSegmentPhaseRad)
    return fresnel_moments(A, B);
  // phase a tau^2 + b tau; for a < 0 the conjugate of the problem with (-a, -b).
  const bool neg = A < 0;
  const double a = std::abs(A) / 2, b = neg ? -B : B;
  const double inv_scale = 1 / std::sqrt(2 * std::numbers::pi * a);  // one sqrt, one division
  const double inv_2a = std::numbers::pi * inv_scale * inv_scale;    // 1 / (2a)
  const double x0 = b * inv_scale, x1 = (2 * a + b) * inv_scale;     // p(tau) / sqrt(2 pi a)
  const cd e1 = neg ? std::conj(e1_in) : e1_in;  // e^{i phi(1)} = e^{i (a + b)}, phi(0) = 0
  cd h0, h1;
  fresnel_aux2(std::abs(x0), std::abs(x1), h0, h1);
  const double s0 = x0 < 0 ? -1 : 1, s1 = x1 < 0 ? -1 : 1;
  cd q;  // int_{x0}^{x1} e^{i pi x^2/2} dx times e^{-i b^2 / (4a)}
  if (s0 == s1) {
    q = -s1 * (e1 * h1 - h0);
  } else {  // the stationary point is inside: F(x1) - F(x0) = (1 + i) - ...
    q = std::polar(1.0, -b * b * inv_2a / 2) * cd(1, 1) - e1 * h1 - h0;
  }
  cd m0 = (std::numbers::pi * inv_scale) * q;  // sqrt(pi / (2a)) q
  cd m1 = (cd(0, -1) * (e1 - 1.0) - b * m0) * inv_2a;
  if (neg) m0 = std::conj(m0), m1 = std::conj(m1);
  return {m0, m1};
}
}  // namespace

Moments fresnel_moments_fast(double A, double B) noexcept {
  return moments_fast(A, B, std::polar(1.0, A / 2 + B));
}

}  // namespace detail

Solutions<Segment> solve_equal_start(const DriveGeometry& g, const Pose& start,
                                     double w_start_rad_s, const Pose& target,
                                     const SolverOptions& opt) {
  check_inputs(g, start, target, opt);
  if (!std::isfinite(w_start_rad_s))
    throw std::invalid_argument("motion: start wheel speed must be finite");
  Solutions<Segment> out;
  const double r = g.wheel_radius_m, a = g.half_track_m, wmax = opt.limits.max_rad_s;
  const double w0 = w_start_rad_s;
  if (std::abs(w0) > wmax) {
    out.reason = Reason::start_over_limit;
    return out;
  }
  const cd rot = std::polar(1.0, -start.theta_rad);
  const cd zeta = rot * cd(target.x_m - start.x_m, target.y_m - start.y_m);
  const double base = wrap_angle_rad(target.theta_rad - start.theta_rad);
  const double scale = std::abs(zeta);
  bool any_root = false, any_turn = false, any_degenerate = false;
  for (int k = -opt.extra_turns; k <= opt.extra_turns; ++k) {
    const double dth = base + 2 * std::numbers::pi * k;
    const double c = 4 * a * dth / r;
    // With D0 = 0: A = r F- T/(2a) = 2 dtheta, B = 0, independent of T (the form (8)).
    const detail::Moments m = detail::fresnel_moments(2 * dth, 0.0);
    const cd c1 = r * w0 * (m.m0 - m.m1), c2 = r * m.m1;
    const cd rhs = zeta - 2 * a * dth * m.m1;
    const double det = cross(c1, c2);
    auto accept = [&](double T, double w11) {
      if (!(T >= opt.min_time_s && T <= opt.max_time_s)) return;
      any_root = true;
      const WheelSpeeds w1{w11, w11 + c / T};
      if (over(w1, wmax)) return;
      // End point (4) from the moments above: z = T [v0 m0 + (v1 - v0) m1] in the start frame
      // (the same evaluation Segment's constructor would repeat); this checks the linear solve.
      const double v1 = r * (w1.left_rad_s + w1.right_rad_s) / 2;
      const cd z =
          cd(start.x_m, start.y_m) + std::conj(rot) * (T * (r * w0 * m.m0 + (v1 - r * w0) * m.m1));
      const Pose end{z.real(), z.imag(), start.theta_rad + dth};
      if (!std::isfinite(end.x_m) || !std::isfinite(end.y_m)) return;
      const Segment s(Segment::KnownEnd{}, g, start, {w0, w0}, w1, T, end);
      if (lands(end, target, scale)) push(out, s);
    };
    const double tmin = std::max(opt.min_time_s, min_time_for_turn(c, 0.0, wmax));
    if (tmin > opt.max_time_s) continue;
    any_turn = true;
    if (std::abs(det) > 1e-14 * (std::abs(c1) * std::abs(c2) + 1e-300)) {
      const double p = cross(rhs, c2) / det, q = cross(c1, rhs) / det;
      if (p > 0) accept(p, q / p);
    } else if (std::abs(cross(c2, rhs)) <= 1e-9 * std::abs(c2) * std::max(1.0, std::abs(rhs))) {
      // A one-parameter family (start at rest, or no turn): take the fastest member.
      if (std::abs(c1) < 1e-300) {  // w0 == 0: rhs = q c2, T free
        const double q = dot(rhs, c2) / std::norm(c2);
        const double T = std::max(tmin, std::max(std::abs(q), std::abs(q + c)) / wmax);
        accept(T, q / T);
      } else {  // dtheta == 0: straight line, rhs = (r/2) T (w0 + w11)
        const double L = dot(rhs, c2) / std::norm(c2);  // T (w0 + w11)
        const double wf = L >= 0 ? wmax : -wmax;
        if (w0 + wf != 0 && L / (w0 + wf) > 0) {
          const double T = std::max(tmin, L / (w0 + wf));
          accept(T, L / T - w0);
        }
      }
    } else {
      any_degenerate = true;
    }
  }
  finish(out);
  if (!out.ok())
    out.reason = !any_turn        ? Reason::turn_too_fast
                 : any_root       ? Reason::wheel_limit
                 : any_degenerate ? Reason::degenerate
                                  : Reason::no_solution_in_window;
  return out;
}

Solutions<Segment> solve_spiral(const DriveGeometry& g, const Pose& start,
                                const WheelSpeeds& w_start, const Pose& target,
                                const SolverOptions& opt) {
  SolveStats unused;
  return solve_spiral(g, start, w_start, target, opt, unused);
}

Solutions<Segment> solve_spiral(const DriveGeometry& g, const Pose& start,
                                const WheelSpeeds& w_start, const Pose& target,
                                const SolverOptions& opt, SolveStats& stats) {
  stats = {};
  check_inputs(g, start, target, opt);
  check_speeds(w_start, "start");
  Solutions<Segment> out;
  const double r = g.wheel_radius_m, a = g.half_track_m, wmax = opt.limits.max_rad_s;
  if (over(w_start, wmax)) {
    out.reason = Reason::start_over_limit;
    return out;
  }
  const double d0 = w_start.right_rad_s - w_start.left_rad_s;
  const double v0 = r * (w_start.left_rad_s + w_start.right_rad_s) / 2;
  const cd rot = std::polar(1.0, -start.theta_rad);
  const cd zeta = rot * cd(target.x_m - start.x_m, target.y_m - start.y_m);
  const double base = wrap_angle_rad(target.theta_rad - start.theta_rad);
  const double scale = std::abs(zeta);
  bool any_root = false, any_turn = false;
  for (int k = -opt.extra_turns; k <= opt.extra_turns; ++k) {
    const double dth = base + 2 * std::numbers::pi * k;
    const double c = 4 * a * dth / r;
    // (6): D1 = c / T - D0; A = r F- T/(2a) = 2 dtheta - 2 B, B = r D0 T/(2a).
    struct Eval {
      double T = std::numeric_limits<double>::quiet_NaN();
      double G = 0, dG = 0;  // cross(m1, e) and dG/dT (NaN where not available)
      bool has_dG = false;   // dG is computed on demand (the grid does not need it)
      double A = 0, B = 0;
      cd e{};  // the miss zeta - K
      detail::Moments m{};
    };
    // dG/dT for Newton steps: dm_k/dT = beta i (m_{k+1} - m_{k+2}) (B = beta T; A moves with B),
    // m2 and m3 from k m_{k-1} + i (A m_{k+1} + B m_k) = e^{i phi(1)} - [k = 0]. The recurrence
    // divides by A: only where |A| >= 1 (elsewhere the secant step is used).
    const double beta_B = r * d0 / (2 * a);  // dB/dT
    const cd e_dth = std::polar(1.0, dth);   // e^{i (A/2 + B)}: A/2 + B = dtheta for every T
    auto derivative = [&](Eval& x) {
      if (x.has_dG) return x.dG;
      x.has_dG = true;
      x.dG = std::numeric_limits<double>::quiet_NaN();
      if (!(std::abs(x.A) >= 1)) return x.dG;
      const double beta = beta_B, T = x.T;
      const cd E1 = e_dth, iB(0, x.B), inv_iA(0, -1 / x.A);
      const cd m2 = (E1 - x.m.m0 - iB * x.m.m1) * inv_iA;
      const cd m3 = (E1 - 2.0 * x.m.m1 - iB * m2) * inv_iA;
      const cd dm0 = cd(0, beta) * (x.m.m1 - m2), dm1 = cd(0, beta) * (m2 - m3);
      const cd dK = v0 * (x.m.m0 - x.m.m1) + T * v0 * (dm0 - dm1) - (r * d0 / 2) * x.m.m1 +
                    (r / 2) * (c - d0 * T) * dm1;
      x.dG = cross(dm1, x.e) - cross(x.m.m1, dK);
      return x.dG;
    };
    // The latest evaluations (a ring): the refinement returns to its bracket's ends and the
    // root it reports is one of them, so neither costs a further evaluation.
    std::array<Eval, 4> recent{};
    std::size_t newest = 0;
    auto eval = [&](double T) -> Eval& {
      for (std::size_t i = 0; i < recent.size(); ++i) {  // newest first
        Eval& x = recent[(newest + recent.size() - i) % recent.size()];
        if (x.T == T) return x;
      }
      const double d1 = c / T - d0, B = beta_B * T, A = 2 * dth - 2 * B;
      ++stats.evaluations;
      const double bmax = std::max(std::abs(B), std::abs(A + B));
      const bool closed = detail::closed_form_moments(A, B);
      stats.moment_pieces += closed ? 1 : static_cast<std::size_t>(std::ceil(bmax / 4)) + 1;
      const detail::Moments m = detail::moments_fast(A, B, e_dth);
      const cd K = T * (v0 * (m.m0 - m.m1) + (r * d1 / 2) * m.m1);
      const cd e = zeta - K;
      newest = (newest + 1) % recent.size();
      recent[newest] = Eval{T, cross(m.m1, e), 0, false, A, B, e, m};
      return recent[newest];
    };
    // G / |m1|: the lateral miss in metres (e's part across m1; w11 moves the end along m1).
    auto lateral = [](const Eval& x) { return x.G / std::sqrt(std::norm(x.m.m1)); };
    // w11 moves the end point along N = T r m1: the part of the miss along N.
    auto w11_of = [&](const Eval& x) {
      const cd N = x.T * r * x.m.m1;
      return dot(N, x.e) / std::norm(N);
    };
    // Nor can the robot cover |zeta| faster than its mean speed allows: |v| is linear in t from
    // |v0| to at most r w_max, so |zeta| <= T (|v0| + r w_max) / 2 (no root below that T).
    const double lo = std::max(
        {opt.min_time_s, min_time_for_turn(c, d0, wmax), 2 * scale / (std::abs(v0) + r * wmax)});
    // The segment's phase rate is max(|B|, |2 dtheta - B|) with B = r D0 T / (2a): past the
    // T where that reaches kMaxSegmentPhaseRad no Segment exists, so the search (and its cost,
    // ~phase / 4 Taylor pieces per evaluation) stops there, whatever T_max is.
    double hi = opt.max_time_s;
    if (d0 != 0)
      hi = std::min(hi, (kMaxSegmentPhaseRad - 2 * std::abs(dth)) * 2 * a / (r * std::abs(d0)));
    if (lo > hi) continue;
    any_turn = true;
    auto accept = [&](double T) {
      any_root = true;
      ++stats.roots;
      const Eval& ev = eval(T);
      const double w11 = w11_of(ev);
      const WheelSpeeds w1{w11, w11 + c / T - d0};
      if (over(w1, wmax) || !std::isfinite(w11)) return;
      if (!(Segment::phase_bound_rad(g, w_start, w1, T) <= kMaxSegmentPhaseRad)) return;
      // End point (4) from the moments of this evaluation (the same ones Segment's constructor
      // would compute again): z = T [v0 (m0 - m1) + v1 m1] in the start frame.
      const double v1 = r * (w1.left_rad_s + w1.right_rad_s) / 2;
      const cd z = cd(start.x_m, start.y_m) +
                   std::conj(rot) * (T * (v0 * (ev.m.m0 - ev.m.m1) + v1 * ev.m.m1));
      const Pose end{z.real(), z.imag(), start.theta_rad + dth};
      if (!std::isfinite(end.x_m) || !std::isfinite(end.y_m)) return;
      if (lands(end, target, scale))
        push(out, Segment(Segment::KnownEnd{}, g, start, w_start, w1, T, end));
    };
    if (d0 == 0) {
      // B = 0 for every T: m0, m1 are constants (A = 2 dtheta), so g(T) = g0 - T g1 is affine.
      // A grid would find no sign change where g is identically zero (straight on the axis,
      // turning from rest onto the target's line): there every T in a window solves the lateral
      // condition, and the wheel speeds are w_i(T) = alpha_i / T + beta_i.
      const detail::Moments m = detail::fresnel_moments(2 * dth, 0.0);
      const double n1 = std::abs(m.m1);
      if (!(n1 > 1e-12)) continue;  // m1 = 0 (a full loop from equal speeds): w11 has no effect
      const double g0 = cross(m.m1, zeta), g1 = v0 * cross(m.m1, m.m0);
      const double tol = 1e-10 * n1 * std::max({1.0, std::abs(zeta), std::abs(v0) * hi});
      if (std::abs(g1) * hi > tol || std::abs(g0) > tol) {
        if (g1 != 0) {
          const double T = g0 / g1;
          if (T >= lo && T <= hi) accept(T);
        }
        continue;
      }
      // Identically zero: the admissible T form one interval in s = 1 / T; its ends are the
      // fastest and the slowest solution (both listed, fastest first after sorting).
      const double wa = w11_of(eval(1.0)), wb = w11_of(eval(2.0));
      const double alpha1 = 2 * (wa - wb), beta1 = 2 * wb - wa;
      double s_lo = 1 / hi, s_hi = 1 / lo;
      for (const auto& [al, be] : {std::pair{alpha1, beta1}, std::pair{alpha1 + c, beta1 - d0}}) {
        // -wmax <= al s + be <= wmax
        if (al == 0) {
          if (std::abs(be) > wmax) s_hi = -1;
          continue;
        }
        const double sa = (-wmax - be) / al, sb = (wmax - be) / al;
        s_lo = std::max(s_lo, std::min(sa, sb));
        s_hi = std::min(s_hi, std::max(sa, sb));
      }
      any_root = true;
      if (!(s_hi >= s_lo && s_hi > 0)) continue;
      accept(1 / s_hi);
      if (s_lo < s_hi * (1 - 1e-9)) accept(1 / s_lo);
      continue;
    }
    // g(T) = cross(m1, zeta) - T v0 cross(m1, m0) with m0, m1 functions of B = r D0 T / (2a)
    // only (A = 2 dtheta - 2 B). The integrand's phase depends on B through B (tau - tau^2), at
    // most B / 4, so m0 and m1 turn by at most dB / 4 rad when B moves by dB: g's sign changes
    // are ~4 pi apart in B. The grid is linear in T (so in B), with |dB| <= kGridStepB per step
    // (1.5 rad of phase; the geometric grid before had steps of up to ~14 near T_max, and many
    // wasted ones near T_min, where B hardly moves), and every step without a sign change is
    // checked by the cubic through g and g' at its ends: where that cubic comes near zero, the step
    // is halved (g' costs a fraction of an evaluation and also starts the Newton steps of the
    // refinement).
    const double dB = std::abs(r * d0 * (hi - lo) / (2 * a));
    const int n_grid =
        std::clamp(kGridMin + static_cast<int>(std::ceil(dB / kGridStepB)), kGridMin, kGridMax);
    // Refined until the lateral miss is <= 1e-11 m (relative to max(1, |zeta|)), or the bracket
    // is 1e-12 of T: far inside lands()' 1e-7.
    const double f_tol = 1e-11 * std::max(1.0, scale);
    // Safeguarded Newton inside each bracket the grid finds: a Newton step from the end with
    // the smaller |g| when it stays inside the bracket, else the bracket's secant point.
    struct Node {
      double T, G, dG;  // dG NaN where not available (|A| < 1)
    };
    auto refine = [&](const Node& p, const Node& q) {
      double ta = p.T, tb = q.T;
      double fa = lateral(eval(ta)), fb = lateral(eval(tb));
      // First the root of the cubic through G and G' at the bracket's ends (a few Newton steps
      // on the cubic, no evaluation): most roots then need two evaluations to reach f_tol.
      if (std::isfinite(p.dG) && std::isfinite(q.dG)) {
        const double h = q.T - p.T;
        double u = p.G / (p.G - q.G);
        for (int step = 0; step < 4; ++step) {
          const double u2 = u * u, u3 = u2 * u;
          const double v = (2 * u3 - 3 * u2 + 1) * p.G + (u3 - 2 * u2 + u) * h * p.dG +
                           (-2 * u3 + 3 * u2) * q.G + (u3 - u2) * h * q.dG;
          const double dv = (6 * u2 - 6 * u) * (p.G - q.G) + (3 * u2 - 4 * u + 1) * h * p.dG +
                            (3 * u2 - 2 * u) * h * q.dG;
          if (!(dv != 0)) break;
          u = std::clamp(u - v / dv, 0.0, 1.0);
        }
        const double t = p.T + u * h;
        if (t > std::min(ta, tb) && t < std::max(ta, tb)) {
          const double ft = lateral(eval(t));
          if (ft == 0) return t;
          if ((ft < 0) == (fa < 0))
            ta = t, fa = ft;
          else
            tb = t, fb = ft;
        }
      }
      for (int it = 0; it < 100; ++it) {
        const bool from_a = std::abs(fa) < std::abs(fb);
        Eval& x = eval(from_a ? ta : tb);
        if (std::abs(lateral(x)) <= f_tol || std::abs(tb - ta) <= 1e-12 * std::abs(tb)) return x.T;
        double t = x.T - x.G / derivative(x);
        const double lo_t = std::min(ta, tb), hi_t = std::max(ta, tb);
        if (!(t > lo_t && t < hi_t)) {
          t = (fb * ta - fa * tb) / (fb - fa);
          if (!(t > lo_t && t < hi_t)) t = 0.5 * (ta + tb);
        }
        const double ft = lateral(eval(t));
        if (ft == 0) return t;
        if ((ft < 0) == (fa < 0))
          ta = t, fa = ft;
        else
          tb = t, fb = ft;
      }
      return std::abs(fa) < std::abs(fb) ? ta : tb;
    };
    auto node = [&](double T) {
      ++stats.scan_evaluations;
      Eval& x = eval(T);
      return Node{T, x.G, derivative(x)};
    };
    // Whether the cubic Hermite interpolant of G on [p, q] (same sign at both ends) comes within
    // a fifth of the smaller end value of zero, or crosses it.
    auto dips = [](const Node& p, const Node& q) {
      const double h = q.T - p.T, s = p.G > 0 ? 1.0 : -1.0;
      if (!std::isfinite(p.dG) || !std::isfinite(q.dG)) return true;
      const double floor_G = 0.2 * std::min(std::abs(p.G), std::abs(q.G));
      // The Hermite basis functions of the slopes stay within 4/27 of zero: far from zero at
      // both ends with gentle slopes, the cubic cannot come near it (most steps end here).
      if (4.0 * floor_G - 4.0 / 27 * h * (std::abs(p.dG) + std::abs(q.dG)) >= floor_G) return false;
      for (int i = 1; i < 8; ++i) {
        const double u = i / 8.0, u2 = u * u, u3 = u2 * u;
        const double v = (2 * u3 - 3 * u2 + 1) * p.G + (u3 - 2 * u2 + u) * h * p.dG +
                         (-2 * u3 + 3 * u2) * q.G + (u3 - u2) * h * q.dG;
        if (s * v < floor_G) return true;
      }
      return false;
    };
    auto step = [&](auto& self, const Node& p, const Node& q, int depth) -> void {
      if (q.G == 0) return accept(q.T);
      if ((p.G < 0) != (q.G < 0)) return accept(refine(p, q));
      if (depth >= kGridHalvings || !dips(p, q)) return;
      const Node m = node(0.5 * (p.T + q.T));
      self(self, p, m, depth + 1);
      self(self, m, q, depth + 1);
    };
    Node prev = node(lo);
    if (prev.G == 0) accept(lo);
    for (int i = 1; i < n_grid; ++i) {
      const double t = i == n_grid - 1 ? hi : lo + (hi - lo) * i / (n_grid - 1);
      const Node next = node(t);
      step(step, prev, next, 0);
      prev = next;
    }
  }
  finish(out);
  if (!out.ok())
    out.reason = !any_turn  ? Reason::turn_too_fast
                 : any_root ? Reason::wheel_limit
                            : Reason::no_solution_in_window;
  return out;
}

namespace {
struct TwoSpiralProblem {
  const DriveGeometry& g;
  const Pose& start;
  const WheelSpeeds& w_start;
  const WheelSpeeds& w_final;
  cd zeta;
  double d0, df, v0, vf;
  struct Eval {
    double g, vm, dm;
  };
  // For total time T and split rho (T1 = rho T): heading (5) fixes Dm, the position is affine in
  // the intermediate speed vm; g is the component of the miss perpendicular to that direction.
  Eval eval(double dth, double T, double rho) const noexcept {
    const double r = g.wheel_radius_m, a = g.half_track_m, c = 4 * a * dth / r;
    const double t1 = rho * T, t2 = (1 - rho) * T;
    // dtheta = r/(2a) [(D0 + Dm) T1 + (Dm + Df) T2] / 2
    const double dm = (c - d0 * t1 - df * t2) / T;
    const double B1 = r * d0 * t1 / (2 * a), A1 = r * (dm - d0) * t1 / (2 * a);
    const double B2 = r * dm * t2 / (2 * a), A2 = r * (df - dm) * t2 / (2 * a);
    const detail::Moments m = detail::fresnel_moments(A1, B1);
    const detail::Moments n = detail::fresnel_moments(A2, B2);
    const cd eps = std::polar(1.0, B1 + A1 / 2);
    const cd K = t1 * v0 * (m.m0 - m.m1) + eps * t2 * vf * n.m1;
    const cd N = t1 * m.m1 + eps * t2 * (n.m0 - n.m1);
    const cd e = zeta - K;
    return Eval{cross(N, e) / std::max(std::abs(N), 1e-300), dot(N, e) / std::norm(N), dm};
  }
  bool make(double dth, double T, double rho, double wmax, const Pose& target, double scale,
            TwoSpiral& out) const {
    const Eval e = eval(dth, T, rho);
    const double sm = 2 * e.vm / g.wheel_radius_m;
    const WheelSpeeds wm{(sm - e.dm) / 2, (sm + e.dm) / 2};
    if (!std::isfinite(sm) || over(wm, wmax)) return false;
    if (!(Segment::phase_bound_rad(g, w_start, wm, rho * T) <= kMaxSegmentPhaseRad &&
          Segment::phase_bound_rad(g, wm, w_final, (1 - rho) * T) <= kMaxSegmentPhaseRad))
      return false;  // no Segment exists (the moments above were NaN there anyway)
    const Segment s1(g, start, w_start, wm, rho * T);
    const Segment s2(g, s1.end_pose(), wm, w_final, (1 - rho) * T);
    if (!lands(s2.end_pose(), target, scale)) return false;
    out = TwoSpiral{s1, s2};
    return true;
  }
};

TwoSpiralProblem make_problem(const DriveGeometry& g, const Pose& start, const WheelSpeeds& w0,
                              const Pose& target, const WheelSpeeds& wf) {
  const double r = g.wheel_radius_m;
  return TwoSpiralProblem{
      g,
      start,
      w0,
      wf,
      std::polar(1.0, -start.theta_rad) * cd(target.x_m - start.x_m, target.y_m - start.y_m),
      w0.right_rad_s - w0.left_rad_s,
      wf.right_rad_s - wf.left_rad_s,
      r * (w0.left_rad_s + w0.right_rad_s) / 2,
      r * (wf.left_rad_s + wf.right_rad_s) / 2};
}
}  // namespace

Solutions<TwoSpiral> solve_two_spiral(const DriveGeometry& g, const Pose& start,
                                      const WheelSpeeds& w_start, const Pose& target,
                                      const WheelSpeeds& w_final, const SolverOptions& opt,
                                      std::span<const double> ratios) {
  check_inputs(g, start, target, opt);
  check_speeds(w_start, "start");
  check_speeds(w_final, "final");
  Solutions<TwoSpiral> out;
  const double r = g.wheel_radius_m, a = g.half_track_m, wmax = opt.limits.max_rad_s;
  if (over(w_start, wmax) || over(w_final, wmax)) {
    out.reason = Reason::start_over_limit;
    return out;
  }
  static constexpr double kDefaultRatio[] = {0.5};
  if (ratios.empty()) ratios = kDefaultRatio;
  const TwoSpiralProblem pb = make_problem(g, start, w_start, target, w_final);
  const double base = wrap_angle_rad(target.theta_rad - start.theta_rad);
  const double scale = std::abs(pb.zeta);
  bool any_root = false, any_turn = false;
  for (double rho : ratios) {
    if (!(rho > 0 && rho < 1))
      throw std::invalid_argument("motion: two-spiral time ratio must be in (0, 1), got " +
                                  std::to_string(rho));
    for (int k = -opt.extra_turns; k <= opt.extra_turns; ++k) {
      const double dth = base + 2 * std::numbers::pi * k;
      const double c = 4 * a * dth / r;
      const double lo =
          std::max(opt.min_time_s, min_time_for_turn(c, rho * pb.d0 + (1 - rho) * pb.df, wmax));
      const double hi = opt.max_time_s;
      if (lo > hi) continue;
      any_turn = true;
      find_roots([&](double T) { return pb.eval(dth, T, rho).g; }, lo, hi, 40,
                 [&](double T) {
                   any_root = true;
                   TwoSpiral ts;
                   if (pb.make(dth, T, rho, wmax, target, scale, ts)) push(out, ts);
                 });
    }
  }
  finish(out);
  if (!out.ok())
    out.reason = !any_turn  ? Reason::turn_too_fast
                 : any_root ? Reason::wheel_limit
                            : Reason::no_solution_in_window;
  return out;
}

Solutions<TwoSpiral> solve_two_spiral_in_time(const DriveGeometry& g, const Pose& start,
                                              const WheelSpeeds& w_start, const Pose& target,
                                              const WheelSpeeds& w_final, double duration_s,
                                              const SolverOptions& opt) {
  check_inputs(g, start, target, opt);
  check_speeds(w_start, "start");
  check_speeds(w_final, "final");
  if (!(std::isfinite(duration_s) && duration_s > 0))
    throw std::invalid_argument("motion: two-spiral duration must be finite and > 0, got " +
                                std::to_string(duration_s));
  Solutions<TwoSpiral> out;
  const double r = g.wheel_radius_m, a = g.half_track_m, wmax = opt.limits.max_rad_s;
  if (over(w_start, wmax) || over(w_final, wmax)) {
    out.reason = Reason::start_over_limit;
    return out;
  }
  const TwoSpiralProblem pb = make_problem(g, start, w_start, target, w_final);
  const double base = wrap_angle_rad(target.theta_rad - start.theta_rad);
  const double scale = std::abs(pb.zeta);
  bool any_root = false, any_turn = false;
  for (int k = -opt.extra_turns; k <= opt.extra_turns; ++k) {
    const double dth = base + 2 * std::numbers::pi * k;
    const double c = 4 * a * dth / r;
    // |Dm| <= 2 wmax: |c - (rho D0 + (1 - rho) Df) T| <= 2 wmax T is linear in rho.
    if (std::abs(c) > 4 * wmax * duration_s) continue;
    any_turn = true;
    // Symmetric and collinear cases make g vanish identically at rho = 1/2: take it directly.
    if (std::abs(pb.eval(dth, duration_s, 0.5).g) <= 1e-12 * std::max(1.0, scale)) {
      any_root = true;
      TwoSpiral ts;
      if (pb.make(dth, duration_s, 0.5, wmax, target, scale, ts)) {
        push(out, ts);
        continue;
      }
    }
    find_roots([&](double rho) { return pb.eval(dth, duration_s, rho).g; }, 0.02, 0.98, 24,
               [&](double rho) {
                 any_root = true;
                 TwoSpiral ts;
                 if (pb.make(dth, duration_s, rho, wmax, target, scale, ts)) push(out, ts);
               });
  }
  // All candidates take the same time: order by the peak intermediate wheel speed (smoothest
  // first; this also puts forward motion ahead of reversals when the ends drive forward).
  std::sort(out.items.begin(), out.items.begin() + static_cast<std::ptrdiff_t>(out.count),
            [](const TwoSpiral& x, const TwoSpiral& y) {
              auto peak = [](const TwoSpiral& t) {
                return std::max(std::abs(t.first.end_wheels().left_rad_s),
                                std::abs(t.first.end_wheels().right_rad_s));
              };
              return peak(x) < peak(y);
            });
  if (out.count) out.reason = Reason::ok;
  if (!out.ok())
    out.reason = !any_turn  ? Reason::turn_too_fast
                 : any_root ? Reason::wheel_limit
                            : Reason::no_solution_in_window;
  return out;
}

std::vector<std::vector<Point>> reachable_region_equal_start(const DriveGeometry& g,
                                                             const Pose& start,
                                                             double w_start_rad_s,
                                                             double theta1_rad,
                                                             const SolverOptions& opt) {
  check_inputs(g, start, start, opt);
  const double r = g.wheel_radius_m, a = g.half_track_m, wmax = opt.limits.max_rad_s;
  const double w0 = w_start_rad_s;
  std::vector<std::vector<Point>> regions;
  if (!(std::abs(w0) <= wmax)) return regions;
  const double base = wrap_angle_rad(theta1_rad - start.theta_rad);
  for (int k = -opt.extra_turns; k <= opt.extra_turns; ++k) {
    const double dth = base + 2 * std::numbers::pi * k;
    const double c = 4 * a * dth / r;
    // Feasible (p, q) = (T, T w11): Tmin <= p <= Tmax, |q| <= wmax p, |q + c| <= wmax p.
    struct V {
      double p, q;
    };
    const double qb = wmax * opt.max_time_s + std::abs(c) + 1;
    std::vector<V> poly{
        {opt.min_time_s, -qb}, {opt.max_time_s, -qb}, {opt.max_time_s, qb}, {opt.min_time_s, qb}};
    // half-planes alpha p + beta q <= gamma
    const double hp[4][3] = {{-wmax, 1, 0}, {-wmax, -1, 0}, {-wmax, 1, -c}, {-wmax, -1, c}};
    for (const auto& h : hp) {
      std::vector<V> next;
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const V P = poly[i], Q = poly[(i + 1) % poly.size()];
        const double fp = h[0] * P.p + h[1] * P.q - h[2], fq = h[0] * Q.p + h[1] * Q.q - h[2];
        if (fp <= 0) next.push_back(P);
        if (fp * fq < 0) {
          const double t = fp / (fp - fq);
          next.push_back({P.p + t * (Q.p - P.p), P.q + t * (Q.q - P.q)});
        }
      }
      poly = std::move(next);
      if (poly.empty()) break;
    }
    if (poly.size() < 3) continue;
    const detail::Moments m = detail::fresnel_moments(2 * dth, 0.0);
    const cd rot = std::polar(1.0, start.theta_rad);
    const cd c1 = r * w0 * (m.m0 - m.m1), c2 = r * m.m1, c0 = 2 * a * dth * m.m1;
    std::vector<Point> region;
    for (const V& v : poly) {
      const cd z = cd(start.x_m, start.y_m) + rot * (c0 + v.p * c1 + v.q * c2);
      region.push_back({z.real(), z.imag()});
    }
    regions.push_back(std::move(region));
  }
  return regions;
}

std::vector<Point> reachable_region(const DriveGeometry& g, const Pose& start,
                                    const WheelSpeeds& w_start, double theta1_rad,
                                    const SolverOptions& opt, std::size_t samples) {
  check_inputs(g, start, start, opt);
  check_speeds(w_start, "start");
  const double r = g.wheel_radius_m, a = g.half_track_m, wmax = opt.limits.max_rad_s;
  std::vector<Point> lo_curve, hi_curve;
  if (samples > kMaxRegionSamples)
    throw std::invalid_argument(
        "motion: reachable_region samples must be <= " + std::to_string(kMaxRegionSamples) +
        ", got " + std::to_string(samples));
  if (over(w_start, wmax) || samples < 2) return {};
  const double d0 = w_start.right_rad_s - w_start.left_rad_s;
  const double dth = wrap_angle_rad(theta1_rad - start.theta_rad);
  const double c = 4 * a * dth / r;
  const double lo = std::max(opt.min_time_s, min_time_for_turn(c, d0, wmax));
  const double hi = opt.max_time_s;
  if (lo > hi) return {};
  for (std::size_t i = 0; i < samples; ++i) {
    const double T = lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(samples - 1);
    const double d1 = c / T - d0;
    const double wlo = std::max(-wmax, -wmax - d1), whi = std::min(wmax, wmax - d1);
    if (wlo > whi) continue;
    for (int side = 0; side < 2; ++side) {
      const double w11 = side == 0 ? wlo : whi;
      if (!(Segment::phase_bound_rad(g, w_start, {w11, w11 + d1}, T) <= kMaxSegmentPhaseRad))
        continue;  // beyond what one Segment may sweep
      const Segment s(g, start, w_start, {w11, w11 + d1}, T);
      (side == 0 ? lo_curve : hi_curve).push_back({s.end_pose().x_m, s.end_pose().y_m});
    }
  }
  std::vector<Point> outline = lo_curve;
  outline.insert(outline.end(), hi_curve.rbegin(), hi_curve.rend());
  return outline;
}

namespace {
constexpr double kTwoPi = 2 * std::numbers::pi;
double mod2pi(double x) noexcept {
  x = std::fmod(x, kTwoPi);
  return x < 0 ? x + kTwoPi : x;
}
cd left_of(double th) noexcept {
  return {-std::sin(th), std::cos(th)};
}
}  // namespace

DubinsPath dubins_csc(const Pose& from, const Pose& to, double R) {
  validate_pose(from, "Dubins start");
  validate_pose(to, "Dubins goal");
  if (!(std::isfinite(R) && R > 0))
    throw std::invalid_argument("motion: Dubins turn radius must be > 0, got " + std::to_string(R));
  const cd p0(from.x_m, from.y_m), p1(to.x_m, to.y_m);
  DubinsPath best;
  double best_len = std::numeric_limits<double>::infinity();
  for (int w = 0; w < 4; ++w) {
    const bool l1 = (w & 1) == 0, l2 = (w & 2) == 0;
    // circle centres: R to the left (L) or right (R) of the heading
    const cd c0 = p0 + (l1 ? R : -R) * left_of(from.theta_rad);
    const cd c1 = p1 + (l2 ? R : -R) * left_of(to.theta_rad);
    const cd dc = c1 - c0;
    const double D = std::abs(dc);
    double psi = 0, ell = 0;
    if (l1 == l2) {  // outer tangent: c1 - c0 = ell u(psi)
      ell = D;
      psi = D > 0 ? std::arg(dc) : from.theta_rad;
    } else {  // inner tangent: c1 - c0 = ell u(psi) -+ 2R left(psi)
      if (D < 2 * R) continue;
      ell = std::sqrt(std::max(0.0, D * D - 4 * R * R));
      psi = std::arg(dc) + (l1 ? 1 : -1) * std::atan2(2 * R, ell);
    }
    DubinsPath d;
    d.left1 = l1, d.left2 = l2, d.radius_m = R, d.straight_m = ell;
    d.arc1_rad = l1 ? mod2pi(psi - from.theta_rad) : mod2pi(from.theta_rad - psi);
    d.arc2_rad = l2 ? mod2pi(to.theta_rad - psi) : mod2pi(psi - to.theta_rad);
    // full turns that are rounding noise
    if (d.arc1_rad > kTwoPi - 1e-9) d.arc1_rad = 0;
    if (d.arc2_rad > kTwoPi - 1e-9) d.arc2_rad = 0;
    if (d.length_m() < best_len) best_len = d.length_m(), best = d;
  }
  return best;
}

std::vector<Pose> dubins_waypoints(const Pose& from, const Pose& to, const DubinsPath& d,
                                   double max_arc_rad, double max_straight_m) {
  validate_pose(from, "Dubins start");
  validate_pose(to, "Dubins goal");
  if (!(std::isfinite(max_arc_rad) && max_arc_rad > 0) ||
      !(std::isfinite(max_straight_m) && max_straight_m > 0))
    throw std::invalid_argument("motion: Dubins piece sizes must be finite and > 0, got " +
                                std::to_string(max_arc_rad) + " rad, " +
                                std::to_string(max_straight_m) + " m");
  if (!(std::isfinite(d.radius_m) && d.radius_m > 0 && std::isfinite(d.straight_m) &&
        d.straight_m >= 0 && std::isfinite(d.arc1_rad) && std::isfinite(d.arc2_rad)))
    throw std::invalid_argument("motion: Dubins path must be finite with a radius > 0");
  const double pieces = std::ceil(d.straight_m / max_straight_m) +
                        std::ceil(std::abs(d.arc1_rad) / max_arc_rad) +
                        std::ceil(std::abs(d.arc2_rad) / max_arc_rad);
  if (!(pieces <= static_cast<double>(kMaxDubinsPieces)))
    throw std::invalid_argument("motion: the route (" + std::to_string(d.length_m()) +
                                " m) needs " + std::to_string(pieces) +
                                " pieces, over the limit of " + std::to_string(kMaxDubinsPieces) +
                                ": the goal is too far for this time window and speed");
  std::vector<Pose> out;
  const double R = d.radius_m;
  auto arc = [&](Pose p, bool left, double ang) {
    if (ang < 1e-3) return p;
    const int n = std::max(1, static_cast<int>(std::ceil(ang / max_arc_rad - 1e-9)));
    const cd c = cd(p.x_m, p.y_m) + (left ? R : -R) * left_of(p.theta_rad);
    const double th0 = p.theta_rad;
    for (int i = 1; i <= n; ++i) {
      const double th = th0 + (left ? 1 : -1) * ang * i / n;
      const cd q = c - (left ? R : -R) * left_of(th);
      p = {q.real(), q.imag(), th};
      out.push_back(p);
    }
    return p;
  };
  Pose p = arc(from, d.left1, d.arc1_rad);
  if (d.straight_m > 1e-6) {
    const int n = std::max(1, static_cast<int>(std::ceil(d.straight_m / max_straight_m - 1e-9)));
    const Pose s = p;
    for (int i = 1; i <= n; ++i) {
      const double l = d.straight_m * i / n;
      p = {s.x_m + l * std::cos(s.theta_rad), s.y_m + l * std::sin(s.theta_rad), s.theta_rad};
      out.push_back(p);
    }
  }
  arc(p, d.left2, d.arc2_rad);
  // the last point is the goal itself (exact, not the rounded arc end)
  if (out.empty() || std::hypot(out.back().x_m - to.x_m, out.back().y_m - to.y_m) > 1e-6 * R)
    out.push_back(to);
  else
    out.back() = to;
  return out;
}

double default_turn_radius_m(const DriveGeometry& g, double v, const WheelLimits& lim) noexcept {
  const double a = g.half_track_m, head = g.wheel_radius_m * lim.max_rad_s - std::abs(v);
  if (!(head > 0)) return 1e3 * a;
  return std::max(2 * a, 3 * a * std::abs(v) / head);
}

namespace {

struct LegContext {
  const DriveGeometry& g;
  const SolverOptions& opt;  // as given
  SolverOptions opt0;        // k = 0 only
  double cruise;             // m/s at intermediate Dubins poses
  double radius;             // Dubins turn radius
};

double leg_length(const TwoSpiral& t) noexcept {
  return t.first.length_m() + t.second.length_m();
}

/// One direct two-spiral leg of (near) nominal duration; nullopt when there is none.
std::optional<TwoSpiral> direct_leg(const LegContext& c, const Pose& p, const WheelSpeeds& w,
                                    const Pose& q, const WheelSpeeds& wq, bool thorough,
                                    Reason& why) {
  const DriveGeometry& g = c.g;
  const double chord = std::hypot(q.x_m - p.x_m, q.y_m - p.y_m);
  const double ang = std::atan2(q.y_m - p.y_m, q.x_m - p.x_m);
  const double dev =
      std::abs(wrap_angle_rad(p.theta_rad - ang)) + std::abs(wrap_angle_rad(q.theta_rad - ang));
  // Nominal duration: the chord lengthened by the heading deviations from it, over the mean
  // of the end speeds (at least a quarter of the top speed).
  const double vmean = std::max(
      0.25 * g.wheel_radius_m * c.opt.limits.max_rad_s,
      g.wheel_radius_m *
          (std::abs(w.left_rad_s + w.right_rad_s) + std::abs(wq.left_rad_s + wq.right_rad_s)) / 4);
  const double t_nom = std::max(c.opt.min_time_s, chord * (1 + 0.25 * dev) / vmean);
  static constexpr double kQuick[] = {1.0, 1.25, 0.85};
  static constexpr double kThorough[] = {1.6, 2.2, 3.0};
  auto attempt = [&](std::span<const double> stretch,
                     const SolverOptions& o) -> std::optional<TwoSpiral> {
    for (double k : stretch) {
      const double T = t_nom * k;
      if (T > o.max_time_s) break;
      const Solutions<TwoSpiral> sol = solve_two_spiral_in_time(g, p, w, q, wq, T, o);
      if (sol.ok()) {  // the shortest of the candidates (no detours)
        std::size_t best = 0;
        for (std::size_t j = 1; j < sol.count; ++j)
          if (leg_length(sol.items[j]) < leg_length(sol.items[best])) best = j;
        return sol.items[best];
      }
      why = sol.reason;
    }
    return std::nullopt;
  };
  if (auto s = attempt(kQuick, c.opt0)) return s;
  if (!thorough) return std::nullopt;
  if (c.opt.extra_turns > 0)
    if (auto s = attempt(kQuick, c.opt)) return s;
  if (auto s = attempt(kThorough, c.opt)) return s;
  static constexpr double kRatios[] = {0.5, 0.3, 0.7};
  const Solutions<TwoSpiral> sol = solve_two_spiral(g, p, w, q, wq, c.opt, kRatios);
  if (sol.ok()) return sol.best();
  why = sol.reason;
  return std::nullopt;
}

/// Plans p (w) -> q (wq) into `out` (direct, or through Dubins poses). Returns the reason.
Reason plan_leg(const LegContext& c, const Pose& p, const WheelSpeeds& w, const Pose& q,
                const WheelSpeeds& wq, int depth, std::vector<Segment>& out) {
  Reason why = Reason::no_solution_in_window;
  const DubinsPath dub = dubins_csc(p, q, c.radius);
  const double chord = std::hypot(q.x_m - p.x_m, q.y_m - p.y_m);
  const std::optional<TwoSpiral> direct = direct_leg(c, p, w, q, wq, false, why);
  const double budget = 1.25 * dub.length_m() + 0.05 * c.radius;
  if (direct && (leg_length(*direct) <= budget || depth > 0)) {
    out.push_back(direct->first);
    out.push_back(direct->second);
    return Reason::ok;
  }
  for (double rf : {1.0, 1.5, 0.7, 2.2}) {
    if (depth > 0 || !(chord > 0)) break;
    // Dubins route between the ends; a leg that starts or ends at rest gets a straight piece
    // there (from or to rest, a spiral pair cannot straighten out: at zero speed and zero
    // rotation the curvature of the spiral next to it is constant).
    const double rw = c.g.wheel_radius_m, R = c.radius * rf;
    const bool rest0 = std::abs(rw * (w.left_rad_s + w.right_rad_s) / 2) < 0.05 * c.cruise;
    const bool rest1 = std::abs(rw * (wq.left_rad_s + wq.right_rad_s) / 2) < 0.05 * c.cruise;
    const double sl = 0.5 * R;
    const Pose p1 = rest0 ? Pose{p.x_m + sl * std::cos(p.theta_rad),
                                 p.y_m + sl * std::sin(p.theta_rad), p.theta_rad}
                          : p;
    const Pose q1 = rest1 ? Pose{q.x_m - sl * std::cos(q.theta_rad),
                                 q.y_m - sl * std::sin(q.theta_rad), q.theta_rad}
                          : q;
    const double max_straight = 0.8 * c.opt.max_time_s * c.cruise;
    std::vector<Pose> raw;
    if (rest0) raw.push_back(p1);
    for (const Pose& v :
         dubins_waypoints(p1, q1, dubins_csc(p1, q1, R), std::numbers::pi / 2, max_straight))
      raw.push_back(v);
    if (rest1) raw.push_back(q);
    // Merge poses closer than 0.3 R: the later one replaces the earlier, except that the
    // straight piece out of rest is kept (and the goal always stays).
    std::vector<Pose> via;
    bool sticky = false;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const bool goal = i + 1 == raw.size();
      const Pose& prev = via.empty() ? p : via.back();
      const bool near = std::hypot(raw[i].x_m - prev.x_m, raw[i].y_m - prev.y_m) < 1e-3 * R;
      if (near && !via.empty() && !sticky) {
        via.back() = raw[i];
      } else if (!near || goal) {
        via.push_back(raw[i]);
        sticky = rest0 && i == 0;
      }
    }
    if (via.size() >= 2) {
      std::vector<Segment> sub;
      const double wc = c.cruise / c.g.wheel_radius_m;
      Pose a = p;
      WheelSpeeds wa = w;
      Reason r = Reason::ok;
      for (std::size_t i = 0; i < via.size() && r == Reason::ok; ++i) {
        const WheelSpeeds wb = i + 1 == via.size() ? wq : WheelSpeeds{wc, wc};
        r = plan_leg(c, a, wa, via[i], wb, depth + 1, sub);
        a = sub.empty() ? a : sub.back().end_pose();
        wa = wb;
      }
      if (r == Reason::ok) {
        double len = 0;
        for (const Segment& s : sub) len += s.length_m();
        if (!direct || len < leg_length(*direct)) {
          out.insert(out.end(), sub.begin(), sub.end());
          return Reason::ok;
        }
      } else {
        why = r;
      }
    }
  }
  if (direct) {
    out.push_back(direct->first);
    out.push_back(direct->second);
    return Reason::ok;
  }
  if (depth == 0) {  // last resort: the thorough direct search
    if (const auto s = direct_leg(c, p, w, q, wq, true, why)) {
      out.push_back(s->first);
      out.push_back(s->second);
      return Reason::ok;
    }
  }
  return why;
}

}  // namespace

namespace {
PathPlan plan_states(const DriveGeometry& g, const Pose& start, const WheelSpeeds& w_start,
                     std::span<const Waypoint> points, const SolverOptions& opt,
                     double cruise_m_s) {
  g.validate();
  opt.validate();
  validate_pose(start, "start");
  check_speeds(w_start, "start");
  PathPlan plan;
  Pose p = start;
  WheelSpeeds w = w_start;
  std::vector<Segment> segs;
  segs.reserve(2 * points.size());
  std::size_t counted = 0;
  double total = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    validate_pose(points[i].pose, "waypoint");
    check_speeds(points[i].wheels, "waypoint");
    const WheelSpeeds& wq = points[i].wheels;
    const double vmax = g.wheel_radius_m * opt.limits.max_rad_s;
    const double vends =
        g.wheel_radius_m *
        (std::abs(w.left_rad_s + w.right_rad_s) + std::abs(wq.left_rad_s + wq.right_rad_s)) / 4;
    const double cruise = cruise_m_s > 0 ? cruise_m_s : std::clamp(vends, 0.25 * vmax, 0.5 * vmax);
    SolverOptions o0 = opt;
    o0.extra_turns = 0;
    const LegContext c{g, opt, o0, cruise, default_turn_radius_m(g, cruise, opt.limits)};
    const Reason r = plan_leg(c, p, w, points[i].pose, wq, 0, segs);
    if (r != Reason::ok) {
      plan.reason = r;
      plan.failed_leg = i;
      plan.trajectory = Trajectory(std::move(segs));
      return plan;
    }
    p = segs.back().end_pose();
    w = wq;
    for (; counted < segs.size(); ++counted) total += segs[counted].duration_s();
    plan.waypoint_t_s.push_back(total);
  }
  plan.trajectory = Trajectory(std::move(segs));
  return plan;
}
}  // namespace

PathPlan plan_through_states(const DriveGeometry& g, const Pose& start, const WheelSpeeds& w_start,
                             std::span<const Waypoint> points, const SolverOptions& opt) {
  return plan_states(g, start, w_start, points, opt, 0.0);
}

PathPlan plan_through(const DriveGeometry& g, const Pose& start, const WheelSpeeds& w_start,
                      std::span<const Pose> poses, double cruise_m_s, const SolverOptions& opt,
                      const WheelSpeeds& w_final) {
  if (!(std::isfinite(cruise_m_s) && cruise_m_s > 0))
    throw std::invalid_argument("motion: cruise speed must be finite and > 0, got " +
                                std::to_string(cruise_m_s));
  g.validate();
  const double wc = cruise_m_s / g.wheel_radius_m;
  if (wc > opt.limits.max_rad_s)
    throw std::invalid_argument(
        "motion: cruise speed " + std::to_string(cruise_m_s) + " m/s needs " + std::to_string(wc) +
        " rad/s, over the wheel limit " + std::to_string(opt.limits.max_rad_s));
  std::vector<Waypoint> pts;
  pts.reserve(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i)
    pts.push_back({poses[i], i + 1 == poses.size() ? w_final : WheelSpeeds{wc, wc}});
  return plan_states(g, start, w_start, pts, opt, cruise_m_s);
}

}  // namespace argonaut::motion
