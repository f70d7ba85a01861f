// Synthesis (paper section 2, (5)-(8)): spirals from a start pose with wheel speeds to a target
// pose within wheel-speed limits and a time window, two-spiral moves that also fix the final
// wheel speeds (speed and curvature), reachability regions and composite D2-smooth paths.
#pragma once

#include <array>
#include <complex>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "argonaut/motion/spiral.hpp"

namespace argonaut::motion {

/// Why a target cannot be reached (Reason::ok when at least one solution was found).
enum class Reason {
  ok,
  start_over_limit,       ///< the start (or final) wheel speeds already exceed the limit
  turn_too_fast,          ///< the heading change needs |w2 - w1| > 2 w_max inside the time window
  no_solution_in_window,  ///< the end-point equations have no root in the feasible time window
  wheel_limit,            ///< roots exist, but every one needs a wheel speed over the limit
  degenerate,             ///< target off the only reachable line (e.g. lateral offset, no turn)
};
[[nodiscard]] const char* to_string(Reason r) noexcept;

struct SolverOptions {
  WheelLimits limits{};
  double min_time_s = 0.02;  ///< time window [min, max] for the whole move
  double max_time_s = 20.0;
  int extra_turns = 1;  ///< also try heading changes of +-2 pi k, k <= extra_turns
  /// @throws std::invalid_argument for a bad limit, an empty or non-finite window, or
  /// negative extra_turns.
  void validate() const;
};

/// Every solution found (up to kMax), best (shortest time) first, or the reason there is none.
template <typename T>
struct Solutions {
  static constexpr std::size_t kMax = 24;
  std::array<T, kMax> items{};
  std::size_t count = 0;
  Reason reason = Reason::no_solution_in_window;
  [[nodiscard]] bool ok() const noexcept { return count > 0; }
  [[nodiscard]] const T& best() const noexcept { return items[0]; }
  [[nodiscard]] std::span<const T> all() const noexcept { return {items.data(), count}; }
};

struct TwoSpiral {
  Segment first, second;
  [[nodiscard]] double duration_s() const noexcept {
    return first.duration_s() + second.duration_s();
  }
};

/// (8): equal start speeds w1 = w2 = w_start. The end point is affine in (T, T w11), so the
/// target is a 2x2 linear system per heading branch (delta theta + 2 pi k).
/// @throws std::invalid_argument for bad geometry, options or non-finite poses/speeds.
[[nodiscard]] Solutions<Segment> solve_equal_start(const DriveGeometry& g, const Pose& start,
                                                   double w_start_rad_s, const Pose& target,
                                                   const SolverOptions& opt);

/// (5)-(7): general start speeds. Unknowns T and w11; w21 follows from (6). The feasible time
/// window follows analytically from |w21 - w11| <= 2 w_max (T >= T_min); inside it the lateral
/// condition g(T) = 0 is bracketed and solved (safeguarded Newton on closed-form moments), w11
/// then follows linearly. With equal start speeds (D0 = 0) g is affine in T and solved exactly;
/// where it vanishes for every T (straight-line targets, turning from rest onto the target's
/// arc) the fastest T within the limits is returned first and the slowest last.
[[nodiscard]] Solutions<Segment> solve_spiral(const DriveGeometry& g, const Pose& start,
                                              const WheelSpeeds& w_start, const Pose& target,
                                              const SolverOptions& opt);

namespace detail {
/// The moments of fresnel_moments(A, B) (u = 1) at a cost that does not grow with the phase:
/// where |A| >= max(1/2, |B| / 8) (closed_form_moments), m0 in closed form through the Fresnel
/// integral (completed square; the Fresnel auxiliary function by Chebyshev pieces on [0, 6),
/// fitted to the Taylor moments, and its asymptotic series beyond) and m1 from
/// A m1 + B m0 = -i (e^{i (A/2 + B)} - 1); elsewhere the Taylor moments. Agrees with
/// fresnel_moments to ~1e-13 (MotionSolverSpiral.FastMomentsMatchTaylor). noexcept; no allocation;
/// the table is compiled in (fresnel_table.inc), so no call builds anything (RT-safe).
[[nodiscard]] Moments fresnel_moments_fast(double A, double B) noexcept;
[[nodiscard]] bool closed_form_moments(double A, double B) noexcept;
/// h(x) = e^{-i pi x^2 / 2} ((1 + i) / 2 - F(x)), F the Fresnel integral, x >= 0: Chebyshev
/// pieces of degree kFresnelChebDegree on [0, kFresnelChebPieces x kFresnelChebWidth), the
/// asymptotic series beyond. The table's coefficients, piece after piece (for its test).
inline constexpr int kFresnelChebPieces = 16, kFresnelChebDegree = 12;
inline constexpr double kFresnelChebWidth = 0.375;
[[nodiscard]] std::complex<double> fresnel_aux(double x) noexcept;
[[nodiscard]] std::span<const std::complex<double>> fresnel_cheb_table() noexcept;
}  // namespace detail

/// Work counters of one solve_spiral call (machine-independent cost, for tests and benches).
struct SolveStats {
  std::size_t evaluations = 0;    ///< evaluations of the lateral condition g(T)
  std::size_t moment_pieces = 0;  ///< approximate Taylor pieces those evaluations cost (~phase / 4)
  std::size_t scan_evaluations = 0;  ///< of those, on the bracketing grid (with its halvings)
  std::size_t roots = 0;             ///< roots refined (before the wheel-limit check)
};
/// Same, also reporting the work done (stats is reset first).
[[nodiscard]] Solutions<Segment> solve_spiral(const DriveGeometry& g, const Pose& start,
                                              const WheelSpeeds& w_start, const Pose& target,
                                              const SolverOptions& opt, SolveStats& stats);

/// Two spirals start -> (intermediate wheel speeds) -> target with the final wheel speeds fixed
/// (final speed and curvature). T1 = ratio T, T2 = (1 - ratio) T for each ratio given.
[[nodiscard]] Solutions<TwoSpiral> solve_two_spiral(const DriveGeometry& g, const Pose& start,
                                                    const WheelSpeeds& w_start, const Pose& target,
                                                    const WheelSpeeds& w_final,
                                                    const SolverOptions& opt,
                                                    std::span<const double> ratios = {});

/// Two spirals with the total duration fixed: the split T1 / T is the unknown (roots in
/// [0.02, 0.98]); well conditioned also where the pose pair is symmetric, where the fixed-split
/// form above degenerates (every T fits). Used by the composite planner.
[[nodiscard]] Solutions<TwoSpiral> solve_two_spiral_in_time(
    const DriveGeometry& g, const Pose& start, const WheelSpeeds& w_start, const Pose& target,
    const WheelSpeeds& w_final, double duration_s, const SolverOptions& opt);

struct Point {
  double x_m = 0, y_m = 0;
};

/// Reachability region of (8) for final heading theta1 (one convex polygon per heading branch;
/// its edges are straight lines, the images of the wheel-limit and time-window constraints).
[[nodiscard]] std::vector<std::vector<Point>> reachable_region_equal_start(
    const DriveGeometry& g, const Pose& start, double w_start_rad_s, double theta1_rad,
    const SolverOptions& opt);

/// Most samples reachable_region takes (its output has two points per sample).
inline constexpr std::size_t kMaxRegionSamples = 100'000;
/// Reachability region for general start speeds (heading branch k = 0): the outline traced by
/// the extreme admissible w11 over the feasible time window and by the window's ends.
/// @throws std::invalid_argument for bad inputs or samples > kMaxRegionSamples.
[[nodiscard]] std::vector<Point> reachable_region(const DriveGeometry& g, const Pose& start,
                                                  const WheelSpeeds& w_start, double theta1_rad,
                                                  const SolverOptions& opt,
                                                  std::size_t samples = 200);

/// A composite D2-smooth path through poses, wheel speeds continuous everywhere. Each leg is
/// first tried as one two-spiral move; when that fails, or is much longer than the shortest
/// forward route (a Dubins path with the turn radius below), the leg is re-planned through
/// intermediate poses on that Dubins path (arc ends, arcs cut into <= 90 degree pieces, long
/// straights cut so that each piece fits the time window), driving straight at cruise speed at
/// each of them. So S-moves, goals beside or behind the start and long legs are reachable.
/// At every given intermediate pose the robot drives straight at cruise_m_s; it ends with w_final.
struct PathPlan {
  Trajectory trajectory;
  Reason reason = Reason::ok;
  std::size_t failed_leg = 0;        ///< index of the leg that failed when reason != ok
  std::vector<double> waypoint_t_s;  ///< time at which each given pose is passed
  [[nodiscard]] bool ok() const noexcept { return reason == Reason::ok; }
};

/// Shortest forward path of bounded curvature 1/R between two poses among the CSC words
/// (LSL, RSR, LSR, RSL): arc, straight, arc. Angles are >= 0 in the arc's own turn direction.
struct DubinsPath {
  bool left1 = true, left2 = true;
  double arc1_rad = 0, straight_m = 0, arc2_rad = 0, radius_m = 0;
  [[nodiscard]] double length_m() const noexcept {
    return radius_m * (arc1_rad + arc2_rad) + straight_m;
  }
};
[[nodiscard]] DubinsPath dubins_csc(const Pose& from, const Pose& to, double radius_m);
/// Most pieces dubins_waypoints cuts a path into (the composite planner plans one leg each).
inline constexpr std::size_t kMaxDubinsPieces = 2000;
/// Poses along a Dubins path (exclusive of `from`, inclusive of `to`): arc ends, arcs cut into
/// pieces of at most max_arc_rad, straights into pieces of at most max_straight_m.
/// @throws std::invalid_argument for non-finite poses or path, piece sizes <= 0, or more than
/// kMaxDubinsPieces pieces (so plan_through refuses a goal too far for its window and speed).
[[nodiscard]] std::vector<Pose> dubins_waypoints(const Pose& from, const Pose& to,
                                                 const DubinsPath& d, double max_arc_rad,
                                                 double max_straight_m);
/// Turn radius the composite planner uses for its Dubins fallback at cruise speed v:
/// max(2a, 3 a v / (r w_max - v)) (a spiral pair peaks at about twice the mean curvature).
[[nodiscard]] double default_turn_radius_m(const DriveGeometry& g, double v_m_s,
                                           const WheelLimits& lim) noexcept;

/// @throws std::invalid_argument for bad geometry/options, non-finite poses, cruise <= 0, or a
/// leg whose Dubins fallback needs more than kMaxDubinsPieces pieces.
[[nodiscard]] PathPlan plan_through(const DriveGeometry& g, const Pose& start,
                                    const WheelSpeeds& w_start, std::span<const Pose> poses,
                                    double cruise_m_s, const SolverOptions& opt,
                                    const WheelSpeeds& w_final = {});

/// Same, with the wheel speeds at every pose given (the "reference points" of section 3).
struct Waypoint {
  Pose pose;
  WheelSpeeds wheels;
};
[[nodiscard]] PathPlan plan_through_states(const DriveGeometry& g, const Pose& start,
                                           const WheelSpeeds& w_start,
                                           std::span<const Waypoint> points,
                                           const SolverOptions& opt);

}  // namespace argonaut::motion
