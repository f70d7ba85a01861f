// Microphone array geometry, the array's mounting pose on the robot, the speed of sound, and the
// far-field delays everything else is built on.
//
// Frames (Drake-style monograms): A is the array frame (x forward, y left, z up, metres), B the
// robot base frame. Azimuths are counter-clockwise from +x, in (-pi, pi] radians.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "argonaut/audio/channel_sim.hpp"  // audio::Vec3

namespace argonaut::direction {

using Vec3 = audio::Vec3;

/// The most microphones any estimator handles (Eigen matrices are sized by it at compile time).
inline constexpr std::size_t kMaxMics = 16;

/// Speed of sound in dry air at `temperature_c` degrees Celsius: 331.3 * sqrt(1 + T / 273.15)
/// m/s (343.2 m/s at 20 °C). @throws std::invalid_argument below -100 °C or above 100 °C.
[[nodiscard]] double speed_of_sound_m_s(double temperature_c);

/// Wraps an angle to (-pi, pi].
[[nodiscard]] double wrap_pi(double angle_rad) noexcept;
/// Smallest absolute difference between two angles, in [0, pi].
[[nodiscard]] double angle_distance(double a_rad, double b_rad) noexcept;
[[nodiscard]] constexpr double deg_to_rad(double deg) noexcept {
  return deg * 0.017453292519943295;
}
[[nodiscard]] constexpr double rad_to_deg(double rad) noexcept {
  return rad * 57.29577951308232;
}

/// Pose of the array frame A in the robot base frame B: position of A's origin and the yaw of
/// x_A from x_B (counter-clockwise). Bearings need only the yaw: the source's range is unknown,
/// so the offset (parallax) is kept for callers that know the range (motion), not applied here.
struct MountPose {
  double x_m = 0;
  double y_m = 0;
  double yaw_rad = 0;
};

/// Positions of the microphones in the array frame A, in the order of the audio channels.
class ArrayGeometry {
 public:
  ArrayGeometry() = default;
  /// @throws std::invalid_argument with fewer than 2 or more than kMaxMics microphones, a
  /// non-finite coordinate, or two microphones closer than 1 mm.
  explicit ArrayGeometry(std::vector<Vec3> mics_m, MountPose mount = {});

  /// Two microphones `spacing_m` apart on the y axis (mic 0 at +y/2, left; mic 1 at -y/2), so
  /// broadside is +x. A pair cannot tell front from back: bearings come out mirrored.
  [[nodiscard]] static ArrayGeometry pair(double spacing_m);
  /// Four microphones at the corners of a square of side `side_m`, centred, counter-clockwise
  /// from the front-left corner (+x+y, -x+y, -x-y, +x-y).
  [[nodiscard]] static ArrayGeometry square(double side_m);
  /// `count` microphones on a circle of `radius_m`, mic 0 on +x, counter-clockwise.
  [[nodiscard]] static ArrayGeometry circle(std::size_t count, double radius_m);
  /// Parses `{"mics": [[x, y, z], ...], "mount": {"x_m": .., "y_m": .., "yaw_deg": ..}}`
  /// (metres, array frame; `mount` and each of its keys optional; other keys ignored).
  /// @throws std::invalid_argument naming the problem (not JSON, no "mics", a bad entry).
  [[nodiscard]] static ArrayGeometry from_json(std::string_view json_text);
  /// Reads from_json() from a file. @throws std::invalid_argument naming the file and reason.
  [[nodiscard]] static ArrayGeometry from_json_file(const std::filesystem::path& path);
  /// The JSON form that from_json() reads.
  [[nodiscard]] std::string to_json() const;

  [[nodiscard]] std::size_t size() const noexcept { return mics_.size(); }
  [[nodiscard]] std::span<const Vec3> mics() const noexcept { return mics_; }
  [[nodiscard]] const Vec3& mic(std::size_t i) const { return mics_.at(i); }
  [[nodiscard]] const MountPose& mount() const noexcept { return mount_; }
  void set_mount(const MountPose& mount) noexcept { mount_ = mount; }
  /// Centroid of the microphones.
  [[nodiscard]] Vec3 centre() const noexcept;
  /// Largest distance between two microphones.
  [[nodiscard]] double aperture_m() const noexcept;

  /// True when every microphone lies on one line in the horizontal plane (a pair, a line
  /// array): azimuth then has a mirror ambiguity about that line.
  [[nodiscard]] bool is_linear() const noexcept { return linear_; }
  /// Direction (radians, array frame) of the line for a linear array (0 otherwise).
  [[nodiscard]] double axis_rad() const noexcept { return axis_rad_; }
  /// The mirror image of an azimuth about the array axis (itself for a non-linear array).
  [[nodiscard]] double mirror(double azimuth_rad) const noexcept;
  /// For a linear array, the side of the axis that bearings are reported on: the half-plane
  /// that contains +x_A (or +y_A when the axis is the x axis). True if azimuth is on it.
  [[nodiscard]] bool on_reported_side(double azimuth_rad) const noexcept;

  /// Far-field time difference of arrival t_i - t_j (seconds) for a plane wave from azimuth
  /// `azimuth_rad` and elevation `elevation_rad` (array frame), at sound speed `c_m_s`:
  /// -(p_i - p_j) . u / c, u the unit vector towards the source.
  [[nodiscard]] double tdoa_s(std::size_t i, std::size_t j, double azimuth_rad, double c_m_s,
                              double elevation_rad = 0) const noexcept;

 private:
  std::vector<Vec3> mics_;
  MountPose mount_{};
  bool linear_ = false;
  double axis_rad_ = 0;
};

/// Azimuth in the robot frame B from one in the array frame A: wrap(azimuth_A + mount.yaw).
[[nodiscard]] double array_to_robot(double azimuth_array_rad, const MountPose& mount) noexcept;
/// The inverse of array_to_robot().
[[nodiscard]] double robot_to_array(double azimuth_robot_rad, const MountPose& mount) noexcept;

}  // namespace argonaut::direction
