import math
import subprocess

import numpy as np
import pytest

from argonaut import motion
from conftest import env_path


def reference():
    out = subprocess.run([env_path("ARGONAUT_PY_SOLVER_REFERENCE")], check=True,
                         capture_output=True, text=True).stdout
    return {line.split()[0]: [float(v) for v in line.split()[1:]] for line in out.splitlines()}


def test_solver_results_equal_the_cpp_ones_exactly():
    ref = reference()
    g = motion.DriveGeometry(0.05, 0.15)
    s = motion.solve_spiral(g, (0, 0, 0), (4, 6), (1.0, 0.4, 0.8))
    assert len(s) == ref["spiral_count"][0] and s.ok and s.reason == "ok"
    best = s.segments[0]
    assert [best.duration_s, best.end_wheels.left_rad_s, best.end_wheels.right_rad_s] == \
        ref["spiral_best"]
    assert list(best.end_pose) == ref["spiral_end"]
    plan = motion.plan_through(g, (0, 0, 0), [(1, 0.4, 0.8), (2, 1.2, 0.4), (3, 1.2, 0)], 0.3)
    assert plan.ok and ref["plan_ok"] == [1.0]
    traj = plan.trajectory
    assert traj.duration_s == ref["plan_duration"][0]
    assert len(traj) == ref["plan_segments"][0]
    assert list(traj.at(0.5 * traj.duration_s).pose) == ref["plan_mid"]
    assert list(traj.at(traj.duration_s).pose) == ref["plan_end"]
    assert plan.waypoint_t_s.shape == (3,)


def test_segments_sample_as_numpy():
    g = motion.DriveGeometry()
    line = motion.Segment.line(g, motion.Pose(0, 0, 0), 2.0, 0.5)
    rows = line.sample(5)
    assert rows.shape == (5, 9) and rows.dtype == np.float64
    np.testing.assert_allclose(rows[:, 1], [0, 0.5, 1, 1.5, 2], atol=1e-12)
    arc = motion.Segment.arc(g, (0, 0, 0), 1.0, math.pi / 2, 0.5)
    end = arc.end_pose
    assert (end.x_m, end.y_m, end.theta_rad) == pytest.approx((1, 1, math.pi / 2), abs=1e-9)
    traj = motion.Trajectory([line])
    traj.append(motion.Segment.line(g, line.end_pose, 1.0, 0.5))
    assert traj.duration_s == pytest.approx(6.0) and traj.sample(11).shape == (11, 9)
    v, omega = motion.forward_kinematics(g, (10, 10))
    assert (v, omega) == pytest.approx((0.5, 0.0))


def test_controller_and_simulators():
    g = motion.DriveGeometry()
    plan = motion.plan_through(g, (0, 0, 0), [(1.5, 0.5, 0.5)], 0.3)
    ctl = motion.TrackingController(g, 20.0, motion.ControllerConfig(), 0.01)
    cmd = ctl.step(plan.trajectory, 0.0, (0, 0, 0))
    assert cmd.status == "ok" and not cmd.stop
    bad = ctl.step(plan.trajectory, 0.0, (float("nan"), 0, 0))
    assert bad.stop and "not finite" in bad.status
    run = motion.simulate_closed_loop(g, plan.trajectory, dt_s=0.01)
    assert run["truth"].shape == (run["t_s"].size, 3)
    assert run["max_tracking_error_m"] < 0.05
    train = motion.simulate_train(motion.TrainGeometry(g, carts=3), plan.trajectory)
    assert train["poses"].shape == (train["t_s"].size, 3, 3)
    assert train["offtrack_m"].shape == (train["t_s"].size, 3)


def test_motion_bad_arguments():
    g = motion.DriveGeometry()
    with pytest.raises(ValueError):
        motion.DriveGeometry(-1, 0.1)
    with pytest.raises(ValueError):
        motion.Segment(g, (0, 0, 0), (1, 1), (1, 1), 0.0)
    with pytest.raises(ValueError):
        motion.solve_spiral(g, (float("nan"), 0, 0), (1, 1), (1, 0, 0))
    with pytest.raises(ValueError, match="at least one pose"):
        motion.plan_through(g, (0, 0, 0), [])
    with pytest.raises(ValueError):
        motion.SolverOptions(max_wheel_rad_s=0)
    with pytest.raises(ValueError):
        motion.TrainGeometry(g, carts=0)
    with pytest.raises(TypeError):
        motion.plan_through(g, "start", [(1, 0, 0)])
