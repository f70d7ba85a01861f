// Prints solver results with every digit (%.17g), for tests/python/test_motion.py to compare
// with the Python module's: the same code runs, so they must be equal exactly.
//   argonaut_py_solver_reference   ->  lines "name value value ..."
#include <cstdio>
#include <vector>

#include <argonaut/motion/solver.hpp>

namespace mo = argonaut::motion;

namespace {
void print_pose(const char* name, const mo::Pose& p) {
  std::printf("%s %.17g %.17g %.17g\n", name, p.x_m, p.y_m, p.theta_rad);
}
}  // namespace

int main() {
  const mo::DriveGeometry g{0.05, 0.15};
  const mo::SolverOptions opt{};
  const auto s = mo::solve_spiral(g, {0, 0, 0}, {4, 6}, {1.0, 0.4, 0.8}, opt);
  std::printf("spiral_count %zu\n", s.count);
  if (s.ok()) {
    const auto& b = s.best();
    std::printf("spiral_best %.17g %.17g %.17g\n", b.duration_s(), b.end_wheels().left_rad_s,
                b.end_wheels().right_rad_s);
    print_pose("spiral_end", b.end_pose());
  }
  const std::vector<mo::Pose> goals{{1, 0.4, 0.8}, {2, 1.2, 0.4}, {3, 1.2, 0}};
  const auto plan = mo::plan_through(g, {0, 0, 0}, {}, goals, 0.3, opt);
  std::printf("plan_ok %d\n", plan.ok() ? 1 : 0);
  std::printf("plan_duration %.17g\n", plan.trajectory.duration_s());
  std::printf("plan_segments %zu\n", plan.trajectory.segments().size());
  const auto mid = plan.trajectory.at(0.5 * plan.trajectory.duration_s());
  print_pose("plan_mid", mid.pose);
  print_pose("plan_end", plan.trajectory.at(plan.trajectory.duration_s()).pose);
  return 0;
}
