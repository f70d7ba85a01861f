// Consumer of argonaut::motion alone: differential-drive odometry.
#include <argonaut/motion.hpp>

#include <cmath>
#include <cstdio>

int main() {
  using namespace argonaut::motion;
  const DriveGeometry g;
  const Pose p = integrate_constant(g, Pose{}, WheelSpeeds{10, 10}, 1.0);
  if (std::abs(p.x_m - 0.5) > 1e-9 || std::abs(p.y_m) > 1e-9) return 1;
  std::puts("consumer_motion: ok");
  return 0;
}
