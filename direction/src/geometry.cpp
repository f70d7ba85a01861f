#include "argonaut/direction/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace argonaut::direction {

namespace {
double dist(const Vec3& a, const Vec3& b) noexcept {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) +
                   (a.z - b.z) * (a.z - b.z));
}
std::string str(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}
}  // namespace

double speed_of_sound_m_s(double temperature_c) {
  if (!(temperature_c >= -100.0 && temperature_c <= 100.0))
    throw std::invalid_argument("air temperature " + str(temperature_c) +
                                " degC is outside [-100, 100]");
  return 331.3 * std::sqrt(1.0 + temperature_c / 273.15);
}

double wrap_pi(double a) noexcept {
  if (!std::isfinite(a)) return a;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a, kTwoPi);
  if (a <= -std::numbers::pi) a += kTwoPi;
  if (a > std::numbers::pi) a -= kTwoPi;
  return a;
}

double angle_distance(double a, double b) noexcept {
  return std::abs(wrap_pi(a - b));
}

double array_to_robot(double azimuth_array_rad, const MountPose& mount) noexcept {
  return wrap_pi(azimuth_array_rad + mount.yaw_rad);
}
double robot_to_array(double azimuth_robot_rad, const MountPose& mount) noexcept {
  return wrap_pi(azimuth_robot_rad - mount.yaw_rad);
}

ArrayGeometry::ArrayGeometry(std::vector<Vec3> mics_m, MountPose mount)
    : mics_(std::move(mics_m)), mount_(mount) {
  if (mics_.size() < 2 || mics_.size() > kMaxMics)
    throw std::invalid_argument("an array needs 2 to " + std::to_string(kMaxMics) +
                                " microphones, got " + std::to_string(mics_.size()));
  for (std::size_t i = 0; i < mics_.size(); ++i) {
    const Vec3& p = mics_[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw std::invalid_argument("microphone " + std::to_string(i) +
                                  " has a non-finite coordinate");
    for (std::size_t j = 0; j < i; ++j)
      if (dist(p, mics_[j]) < 1e-3)
        throw std::invalid_argument("microphones " + std::to_string(j) + " and " +
                                    std::to_string(i) + " are closer than 1 mm");
  }
  if (!std::isfinite(mount_.x_m) || !std::isfinite(mount_.y_m) || !std::isfinite(mount_.yaw_rad))
    throw std::invalid_argument("the mounting pose has a non-finite value");
  mount_.yaw_rad = wrap_pi(mount_.yaw_rad);
  // Linear in the horizontal plane: every mic within 1 mm of the line through the two mics
  // farthest apart (horizontally).
  std::size_t a = 0, b = 1;
  double best = -1;
  for (std::size_t i = 0; i < mics_.size(); ++i)
    for (std::size_t j = i + 1; j < mics_.size(); ++j) {
      const double d = std::hypot(mics_[i].x - mics_[j].x, mics_[i].y - mics_[j].y);
      if (d > best) best = d, a = i, b = j;
    }
  if (best < 1e-3) throw std::invalid_argument("the microphones have no horizontal extent");
  const double ux = (mics_[b].x - mics_[a].x) / best, uy = (mics_[b].y - mics_[a].y) / best;
  linear_ = true;
  for (const Vec3& p : mics_) {
    const double off = std::abs(-(p.x - mics_[a].x) * uy + (p.y - mics_[a].y) * ux);
    if (off > 1e-3) linear_ = false;
  }
  axis_rad_ = linear_ ? std::atan2(uy, ux) : 0.0;
}

ArrayGeometry ArrayGeometry::pair(double spacing_m) {
  if (!(spacing_m > 0)) throw std::invalid_argument("pair spacing must be > 0 m");
  return ArrayGeometry({{0, spacing_m / 2, 0}, {0, -spacing_m / 2, 0}});
}

ArrayGeometry ArrayGeometry::square(double side_m) {
  if (!(side_m > 0)) throw std::invalid_argument("square side must be > 0 m");
  const double h = side_m / 2;
  return ArrayGeometry({{h, h, 0}, {-h, h, 0}, {-h, -h, 0}, {h, -h, 0}});
}

ArrayGeometry ArrayGeometry::circle(std::size_t count, double radius_m) {
  if (!(radius_m > 0)) throw std::invalid_argument("circle radius must be > 0 m");
  if (count < 2) throw std::invalid_argument("a circle array needs at least 2 microphones");
  std::vector<Vec3> m;
  for (std::size_t i = 0; i < count; ++i) {
    const double a = 2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(count);
    m.push_back({radius_m * std::cos(a), radius_m * std::sin(a), 0});
  }
  return ArrayGeometry(std::move(m));
}

ArrayGeometry ArrayGeometry::from_json(std::string_view text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("array file is not JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("mics") || !j["mics"].is_array())
    throw std::invalid_argument("array file needs a \"mics\" list of [x, y, z] in metres");
  std::vector<Vec3> mics;
  for (std::size_t i = 0; i < j["mics"].size(); ++i) {
    const auto& m = j["mics"][i];
    if (!m.is_array() || m.size() < 2 || m.size() > 3)
      throw std::invalid_argument("mics[" + std::to_string(i) + "] is not [x, y, z]");
    for (const auto& v : m)
      if (!v.is_number())
        throw std::invalid_argument("mics[" + std::to_string(i) + "] has a non-number");
    mics.push_back({m[0].get<double>(), m[1].get<double>(), m.size() > 2 ? m[2].get<double>() : 0});
  }
  MountPose mount;
  if (j.contains("mount")) {
    const auto& mo = j["mount"];
    if (!mo.is_object()) throw std::invalid_argument("\"mount\" must be an object");
    auto num = [&](const char* key, double& out, double scale) {
      if (!mo.contains(key)) return;
      if (!mo[key].is_number())
        throw std::invalid_argument(std::string("mount.") + key + " must be a number");
      out = mo[key].get<double>() * scale;
    };
    num("x_m", mount.x_m, 1.0);
    num("y_m", mount.y_m, 1.0);
    num("yaw_deg", mount.yaw_rad, deg_to_rad(1.0));
  }
  return ArrayGeometry(std::move(mics), mount);
}

ArrayGeometry ArrayGeometry::from_json_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path.string() + ": cannot open the array file");
  std::ostringstream s;
  s << in.rdbuf();
  try {
    return from_json(s.str());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path.string() + ": " + e.what());
  }
}

std::string ArrayGeometry::to_json() const {
  std::ostringstream out;
  out.precision(9);
  out << "{\"mics\": [";
  for (std::size_t i = 0; i < mics_.size(); ++i)
    out << (i ? ", " : "") << '[' << mics_[i].x << ", " << mics_[i].y << ", " << mics_[i].z << ']';
  out << "], \"mount\": {\"x_m\": " << mount_.x_m << ", \"y_m\": " << mount_.y_m
      << ", \"yaw_deg\": " << rad_to_deg(mount_.yaw_rad) << "}}";
  return out.str();
}

Vec3 ArrayGeometry::centre() const noexcept {
  Vec3 c;
  for (const Vec3& p : mics_) c.x += p.x, c.y += p.y, c.z += p.z;
  const double n = static_cast<double>(std::max<std::size_t>(mics_.size(), 1));
  return {c.x / n, c.y / n, c.z / n};
}

double ArrayGeometry::aperture_m() const noexcept {
  double best = 0;
  for (std::size_t i = 0; i < mics_.size(); ++i)
    for (std::size_t j = i + 1; j < mics_.size(); ++j)
      best = std::max(best, dist(mics_[i], mics_[j]));
  return best;
}

double ArrayGeometry::mirror(double az) const noexcept {
  return linear_ ? wrap_pi(2.0 * axis_rad_ - az) : wrap_pi(az);
}

bool ArrayGeometry::on_reported_side(double az) const noexcept {
  if (!linear_) return true;
  // Normal to the axis, oriented towards +x (or +y when the axis is along x).
  double nx = -std::sin(axis_rad_), ny = std::cos(axis_rad_);
  if (std::abs(nx) > 1e-9) {
    if (nx < 0) nx = -nx, ny = -ny;
  } else if (ny < 0) {
    ny = -ny;
  }
  return nx * std::cos(az) + ny * std::sin(az) >= -1e-12;
}

double ArrayGeometry::tdoa_s(std::size_t i, std::size_t j, double az, double c,
                             double el) const noexcept {
  const Vec3& a = mics_[i];
  const Vec3& b = mics_[j];
  const double ux = std::cos(el) * std::cos(az), uy = std::cos(el) * std::sin(az),
               uz = std::sin(el);
  return -((a.x - b.x) * ux + (a.y - b.y) * uy + (a.z - b.z) * uz) / c;
}

}  // namespace argonaut::direction
