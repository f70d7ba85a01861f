// Trajectory primitives: lines, circular arcs and the generalized Cornu spiral (4), all as
// one Segment type on which both wheel speeds change linearly in time over [0, T]
// (constant speeds give a line or an arc). Trajectory chains segments end to end.
#pragma once

#include <complex>
#include <cstddef>
#include <vector>

#include "argonaut/motion/types.hpp"

namespace argonaut::motion {

/// Everything about the motion at one instant.
struct MotionState {
  double t_s = 0;
  Pose pose;
  WheelSpeeds wheels;
  double v_m_s = 0;
  double omega_rad_s = 0;
  double curvature_1_m = 0;  ///< omega / v; 0 when v == 0
  double s_m = 0;            ///< path length travelled since the start of the segment/trajectory
};

namespace detail {
/// Generalized Fresnel moments (ERRATA "Numerical note"):
///   m0 = int_0^u exp(i (A tau^2/2 + B tau)) dtau,  m1 = int_0^u tau exp(i (...)) dtau.
/// Stable for every A including A = 0 (no division by A or F-): [0, u] is cut into pieces on
/// which the phase varies by at most 2 rad, and on each piece the integrand's exponential is
/// summed as its Taylor series around the piece centre (the series coefficients follow from
/// y' = i (p + 2 q x) y). RT-safe, noexcept.
struct Moments {
  std::complex<double> m0, m1;
};
/// Returns NaN moments (a refusal, not a wrong value) when the phase rate max(|B|, |B + A u|)
/// times u exceeds kMaxSegmentPhaseRad (every Segment stays within it), or when A, B or u is
/// not finite: the cost is one piece per ~4 rad of phase, so it stays bounded (<= ~2500).
[[nodiscard]] Moments fresnel_moments(double A, double B, double u = 1.0) noexcept;
}  // namespace detail

/// Largest heading phase a Segment may sweep: max |omega(t)| T <= 1e4 rad (~1600 turns). The
/// moments cost one Taylor piece per ~4 rad of phase, and cos/sin of the phase lose
/// ~phase * 1e-16 rad; beyond this a single segment is refused instead of evaluated slowly
/// (the old cap of 1e7 pieces gave wrong poses beyond ~4e7 rad, after seconds of work).
inline constexpr double kMaxSegmentPhaseRad = 1e4;

/// One motion with wheel speeds linear in time: w_i(t) = w_i0 + (w_i1 - w_i0) t / T.
/// Per ERRATA, with S_k = w1k + w2k and D_k = w2k - w1k: F+ = S1 - S0, F- = D1 - D0,
/// theta(t) = theta0 + (r D0 / 2a) t + (r F- / 4aT) t^2 (third row of (4)), and the position is
///   z(t) = z0 + T e^{i theta0} [v0 m0 + (v1 - v0) m1], A = r F- T/(2a), B = r D0 T/(2a)
/// (the first two rows of (4), evaluated through generalized Fresnel moments: accurate for every
/// F-, including F- -> 0 where the Fresnel-integral closed form (4), (7) breaks down).
class Segment {
 public:
  Segment() = default;
  /// @throws std::invalid_argument for a bad geometry, non-finite pose or speeds, T <= 0 or
  /// not finite, or a heading phase max |omega| T over kMaxSegmentPhaseRad.
  Segment(const DriveGeometry& geometry, const Pose& start, const WheelSpeeds& w_start,
          const WheelSpeeds& w_end, double duration_s);
  /// max |omega(t)| T (rad) of the motion these arguments describe (omega is linear in t, so
  /// the larger end value); what the constructor checks against kMaxSegmentPhaseRad.
  [[nodiscard]] static double phase_bound_rad(const DriveGeometry& geometry,
                                              const WheelSpeeds& w_start, const WheelSpeeds& w_end,
                                              double duration_s) noexcept;
  /// For solvers that have already evaluated the end point with the same moments (4) the
  /// constructor would use: no validation, no second evaluation. RT-safe.
  struct KnownEnd {};
  Segment(KnownEnd, const DriveGeometry& geometry, const Pose& start, const WheelSpeeds& w_start,
          const WheelSpeeds& w_end, double duration_s, const Pose& end) noexcept
      : g_(geometry), start_(start), w0_(w_start), w1_(w_end), T_(duration_s), end_(end) {}
  /// Straight line of length_m (negative: reverse) at constant speed v_m_s (sign ignored).
  static Segment line(const DriveGeometry& g, const Pose& start, double length_m, double v_m_s);
  /// Circular arc of signed radius (left turn > 0) through angle_rad at speed |v_m_s|.
  static Segment arc(const DriveGeometry& g, const Pose& start, double radius_m, double angle_rad,
                     double v_m_s);

  /// State at time t in [0, T] (clamped). RT-safe.
  [[nodiscard]] MotionState at(double t_s) const noexcept;
  [[nodiscard]] Pose end_pose() const noexcept { return end_; }
  [[nodiscard]] const Pose& start_pose() const noexcept { return start_; }
  [[nodiscard]] double duration_s() const noexcept { return T_; }
  [[nodiscard]] const WheelSpeeds& start_wheels() const noexcept { return w0_; }
  [[nodiscard]] const WheelSpeeds& end_wheels() const noexcept { return w1_; }
  [[nodiscard]] const DriveGeometry& geometry() const noexcept { return g_; }
  [[nodiscard]] double length_m() const noexcept;  ///< int |v| dt
  /// F+ and F- as ERRATA defines them (final minus initial).
  [[nodiscard]] double f_plus() const noexcept;
  [[nodiscard]] double f_minus() const noexcept;

 private:
  Pose pose_at(double t_s) const noexcept;
  DriveGeometry g_{};
  Pose start_{};
  WheelSpeeds w0_{}, w1_{};
  double T_ = 1;
  Pose end_{};
};

/// Segments joined end to end (each starts where the previous one ends).
class Trajectory {
 public:
  Trajectory() = default;
  explicit Trajectory(std::vector<Segment> segments);
  void append(const Segment& s);
  [[nodiscard]] MotionState at(double t_s) const noexcept;  ///< clamped to [0, duration]
  [[nodiscard]] double duration_s() const noexcept { return ends_.empty() ? 0 : ends_.back(); }
  [[nodiscard]] double length_m() const noexcept;
  [[nodiscard]] const std::vector<Segment>& segments() const noexcept { return segments_; }
  [[nodiscard]] bool empty() const noexcept { return segments_.empty(); }
  /// Largest jump of a wheel speed between consecutive segments (0 for a D2-smooth chain).
  [[nodiscard]] double max_wheel_jump_rad_s() const noexcept;
  /// Largest |w_i| anywhere (wheel speeds are linear on each segment, so ends suffice).
  [[nodiscard]] double max_wheel_rad_s() const noexcept;
  /// Mean wheel speeds over [t0, t1] (exact for piecewise-linear speeds): a feed-forward.
  [[nodiscard]] WheelSpeeds mean_wheels(double t0_s, double t1_s) const noexcept;

 private:
  std::vector<Segment> segments_;
  std::vector<double> ends_;         // cumulative end times
  std::vector<double> lengths_;      // cumulative lengths
  std::vector<WheelSpeeds> angles_;  // cumulative wheel angles at segment starts
  [[nodiscard]] WheelSpeeds angle_at(double t_s) const noexcept;
};

}  // namespace argonaut::motion
