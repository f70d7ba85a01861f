// argonaut.motion: poses, wheel speeds, segments (lines, arcs, Cornu spirals), the solvers,
// plan_through, the tracking controller, the closed-loop and train simulators
// (motion/include/argonaut/motion/*.hpp). Sampled results are numpy arrays.
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include <argonaut/motion/controller.hpp>
#include <argonaut/motion/solver.hpp>
#include <argonaut/motion/spiral.hpp>
#include <argonaut/motion/train.hpp>
#include <argonaut/motion/types.hpp>

#include "common.hpp"

namespace argonaut::python {

namespace mo = argonaut::motion;

namespace {

/// Rows (t, x, y, theta, left, right, v, omega, s) of `states`.
py::array_t<double> state_rows(const std::vector<mo::MotionState>& states) {
  py::array_t<double> out({static_cast<py::ssize_t>(states.size()), py::ssize_t{9}});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < states.size(); ++i) {
    const auto& s = states[i];
    const auto k = static_cast<py::ssize_t>(i);
    const double row[9] = {s.t_s, s.pose.x_m, s.pose.y_m, s.pose.theta_rad, s.wheels.left_rad_s,
                           s.wheels.right_rad_s, s.v_m_s, s.omega_rad_s, s.s_m};
    for (py::ssize_t j = 0; j < 9; ++j) w(k, j) = row[j];
  }
  return out;
}

template <typename Path>
py::array_t<double> sample_path(const Path& p, double duration_s, std::size_t n) {
  if (n < 2) throw py::value_error("samples: at least 2");
  if (n > 10'000'000) throw py::value_error("samples: at most 10 000 000");
  std::vector<mo::MotionState> states(n);
  {
    py::gil_scoped_release nogil;
    for (std::size_t i = 0; i < n; ++i)
      states[i] = p.at(duration_s * static_cast<double>(i) / static_cast<double>(n - 1));
  }
  return state_rows(states);
}

struct PySolutions {
  std::vector<mo::Segment> segments;
  std::string reason;
};
struct PyTwoSolutions {
  std::vector<std::pair<mo::Segment, mo::Segment>> pairs;
  std::string reason;
};

PySolutions to_py(const mo::Solutions<mo::Segment>& s) {
  return {{s.all().begin(), s.all().end()}, mo::to_string(s.reason)};
}

mo::SolverOptions solver_options(double max_wheel_rad_s, double min_time_s, double max_time_s,
                                 int extra_turns) {
  mo::SolverOptions o;
  o.limits.max_rad_s = max_wheel_rad_s;
  o.min_time_s = min_time_s;
  o.max_time_s = max_time_s;
  o.extra_turns = extra_turns;
  o.validate();
  return o;
}

}  // namespace

void bind_motion(py::module_& m) {
  py::class_<mo::Pose>(m, "Pose", "Axle midpoint and heading: metres, radians (CCW from +x).")
      .def(py::init([](double x_m, double y_m, double theta_rad) {
             return mo::Pose{x_m, y_m, theta_rad};
           }),
           py::arg("x_m") = 0.0, py::arg("y_m") = 0.0, py::arg("theta_rad") = 0.0)
      .def(py::init([](const py::tuple& t) {
             if (t.size() != 3) throw py::value_error("Pose: (x_m, y_m, theta_rad)");
             return mo::Pose{t[0].cast<double>(), t[1].cast<double>(), t[2].cast<double>()};
           }),
           py::arg("xyt"))
      .def_readwrite("x_m", &mo::Pose::x_m)
      .def_readwrite("y_m", &mo::Pose::y_m)
      .def_readwrite("theta_rad", &mo::Pose::theta_rad)
      .def("__iter__", [](const mo::Pose& p) {
        return py::iter(py::make_tuple(p.x_m, p.y_m, p.theta_rad));
      })
      .def("__repr__", [](const mo::Pose& p) {
        return "Pose(" + std::to_string(p.x_m) + ", " + std::to_string(p.y_m) + ", " +
               std::to_string(p.theta_rad) + ")";
      });
  py::implicitly_convertible<py::tuple, mo::Pose>();

  py::class_<mo::WheelSpeeds>(m, "WheelSpeeds", "Wheel angular speeds, rad/s (left, right).")
      .def(py::init([](double left_rad_s, double right_rad_s) {
             return mo::WheelSpeeds{left_rad_s, right_rad_s};
           }),
           py::arg("left_rad_s") = 0.0, py::arg("right_rad_s") = 0.0)
      .def(py::init([](const py::tuple& t) {
             if (t.size() != 2) throw py::value_error("WheelSpeeds: (left_rad_s, right_rad_s)");
             return mo::WheelSpeeds{t[0].cast<double>(), t[1].cast<double>()};
           }),
           py::arg("lr"))
      .def_readwrite("left_rad_s", &mo::WheelSpeeds::left_rad_s)
      .def_readwrite("right_rad_s", &mo::WheelSpeeds::right_rad_s)
      .def("__iter__", [](const mo::WheelSpeeds& w) {
        return py::iter(py::make_tuple(w.left_rad_s, w.right_rad_s));
      })
      .def("__repr__", [](const mo::WheelSpeeds& w) {
        return "WheelSpeeds(" + std::to_string(w.left_rad_s) + ", " +
               std::to_string(w.right_rad_s) + ")";
      });
  py::implicitly_convertible<py::tuple, mo::WheelSpeeds>();

  py::class_<mo::DriveGeometry>(m, "DriveGeometry", "Wheel radius r and half-track a (metres).")
      .def(py::init([](double wheel_radius_m, double half_track_m) {
             mo::DriveGeometry g{wheel_radius_m, half_track_m};
             g.validate();
             return g;
           }),
           py::arg("wheel_radius_m") = 0.05, py::arg("half_track_m") = 0.15)
      .def_readonly("wheel_radius_m", &mo::DriveGeometry::wheel_radius_m)
      .def_readonly("half_track_m", &mo::DriveGeometry::half_track_m);

  py::class_<mo::MotionState>(m, "MotionState", "The motion at one instant.")
      .def_readonly("t_s", &mo::MotionState::t_s)
      .def_readonly("pose", &mo::MotionState::pose)
      .def_readonly("wheels", &mo::MotionState::wheels)
      .def_readonly("v_m_s", &mo::MotionState::v_m_s)
      .def_readonly("omega_rad_s", &mo::MotionState::omega_rad_s)
      .def_readonly("curvature_1_m", &mo::MotionState::curvature_1_m)
      .def_readonly("s_m", &mo::MotionState::s_m);

  m.def("forward_kinematics",
        [](const mo::DriveGeometry& g, const mo::WheelSpeeds& w) {
          const auto b = mo::forward_kinematics(g, w);
          return py::make_tuple(b.v_m_s, b.omega_rad_s);
        },
        py::arg("geometry"), py::arg("wheels"), "(v_m_s, omega_rad_s) of wheel speeds.");
  m.def("inverse_kinematics",
        [](const mo::DriveGeometry& g, double v_m_s, double omega_rad_s) {
          return mo::inverse_kinematics(g, {v_m_s, omega_rad_s});
        },
        py::arg("geometry"), py::arg("v_m_s"), py::arg("omega_rad_s"));

  py::class_<mo::Segment>(m, "Segment",
                          "A motion whose wheel speeds change linearly in time over [0, T]: a "
                          "line, an arc or a generalized Cornu spiral.")
      .def(py::init<const mo::DriveGeometry&, const mo::Pose&, const mo::WheelSpeeds&,
                    const mo::WheelSpeeds&, double>(),
           py::arg("geometry"), py::arg("start"), py::arg("w_start"), py::arg("w_end"),
           py::arg("duration_s"))
      .def_static("line", &mo::Segment::line, py::arg("geometry"), py::arg("start"),
                  py::arg("length_m"), py::arg("v_m_s"))
      .def_static("arc", &mo::Segment::arc, py::arg("geometry"), py::arg("start"),
                  py::arg("radius_m"), py::arg("angle_rad"), py::arg("v_m_s"))
      .def("at", &mo::Segment::at, py::arg("t_s"))
      .def_property_readonly("start_pose", &mo::Segment::start_pose)
      .def_property_readonly("end_pose", &mo::Segment::end_pose)
      .def_property_readonly("duration_s", &mo::Segment::duration_s)
      .def_property_readonly("start_wheels", &mo::Segment::start_wheels)
      .def_property_readonly("end_wheels", &mo::Segment::end_wheels)
      .def_property_readonly("length_m", &mo::Segment::length_m)
      .def(
          "sample",
          [](const mo::Segment& s, std::size_t n) { return sample_path(s, s.duration_s(), n); },
          py::arg("samples") = 101,
          "float64 (samples, 9): t, x, y, theta, left, right, v, omega, s at even times.");

  py::class_<mo::Trajectory>(m, "Trajectory", "Segments joined end to end.")
      .def(py::init<>())
      .def(py::init<std::vector<mo::Segment>>(), py::arg("segments"))
      .def("append", &mo::Trajectory::append, py::arg("segment"))
      .def("at", &mo::Trajectory::at, py::arg("t_s"))
      .def_property_readonly("duration_s", &mo::Trajectory::duration_s)
      .def_property_readonly("length_m", &mo::Trajectory::length_m)
      .def_property_readonly("segments", &mo::Trajectory::segments)
      .def_property_readonly("max_wheel_rad_s", &mo::Trajectory::max_wheel_rad_s)
      .def_property_readonly("max_wheel_jump_rad_s", &mo::Trajectory::max_wheel_jump_rad_s)
      .def("__len__", [](const mo::Trajectory& t) { return t.segments().size(); })
      .def(
          "sample",
          [](const mo::Trajectory& t, std::size_t n) { return sample_path(t, t.duration_s(), n); },
          py::arg("samples") = 501,
          "float64 (samples, 9): t, x, y, theta, left, right, v, omega, s at even times.");

  py::class_<mo::SolverOptions>(m, "SolverOptions", "Wheel limit and the time window.")
      .def(py::init(&solver_options), py::arg("max_wheel_rad_s") = 20.0,
           py::arg("min_time_s") = 0.02, py::arg("max_time_s") = 20.0,
           py::arg("extra_turns") = 1)
      .def_property_readonly("max_wheel_rad_s",
                             [](const mo::SolverOptions& o) { return o.limits.max_rad_s; })
      .def_readonly("min_time_s", &mo::SolverOptions::min_time_s)
      .def_readonly("max_time_s", &mo::SolverOptions::max_time_s)
      .def_readonly("extra_turns", &mo::SolverOptions::extra_turns);

  py::class_<PySolutions>(m, "Solutions", "Every spiral found, shortest time first.")
      .def_readonly("segments", &PySolutions::segments)
      .def_readonly("reason", &PySolutions::reason, "'ok', or why there is no solution.")
      .def_property_readonly("ok", [](const PySolutions& s) { return !s.segments.empty(); })
      .def("__len__", [](const PySolutions& s) { return s.segments.size(); });
  py::class_<PyTwoSolutions>(m, "TwoSpiralSolutions", "Every spiral pair found, shortest first.")
      .def_readonly("pairs", &PyTwoSolutions::pairs)
      .def_readonly("reason", &PyTwoSolutions::reason)
      .def_property_readonly("ok", [](const PyTwoSolutions& s) { return !s.pairs.empty(); })
      .def("__len__", [](const PyTwoSolutions& s) { return s.pairs.size(); });

  m.def(
      "solve_spiral",
      [](const mo::DriveGeometry& g, const mo::Pose& start, const mo::WheelSpeeds& w_start,
         const mo::Pose& target, const mo::SolverOptions& opt) {
        py::gil_scoped_release nogil;
        return to_py(mo::solve_spiral(g, start, w_start, target, opt));
      },
      py::arg("geometry"), py::arg("start"), py::arg("w_start"), py::arg("target"),
      py::arg("options") = mo::SolverOptions{},
      "One spiral from start (with wheel speeds w_start) to target, (5)-(7).");
  m.def(
      "solve_equal_start",
      [](const mo::DriveGeometry& g, const mo::Pose& start, double w_start_rad_s,
         const mo::Pose& target, const mo::SolverOptions& opt) {
        py::gil_scoped_release nogil;
        return to_py(mo::solve_equal_start(g, start, w_start_rad_s, target, opt));
      },
      py::arg("geometry"), py::arg("start"), py::arg("w_start_rad_s"), py::arg("target"),
      py::arg("options") = mo::SolverOptions{}, "(8): both wheels start at w_start_rad_s.");
  m.def(
      "solve_two_spiral",
      [](const mo::DriveGeometry& g, const mo::Pose& start, const mo::WheelSpeeds& w_start,
         const mo::Pose& target, const mo::WheelSpeeds& w_final, const mo::SolverOptions& opt,
         const std::vector<double>& ratios) {
        py::gil_scoped_release nogil;
        const auto s = mo::solve_two_spiral(g, start, w_start, target, w_final, opt, ratios);
        PyTwoSolutions out;
        out.reason = mo::to_string(s.reason);
        for (const auto& p : s.all()) out.pairs.emplace_back(p.first, p.second);
        return out;
      },
      py::arg("geometry"), py::arg("start"), py::arg("w_start"), py::arg("target"),
      py::arg("w_final"), py::arg("options") = mo::SolverOptions{},
      py::arg("ratios") = std::vector<double>{},
      "Two spirals that also fix the final wheel speeds (speed and curvature).");

  py::class_<mo::PathPlan>(m, "PathPlan", "A D2-smooth path through poses.")
      .def_readonly("trajectory", &mo::PathPlan::trajectory)
      .def_property_readonly("ok", &mo::PathPlan::ok)
      .def_property_readonly("reason",
                             [](const mo::PathPlan& p) { return std::string(mo::to_string(p.reason)); })
      .def_readonly("failed_leg", &mo::PathPlan::failed_leg)
      .def_property_readonly("waypoint_t_s", [](const mo::PathPlan& p) {
        return to_numpy(std::vector<double>(p.waypoint_t_s));
      });
  m.def(
      "plan_through",
      [](const mo::DriveGeometry& g, const mo::Pose& start, const std::vector<mo::Pose>& poses,
         double cruise_m_s, const mo::WheelSpeeds& w_start, const mo::WheelSpeeds& w_final,
         const mo::SolverOptions& opt) {
        if (poses.empty()) throw py::value_error("poses: at least one pose to pass");
        py::gil_scoped_release nogil;
        return mo::plan_through(g, start, w_start, poses, cruise_m_s, opt, w_final);
      },
      py::arg("geometry"), py::arg("start"), py::arg("poses"), py::arg("cruise_m_s") = 0.3,
      py::arg("w_start") = mo::WheelSpeeds{}, py::arg("w_final") = mo::WheelSpeeds{},
      py::arg("options") = mo::SolverOptions{},
      "A composite path through the poses (straight at cruise_m_s at each intermediate one), "
      "ending with w_final. The same code as `argonaut plan`.");

  py::class_<mo::ControllerConfig>(m, "ControllerConfig", "Gains of the tracking controller.")
      .def(py::init<>())
      .def_readwrite("k1_1_s", &mo::ControllerConfig::k1_1_s)
      .def_readwrite("k2_rad_s", &mo::ControllerConfig::k2_rad_s)
      .def_readwrite("epsilon_rad", &mo::ControllerConfig::epsilon_rad)
      .def_readwrite("lookahead_m", &mo::ControllerConfig::lookahead_m)
      .def_readwrite("lateral_integral_1_s", &mo::ControllerConfig::lateral_integral_1_s)
      .def_readwrite("along_gain_1_s", &mo::ControllerConfig::along_gain_1_s)
      .def_readwrite("position_feedback", &mo::ControllerConfig::position_feedback);

  py::class_<mo::WheelCommand>(m, "WheelCommand", "What the controller sends to the motors.")
      .def_readonly("wheels", &mo::WheelCommand::wheels)
      .def_readonly("stop", &mo::WheelCommand::stop)
      .def_readonly("limited", &mo::WheelCommand::limited)
      .def_property_readonly("status", [](const mo::WheelCommand& c) {
        return std::string(mo::to_string(c.status));
      });

  py::class_<mo::TrackingController>(m, "TrackingController",
                                     "The direction-tracking controller (9)-(11) with position "
                                     "feedback; step() once per period.")
      .def(py::init([](const mo::DriveGeometry& g, double max_wheel_rad_s,
                       const mo::ControllerConfig& c, double dt_s) {
             return mo::TrackingController(g, mo::WheelLimits{max_wheel_rad_s}, c, dt_s);
           }),
           py::arg("geometry"), py::arg("max_wheel_rad_s") = 20.0,
           py::arg("config") = mo::ControllerConfig{}, py::arg("dt_s") = 0.01)
      .def("step", &mo::TrackingController::step, py::arg("trajectory"), py::arg("t_s"),
           py::arg("measured"), "The command for [t, t + dt] from the measured pose at t.")
      .def("reset", &mo::TrackingController::reset);

  py::class_<mo::PlantModel>(m, "PlantModel", "Imperfections of the simulated robot.")
      .def(py::init<>())
      .def_readwrite("left_radius_error", &mo::PlantModel::left_radius_error)
      .def_readwrite("right_radius_error", &mo::PlantModel::right_radius_error)
      .def_readwrite("slip", &mo::PlantModel::slip)
      .def_readwrite("wheel_noise_rad_s", &mo::PlantModel::wheel_noise_rad_s)
      .def_readwrite("localiser_noise_m", &mo::PlantModel::localiser_noise_m)
      .def_readwrite("localiser_noise_rad", &mo::PlantModel::localiser_noise_rad)
      .def_readwrite("external_localiser", &mo::PlantModel::external_localiser)
      .def_readwrite("seed", &mo::PlantModel::seed);

  m.def(
      "simulate_closed_loop",
      [](const mo::DriveGeometry& g, const mo::Trajectory& ref, double max_wheel_rad_s,
         const mo::ControllerConfig& c, const mo::PlantModel& plant, double dt_s,
         double settle_s) {
        mo::SimResult r;
        {
          py::gil_scoped_release nogil;
          r = mo::simulate_closed_loop(g, ref, mo::WheelLimits{max_wheel_rad_s}, c, plant, dt_s,
                                       settle_s);
        }
        const auto n = static_cast<py::ssize_t>(r.samples.size());
        py::array_t<double> t(n), truth({n, py::ssize_t{3}}), refp({n, py::ssize_t{3}}),
            cmd({n, py::ssize_t{2}}), xt(n);
        auto tw = t.mutable_unchecked<1>();
        auto aw = truth.mutable_unchecked<2>();
        auto rw = refp.mutable_unchecked<2>();
        auto cw = cmd.mutable_unchecked<2>();
        auto xw = xt.mutable_unchecked<1>();
        for (py::ssize_t i = 0; i < n; ++i) {
          const auto& s = r.samples[static_cast<std::size_t>(i)];
          tw(i) = s.t_s;
          aw(i, 0) = s.truth.x_m;
          aw(i, 1) = s.truth.y_m;
          aw(i, 2) = s.truth.theta_rad;
          rw(i, 0) = s.reference.x_m;
          rw(i, 1) = s.reference.y_m;
          rw(i, 2) = s.reference.theta_rad;
          cw(i, 0) = s.command.left_rad_s;
          cw(i, 1) = s.command.right_rad_s;
          xw(i) = s.cross_track_m;
        }
        py::dict d;
        d["t_s"] = t;
        d["truth"] = truth;
        d["reference"] = refp;
        d["command"] = cmd;
        d["cross_track_m"] = xt;
        d["rms_cross_track_m"] = r.rms_cross_track_m;
        d["max_cross_track_m"] = r.max_cross_track_m;
        d["max_tracking_error_m"] = r.max_tracking_error_m;
        d["final_position_error_m"] = r.final_position_error_m;
        d["max_wheel_rad_s"] = r.max_wheel_rad_s;
        return d;
      },
      py::arg("geometry"), py::arg("trajectory"), py::arg("max_wheel_rad_s") = 20.0,
      py::arg("config") = mo::ControllerConfig{}, py::arg("plant") = mo::PlantModel{},
      py::arg("dt_s") = 0.01, py::arg("settle_s") = 0.0,
      "Runs the controller against a simulated robot. A dict: t_s (n,), truth and reference "
      "(n, 3) poses, command (n, 2), cross_track_m (n,), and the run's error figures.");

  py::class_<mo::TrainGeometry>(m, "TrainGeometry", "n carts on hinges, only the lead driven.")
      .def(py::init([](const mo::DriveGeometry& drive, std::size_t carts, double hinge_behind_m,
                       double axle_behind_hinge_m) {
             mo::TrainGeometry g{drive, carts, hinge_behind_m, axle_behind_hinge_m};
             g.validate();
             return g;
           }),
           py::arg("drive") = mo::DriveGeometry{}, py::arg("carts") = 4,
           py::arg("hinge_behind_m") = 0.2, py::arg("axle_behind_hinge_m") = 0.2)
      .def_readonly("drive", &mo::TrainGeometry::drive)
      .def_readonly("carts", &mo::TrainGeometry::carts)
      .def_readonly("hinge_behind_m", &mo::TrainGeometry::hinge_behind_m)
      .def_readonly("axle_behind_hinge_m", &mo::TrainGeometry::axle_behind_hinge_m);

  m.def(
      "simulate_train",
      [](const mo::TrainGeometry& g, const mo::Trajectory& lead, double dt_s,
         double record_every_s) {
        mo::TrainRun r;
        {
          py::gil_scoped_release nogil;
          r = mo::simulate_train(g, lead, dt_s, record_every_s);
        }
        const auto n = static_cast<py::ssize_t>(r.t_s.size());
        const auto carts = static_cast<py::ssize_t>(g.carts);
        py::array_t<double> poses({n, carts, py::ssize_t{3}}), off({n, carts});
        auto pw = poses.mutable_unchecked<3>();
        auto ow = off.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < n; ++i)
          for (py::ssize_t c = 0; c < carts; ++c) {
            const auto& p = r.poses[static_cast<std::size_t>(i)][static_cast<std::size_t>(c)];
            pw(i, c, 0) = p.x_m;
            pw(i, c, 1) = p.y_m;
            pw(i, c, 2) = p.theta_rad;
            ow(i, c) = r.offtrack_m[static_cast<std::size_t>(i)][static_cast<std::size_t>(c)];
          }
        py::dict d;
        d["t_s"] = to_numpy(std::move(r.t_s));
        d["poses"] = poses;
        d["offtrack_m"] = off;
        d["max_offtrack_m"] = to_numpy(std::move(r.max_offtrack_m));
        d["final_offtrack_m"] = to_numpy(std::move(r.final_offtrack_m));
        return d;
      },
      py::arg("geometry"), py::arg("lead_path"), py::arg("dt_s") = 0.005,
      py::arg("record_every_s") = 0.05,
      "The train with its lead on lead_path. A dict: t_s (n,), poses (n, carts, 3), "
      "offtrack_m (n, carts), max_offtrack_m and final_offtrack_m (carts,).");
}

}  // namespace argonaut::python
