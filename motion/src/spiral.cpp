// Generalized Cornu spiral (4) evaluated through generalized Fresnel moments (ERRATA "Numerical
// note"), lines, arcs and trajectories.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "argonaut/motion/spiral.hpp"

namespace argonaut::motion {

namespace detail {

namespace {
// kInv[k] = 1 / k (k >= 1), kWeight[j] = 2 / (2 j + 1)
constexpr auto kInv = [] {
  std::array<double, 66> t{};
  for (std::size_t k = 1; k < t.size(); ++k) t[k] = 1.0 / static_cast<double>(k);
  return t;
}();
constexpr auto kWeight = [] {
  std::array<double, 33> t{};
  for (std::size_t j = 0; j < t.size(); ++j) t[j] = 2.0 / static_cast<double>(2 * j + 1);
  return t;
}();
}  // namespace

Moments fresnel_moments(double A, double B, double u) noexcept {
  // Pieces of half-width delta with max|phi'| delta + |A| delta^2 / 2 <= R: the local phase
  // p s + q s^2 (s in [-1, 1]) then has |p| + |q| <= R and its exponential's Taylor series
  // converges with no cancellation to speak of (terms peak at R^2/2 = 2).
  constexpr double R = 2.0;
  Moments out{{0, 0}, {0, 0}};
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (!std::isfinite(A) || !std::isfinite(B) || !std::isfinite(u))
    return {{kNaN, kNaN}, {kNaN, kNaN}};
  if (!(u > 0)) return out;
  const double bmax = std::max(std::abs(B), std::abs(B + A * u));
  // Refuse rather than cap the piece count (a capped count gives wrong moments).
  if (bmax * u > (1 + 1e-6) * kMaxSegmentPhaseRad) return {{kNaN, kNaN}, {kNaN, kNaN}};
  const double delta_max = 2 * R / (bmax + std::sqrt(bmax * bmax + 2 * std::abs(A) * R));
  const double pieces = std::ceil(u / (2 * delta_max));
  const long n = pieces < 1 ? 1 : static_cast<long>(pieces);
  const double delta = u / (2 * static_cast<double>(n));
  double m0r = 0, m0i = 0, m1r = 0, m1i = 0;
  for (long j = 0; j < n; ++j) {
    const double c = (2 * static_cast<double>(j) + 1) * delta;
    const double beta = B + A * c;
    const double p = beta * delta, q = A * delta * delta / 2;
    // Taylor coefficients of exp(i (p s + q s^2)): (k+1) c_{k+1} = i (p c_k + 2 q c_{k-1}).
    // Odd c_{2j-1} go into I1 and even c_{2j} into I0, both with weight 2 / (2j + 1): the loop
    // takes them in pairs, with tabulated reciprocals (no division, no branch).
    double pr = 1, pi = 0;    // c_k (k even)
    double qr = 0, qi = 0;    // c_{k-1}
    double i0r = 2, i0i = 0;  // sum over even k of 2 c_k / (k + 1)
    double i1r = 0, i1i = 0;  // sum over odd k of 2 c_k / (k + 2)
    for (int t = 1; t < 32; ++t) {
      // c_{2j-1} from c_{2j-2} (= p) and c_{2j-3} (= q)
      const double inv1 = kInv[2 * t - 1];
      const double ar = p * pr + 2 * q * qr, ai = p * pi + 2 * q * qi;
      const double or_ = -ai * inv1, oi = ar * inv1;
      // c_{2j} from c_{2j-1} and c_{2j-2}
      const double inv2 = kInv[2 * t];
      const double br = p * or_ + 2 * q * pr, bi = p * oi + 2 * q * pi;
      const double er = -bi * inv2, ei = br * inv2;
      const double w = kWeight[t];
      i1r += w * or_, i1i += w * oi;
      i0r += w * er, i0i += w * ei;
      qr = or_, qi = oi;
      pr = er, pi = ei;
      if (std::abs(er) + std::abs(ei) + std::abs(or_) + std::abs(oi) < 1e-18) break;
    }
    const double ph = (B + A * c / 2) * c;
    const double er = std::cos(ph) * delta, ei = std::sin(ph) * delta;
    m0r += er * i0r - ei * i0i;
    m0i += er * i0i + ei * i0r;
    // tau = c + delta s: m1 piece = e (c I0 + delta I1)
    const double jr = c * i0r + delta * i1r, ji = c * i0i + delta * i1i;
    m1r += er * jr - ei * ji;
    m1i += er * ji + ei * jr;
  }
  out.m0 = {m0r, m0i};
  out.m1 = {m1r, m1i};
  return out;
}

}  // namespace detail

namespace {
std::string num(double x) {
  return std::to_string(x);
}
bool finite(const WheelSpeeds& w) {
  return std::isfinite(w.left_rad_s) && std::isfinite(w.right_rad_s);
}
}  // namespace

Segment::Segment(const DriveGeometry& geometry, const Pose& start, const WheelSpeeds& w_start,
                 const WheelSpeeds& w_end, double duration_s)
    : g_(geometry), start_(start), w0_(w_start), w1_(w_end), T_(duration_s) {
  g_.validate();
  validate_pose(start, "segment start");
  if (!finite(w_start) || !finite(w_end))
    throw std::invalid_argument("motion: segment wheel speeds must be finite");
  if (!(std::isfinite(duration_s) && duration_s > 0))
    throw std::invalid_argument("motion: segment duration T must be finite and > 0, got " +
                                num(duration_s));
  const double phase = phase_bound_rad(g_, w0_, w1_, T_);
  if (!(phase <= kMaxSegmentPhaseRad))
    throw std::invalid_argument("motion: segment sweeps a heading phase of up to " + num(phase) +
                                " rad (max |omega| T), over the limit of " +
                                num(kMaxSegmentPhaseRad) + " rad: split the motion");
  end_ = pose_at(T_);
}

double Segment::phase_bound_rad(const DriveGeometry& g, const WheelSpeeds& w0,
                                const WheelSpeeds& w1, double T) noexcept {
  const double k = g.wheel_radius_m / (2 * g.half_track_m);
  return k *
         std::max(std::abs(w0.right_rad_s - w0.left_rad_s),
                  std::abs(w1.right_rad_s - w1.left_rad_s)) *
         std::abs(T);
}

Segment Segment::line(const DriveGeometry& g, const Pose& start, double length_m, double v_m_s) {
  const double v = std::abs(v_m_s);
  if (!(v > 0) || !std::isfinite(length_m) || length_m == 0)
    throw std::invalid_argument("motion: line needs a non-zero length and speed, got length " +
                                num(length_m) + " m, speed " + num(v_m_s) + " m/s");
  const double w = std::copysign(v, length_m) / g.wheel_radius_m;
  return Segment(g, start, {w, w}, {w, w}, std::abs(length_m) / v);
}

Segment Segment::arc(const DriveGeometry& g, const Pose& start, double radius_m, double angle_rad,
                     double v_m_s) {
  const double v = std::abs(v_m_s);
  if (!(v > 0) || !std::isfinite(radius_m) || radius_m == 0 || !std::isfinite(angle_rad) ||
      angle_rad == 0)
    throw std::invalid_argument("motion: arc needs non-zero radius, angle and speed, got radius " +
                                num(radius_m) + " m, angle " + num(angle_rad) + " rad");
  // Forward along the arc; the sign of radius picks the side, the sign of angle the direction
  // of travel relative to the heading change.
  const double omega = v / radius_m;
  const double T = std::abs(angle_rad * radius_m) / v;
  const double vs = (angle_rad * radius_m > 0) ? v : -v;
  const double om = (angle_rad > 0) ? std::abs(omega) : -std::abs(omega);
  const WheelSpeeds w = inverse_kinematics(g, {vs, om});
  return Segment(g, start, w, w, T);
}

double Segment::f_plus() const noexcept {
  return (w1_.left_rad_s + w1_.right_rad_s) - (w0_.left_rad_s + w0_.right_rad_s);
}
double Segment::f_minus() const noexcept {
  return (w1_.right_rad_s - w1_.left_rad_s) - (w0_.right_rad_s - w0_.left_rad_s);
}

Pose Segment::pose_at(double t_s) const noexcept {
  const double r = g_.wheel_radius_m, a = g_.half_track_m;
  const double d0 = w0_.right_rad_s - w0_.left_rad_s;
  const double A = r * f_minus() * T_ / (2 * a), B = r * d0 * T_ / (2 * a);
  const double v0 = r * (w0_.left_rad_s + w0_.right_rad_s) / 2;
  const double v1 = r * (w1_.left_rad_s + w1_.right_rad_s) / 2;
  const double u = t_s / T_;
  const detail::Moments m = detail::fresnel_moments(A, B, u);
  const std::complex<double> z =
      T_ * std::polar(1.0, start_.theta_rad) * (v0 * m.m0 + (v1 - v0) * m.m1);
  return {start_.x_m + z.real(), start_.y_m + z.imag(), start_.theta_rad + (B + A * u / 2) * u};
}

MotionState Segment::at(double t_s) const noexcept {
  const double t = std::clamp(t_s, 0.0, T_);
  MotionState s;
  s.t_s = t;
  s.pose = (t == T_) ? end_ : pose_at(t);
  const double u = t / T_;
  s.wheels = {w0_.left_rad_s + (w1_.left_rad_s - w0_.left_rad_s) * u,
              w0_.right_rad_s + (w1_.right_rad_s - w0_.right_rad_s) * u};
  const BodyVelocity b = forward_kinematics(g_, s.wheels);
  s.v_m_s = b.v_m_s;
  s.omega_rad_s = b.omega_rad_s;
  s.curvature_1_m = b.v_m_s != 0 ? b.omega_rad_s / b.v_m_s : 0;
  // length travelled: int_0^t |v| with v linear
  const double v0 = forward_kinematics(g_, w0_).v_m_s;
  const double v1 = b.v_m_s;
  if (v0 * v1 >= 0) {
    s.s_m = std::abs(v0 + v1) / 2 * t;
  } else {
    const double tz = t * v0 / (v0 - v1);
    s.s_m = std::abs(v0) / 2 * tz + std::abs(v1) / 2 * (t - tz);
  }
  return s;
}

double Segment::length_m() const noexcept {
  return at(T_).s_m;
}

Trajectory::Trajectory(std::vector<Segment> segments) {
  for (const auto& s : segments) append(s);
}

void Trajectory::append(const Segment& s) {
  const double t0 = duration_s();
  const double l0 = lengths_.empty() ? 0 : lengths_.back();
  WheelSpeeds a0{};
  if (!segments_.empty()) {
    const Segment& p = segments_.back();
    const WheelSpeeds& prev = angles_.back();
    a0 = {prev.left_rad_s +
              (p.start_wheels().left_rad_s + p.end_wheels().left_rad_s) / 2 * p.duration_s(),
          prev.right_rad_s +
              (p.start_wheels().right_rad_s + p.end_wheels().right_rad_s) / 2 * p.duration_s()};
  }
  segments_.push_back(s);
  ends_.push_back(t0 + s.duration_s());
  lengths_.push_back(l0 + s.length_m());
  angles_.push_back(a0);
}

MotionState Trajectory::at(double t_s) const noexcept {
  if (segments_.empty()) return {};
  const double t = std::clamp(t_s, 0.0, duration_s());
  std::size_t i =
      static_cast<std::size_t>(std::lower_bound(ends_.begin(), ends_.end(), t) - ends_.begin());
  if (i >= segments_.size()) i = segments_.size() - 1;
  const double t0 = i == 0 ? 0 : ends_[i - 1];
  MotionState s = segments_[i].at(t - t0);
  s.t_s = t;
  s.s_m += i == 0 ? 0 : lengths_[i - 1];
  return s;
}

double Trajectory::length_m() const noexcept {
  return lengths_.empty() ? 0 : lengths_.back();
}

double Trajectory::max_wheel_jump_rad_s() const noexcept {
  double m = 0;
  for (std::size_t i = 1; i < segments_.size(); ++i) {
    const WheelSpeeds& a = segments_[i - 1].end_wheels();
    const WheelSpeeds& b = segments_[i].start_wheels();
    m = std::max(
        {m, std::abs(a.left_rad_s - b.left_rad_s), std::abs(a.right_rad_s - b.right_rad_s)});
  }
  return m;
}

double Trajectory::max_wheel_rad_s() const noexcept {
  double m = 0;
  for (const auto& s : segments_)
    m = std::max({m, std::abs(s.start_wheels().left_rad_s), std::abs(s.start_wheels().right_rad_s),
                  std::abs(s.end_wheels().left_rad_s), std::abs(s.end_wheels().right_rad_s)});
  return m;
}

WheelSpeeds Trajectory::angle_at(double t_s) const noexcept {
  if (segments_.empty()) return {};
  const double t = std::clamp(t_s, 0.0, duration_s());
  std::size_t i =
      static_cast<std::size_t>(std::lower_bound(ends_.begin(), ends_.end(), t) - ends_.begin());
  if (i >= segments_.size()) i = segments_.size() - 1;
  const double tl = t - (i == 0 ? 0 : ends_[i - 1]);
  const MotionState s = segments_[i].at(tl);
  const WheelSpeeds& w0 = segments_[i].start_wheels();
  return {angles_[i].left_rad_s + (w0.left_rad_s + s.wheels.left_rad_s) / 2 * tl,
          angles_[i].right_rad_s + (w0.right_rad_s + s.wheels.right_rad_s) / 2 * tl};
}

WheelSpeeds Trajectory::mean_wheels(double t0_s, double t1_s) const noexcept {
  if (!(t1_s > t0_s)) return at(t0_s).wheels;
  const double T = duration_s();
  // Beyond the end the trajectory holds its final wheel speeds? No: it stops at the end pose,
  // so time past the end contributes zero speed.
  const double a = std::clamp(t0_s, 0.0, T), b = std::clamp(t1_s, 0.0, T);
  const WheelSpeeds pa = angle_at(a), pb = angle_at(b);
  const double dt = t1_s - t0_s;
  return {(pb.left_rad_s - pa.left_rad_s) / dt, (pb.right_rad_s - pa.right_rad_s) / dt};
}

}  // namespace argonaut::motion
