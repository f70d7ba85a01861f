// argonaut plan: a D2-smooth trajectory through goal poses (or a robot-train run) to CSV and SVG.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <argonaut/motion.hpp>

#include "command.hpp"
#include "plots.hpp"

namespace argonaut::tools {
namespace {

namespace m = argonaut::motion;

// Input limits (documented in --help): the work and memory of a plan grow with the distance to
// cover over the speed, so both are bounded here rather than by what a machine survives.
constexpr double kMaxCoordM = 1000;         // |x|, |y| of every pose and obstacle vertex
constexpr double kMaxHeadingRad = 100;      // |theta| of every pose
constexpr std::size_t kMaxCsvRows = 20000;  // the CSV (and plot) samples every 20 ms, or T / this
constexpr std::size_t kMaxGoals = 100;
constexpr double kMaxRouteM = 2000;  // start -> goal 1 -> goal 2 ... in straight lines
constexpr std::size_t kMaxObstacleVertices = 100;

std::string fmt(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}

void check_range(double x, double lo, double hi, const char* what, bool lo_open = true) {
  if (!(std::isfinite(x) && (lo_open ? x > lo : x >= lo) && x <= hi))
    throw std::invalid_argument(std::string(what) + " must be in " + (lo_open ? "(" : "[") +
                                fmt(lo) + ", " + fmt(hi) + "], got " + fmt(x));
}

// Writes `text` to `path`, or throws std::runtime_error naming the path (exit 1).
void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  if (f) f << text;
  if (f) f.close();
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
}

m::Pose parse_pose(const std::string& s) {
  m::Pose p;
  char c1 = 0, c2 = 0;
  std::istringstream in(s);
  if (!(in >> p.x_m >> c1 >> p.y_m >> c2 >> p.theta_rad) || c1 != ',' || c2 != ',' ||
      !(in >> std::ws).eof())
    throw std::invalid_argument("a pose is x,y,theta (metres, metres, radians), got '" + s + "'");
  m::validate_pose(p, "command-line");
  if (!(std::abs(p.x_m) <= kMaxCoordM && std::abs(p.y_m) <= kMaxCoordM &&
        std::abs(p.theta_rad) <= kMaxHeadingRad))
    throw std::invalid_argument("a pose must lie within +-" + fmt(kMaxCoordM) +
                                " m with a heading within +-" + fmt(kMaxHeadingRad) +
                                " rad, got '" + s + "'");
  return p;
}

// An obstacle polygon "x1,y1;x2,y2;..." (two points: a wall segment).
m::Polygon parse_polygon(const std::string& s) {
  m::Polygon poly;
  std::istringstream in(s);
  std::string item;
  while (std::getline(in, item, ';')) {
    m::Point p;
    char c = 0;
    std::istringstream pin(item);
    if (!(pin >> p.x_m >> c >> p.y_m) || c != ',' || !(pin >> std::ws).eof() ||
        !(std::abs(p.x_m) <= kMaxCoordM) || !(std::abs(p.y_m) <= kMaxCoordM))
      throw std::invalid_argument("an obstacle is x1,y1;x2,y2;... (metres, within +-" +
                                  fmt(kMaxCoordM) + "), got '" + s + "'");
    poly.vertices.push_back(p);
  }
  if (poly.vertices.size() < 2)
    throw std::invalid_argument("an obstacle needs at least 2 points (2 = a wall), got '" + s +
                                "'");
  return poly;
}

struct Opts {
  std::string start = "0,0,0";
  std::vector<std::string> goals;
  double r = 0.05, a = 0.15, wmax = 20, cruise = 0.4;
  std::vector<std::string> obstacles;
  double clearance = 0.1;
  std::size_t train = 0;
  double hinge_c = 0.2, hinge_d = 0.2;
  std::string csv, svg;  // written only when given
};

// The SVG's data: path, goals, obstacles, train and the region of (8); wheel speeds over time.
void write_plan_svg(const std::string& path, const Opts& o, const m::Trajectory& tr,
                    const std::vector<m::MotionState>& st, const std::vector<m::Pose>& goals,
                    const std::vector<m::Polygon>& obstacles,
                    const std::vector<std::vector<m::Pose>>& carts,
                    const std::vector<std::vector<m::Point>>& regions) {
  plots::PlanPlot p;
  for (const auto& s : st) {
    p.path_m.push_back({s.pose.x_m, s.pose.y_m});
    p.t_s.push_back(s.t_s);
    p.left_rad_s.push_back(s.wheels.left_rad_s);
    p.right_rad_s.push_back(s.wheels.right_rad_s);
  }
  for (const auto& g : goals) p.goals_m.push_back({g.x_m, g.y_m});
  for (const auto& poly : obstacles) {
    p.obstacles_m.emplace_back();
    for (const auto& v : poly.vertices) p.obstacles_m.back().push_back({v.x_m, v.y_m});
  }
  for (std::size_t k = 1; k < o.train; ++k) {
    p.carts_m.emplace_back();
    for (const auto& c : carts)
      if (k < c.size()) p.carts_m.back().push_back({c[k].x_m, c[k].y_m});
  }
  for (const auto& reg : regions) {
    p.regions_m.emplace_back();
    for (const auto& q : reg) p.regions_m.back().push_back({q.x_m, q.y_m});
  }
  p.region_heading_rad = goals.empty() ? 0 : goals[0].theta_rad;
  p.region_speed_m_s = o.cruise;
  p.wheel_limit_rad_s = o.wmax;
  p.duration_s = tr.duration_s();
  p.length_m = tr.length_m();
  plots::write_plan(path, p);
}

void check(const Opts& o) {
  check_range(o.r, 0, 1, "--radius (m)");
  check_range(o.a, 0, 10, "--half-track (m)");
  check_range(o.wmax, 0, 1000, "--wmax (rad/s)");
  check_range(o.cruise, 0.01, o.r * o.wmax, "--cruise (m/s; at most radius x wmax)", false);
  check_range(o.clearance, 0, 100, "--clearance (m)");
  if (o.train > m::kMaxCarts)
    throw std::invalid_argument("--train must be in [0, " + std::to_string(m::kMaxCarts) +
                                "], got " + std::to_string(o.train));
  check_range(o.hinge_c, 0, 10, "--hinge-c (m)", false);
  check_range(o.hinge_d, 0, 10, "--hinge-d (m)");
  if (o.goals.size() > kMaxGoals)
    throw std::invalid_argument("at most " + std::to_string(kMaxGoals) + " goals");
}

int run(const Opts& o) {
  check(o);
  const m::DriveGeometry g{o.r, o.a};
  g.validate();
  m::SolverOptions so;
  so.limits.max_rad_s = o.wmax;
  so.max_time_s = 60;
  const m::Pose start = parse_pose(o.start);
  std::vector<m::Pose> goals;
  for (const auto& s : o.goals) goals.push_back(parse_pose(s));
  if (goals.empty()) throw std::invalid_argument("give at least one --goal x,y,theta");
  std::vector<m::Polygon> obstacles;
  for (const auto& s : o.obstacles) obstacles.push_back(parse_polygon(s));
  // The work grows with the route's length (legs) and, around obstacles, with the square of
  // the vertex count (visibility graph): both are bounded.
  double route_m = 0;
  for (std::size_t i = 0; i < goals.size(); ++i) {
    const m::Pose& from = i == 0 ? start : goals[i - 1];
    route_m += std::hypot(goals[i].x_m - from.x_m, goals[i].y_m - from.y_m);
  }
  if (!(route_m <= kMaxRouteM))
    throw std::invalid_argument("the goals are " + fmt(route_m) +
                                " m apart in all (straight lines), over the limit of " +
                                fmt(kMaxRouteM) + " m");
  std::size_t vertices = 0;
  for (const auto& poly : obstacles) vertices += poly.vertices.size();
  if (vertices > kMaxObstacleVertices)
    throw std::invalid_argument("at most " + std::to_string(kMaxObstacleVertices) +
                                " obstacle vertices in all, got " + std::to_string(vertices));
  m::Trajectory tr;
  if (obstacles.empty()) {
    m::PathPlan plan = m::plan_through(g, start, {0, 0}, goals, o.cruise, so);
    if (!plan.ok()) {
      std::fprintf(stderr, "plan: goal %zu is unreachable: %s\n", plan.failed_leg + 1,
                   m::to_string(plan.reason));
      return kInputError;
    }
    tr = std::move(plan.trajectory);
  } else {
    // around the obstacles, goal by goal (driving on at cruise speed through intermediate goals)
    m::ObstacleOptions oo;
    oo.clearance_m = o.clearance;
    oo.cruise_m_s = o.cruise;
    oo.solver = so;
    m::Pose p = start;
    m::WheelSpeeds w{0, 0};
    const double wc = o.cruise / o.r;
    for (std::size_t i = 0; i < goals.size(); ++i) {
      const m::WheelSpeeds wf = i + 1 == goals.size() ? m::WheelSpeeds{} : m::WheelSpeeds{wc, wc};
      const m::ObstaclePlan op = m::plan_around(g, p, w, goals[i], obstacles, oo, wf);
      if (!op.ok()) {
        std::fprintf(stderr, "plan: no path to goal %zu: %s (%s)\n", i + 1, m::to_string(op.status),
                     op.reason.c_str());
        return kInputError;
      }
      for (const m::Segment& seg : op.trajectory.segments()) tr.append(seg);
      std::printf("goal %zu: route with %zu corners, clearance kept %.3f m (required %.3f m)\n",
                  i + 1, op.route.size() - 2, op.min_clearance_m, o.clearance);
      p = tr.segments().back().end_pose();
      w = wf;
    }
  }
  std::vector<std::vector<m::Pose>> carts;
  if (o.train > 0) {
    // every 50 ms, or coarser so that a long run stays within the recorded-pose bound
    const double record_s = std::max(
        0.05, 2 * tr.duration_s() * static_cast<double>(o.train) / double(m::kMaxTrainRecord));
    const m::TrainRun run =
        m::simulate_train({g, o.train, o.hinge_c, o.hinge_d}, tr, 0.005, record_s);
    carts = run.poses;
    for (std::size_t i = 1; i < o.train; ++i)
      std::printf("cart %zu: max deviation from the lead's path %.4f m, final %.6f m\n", i + 1,
                  run.max_offtrack_m[i], run.final_offtrack_m[i]);
  }
  // CSV: t, pose, wheel speeds, curvature
  std::ostringstream csv;
  csv << "t_s,x_m,y_m,theta_rad,left_rad_s,right_rad_s,v_m_s,curvature_1_m\n";
  const double T = tr.duration_s();
  const int n = static_cast<int>(std::clamp(std::ceil(T / 0.02), 2.0, double(kMaxCsvRows)));
  std::vector<m::MotionState> st;
  for (int i = 0; i <= n; ++i) {
    const m::MotionState s = tr.at(T * i / n);
    st.push_back(s);
    csv << s.t_s << ',' << s.pose.x_m << ',' << s.pose.y_m << ',' << s.pose.theta_rad << ','
        << s.wheels.left_rad_s << ',' << s.wheels.right_rad_s << ',' << s.v_m_s << ','
        << s.curvature_1_m << '\n';
  }
  // Reachability region of (8) for the first goal's heading, from the start at cruise speed.
  const auto regions =
      m::reachable_region_equal_start(g, start, o.cruise / o.r, goals[0].theta_rad, so);
  std::string wrote;
  if (!o.csv.empty()) {
    write_file(o.csv, csv.str());
    wrote += "; wrote " + o.csv;
  }
  if (!o.svg.empty()) {
    write_plan_svg(o.svg, o, tr, st, goals, obstacles, carts, regions);
    wrote += (wrote.empty() ? "; wrote " : ", ") + o.svg;
  }
  std::printf("plan: %zu segments, %.2f s, %.2f m, max wheel %.2f rad/s%s\n", tr.segments().size(),
              T, tr.length_m(), tr.max_wheel_rad_s(), wrote.c_str());
  return kOk;
}

const Registrar registrar{Command{
    "plan", 60, [](CLI::App& app, int& exit_code) {
      auto opts = std::make_shared<Opts>();
      CLI::App* sub = app.add_subcommand(
          "plan",
          "Plan a D2-smooth trajectory (Cornu spirals, continuous wheel speeds) through goal "
          "poses;\n"
          "write it to CSV and SVG (path, reachability region, wheel speeds), optionally with a\n"
          "robot train following it.\n\n"
          "Legs that one spiral pair cannot do well (S-moves, goals beside or behind) go through\n"
          "poses on the shortest forward (Dubins) route. With --obstacle polygons the path keeps\n"
          "--clearance from every obstacle (route over inflated corners, then smoothed and\n"
          "checked), or the command says why no path exists.\n\n"
          "Nothing is written unless --csv or --svg names a file. Limits: poses and obstacle\n"
          "vertices within +-1000 m, headings within +-100 rad, up to 100 goals 2000 m apart\n"
          "in all (straight lines), 100 obstacle vertices in all, --cruise 0.01 m/s to\n"
          "radius x wmax, --train up to 100 carts; a goal too far for the 60 s per-move\n"
          "window at --cruise is refused. Exit 0 planned, 1 unreachable or a file cannot be\n"
          "written, 2 usage error (bad number or pose, or over a limit).\n\n"
          "Example: argonaut plan --start 0,0,0 --goal 1,0.4,0.8 --goal 2,1.2,0.4 --goal 3,1.2,0 "
          "--train 4 --svg p.svg\n"
          "Example: argonaut plan --goal 3,0,0 --obstacle '1,-0.5;2,-0.5;2,0.5;1,0.5' "
          "--clearance 0.2");
      sub->add_option("--start", opts->start, "start pose x,y,theta (m, m, rad)");
      sub->add_option("--goal", opts->goals, "goal pose x,y,theta (repeatable)")->required();
      sub->add_option("--obstacle", opts->obstacles,
                      "obstacle polygon x1,y1;x2,y2;... (m; two points = a wall; repeatable)");
      sub->add_option("--clearance", opts->clearance,
                      "distance kept from every obstacle (m; include the robot's half-width)");
      sub->add_option("--radius", opts->r, "wheel radius r (m)");
      sub->add_option("--half-track", opts->a, "half-track a (m)");
      sub->add_option("--wmax", opts->wmax, "wheel-speed limit (rad/s)");
      sub->add_option("--cruise", opts->cruise, "speed at intermediate goals (m/s)");
      sub->add_option("--train", opts->train, "simulate a train of N carts behind the robot")
          ->check(CLI::Range(0, static_cast<int>(m::kMaxCarts)));
      sub->add_option("--hinge-c", opts->hinge_c, "hinge behind each axle (m)");
      sub->add_option("--hinge-d", opts->hinge_d, "next axle behind the hinge (m)");
      sub->add_option("--csv", opts->csv,
                      "CSV output: t, pose, wheel speeds, v, curvature every 20 ms (or T/20000)");
      sub->add_option("--svg", opts->svg, "SVG output: path, reachable region, wheel speeds");
      sub->callback([opts, &exit_code] {
        try {
          exit_code = run(*opts);
        } catch (const std::invalid_argument& e) {
          std::fprintf(stderr, "argonaut plan: %s\n", e.what());
          exit_code = kUsageError;
        } catch (const std::exception& e) {  // e.g. the SVG cannot be written
          std::fprintf(stderr, "argonaut plan: %s\n", e.what());
          exit_code = kInputError;
        }
      });
    }}};

}  // namespace
}  // namespace argonaut::tools
