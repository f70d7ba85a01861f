#!/usr/bin/env python3
"""Plans a D2-smooth path through goal poses (Cornu spirals, the same code as
`argonaut plan`), runs the tracking controller and a 3-cart train on it, and plots the path
and the wheel speeds to a PNG.

    planned_path.py path.png
"""
import argparse
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from argonaut import motion  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("png")
    args = ap.parse_args()
    g = motion.DriveGeometry(wheel_radius_m=0.05, half_track_m=0.15)
    goals = [(1, 0.4, 0.8), (2, 1.2, 0.4), (3, 1.2, 0)]
    plan = motion.plan_through(g, (0, 0, 0), goals, cruise_m_s=0.3)
    if not plan.ok:
        print(f"planned_path: no path ({plan.reason}, leg {plan.failed_leg})", file=sys.stderr)
        return 1
    rows = plan.trajectory.sample(400)  # t, x, y, theta, left, right, v, omega, s
    run = motion.simulate_closed_loop(g, plan.trajectory, dt_s=0.01)
    train = motion.simulate_train(motion.TrainGeometry(g, carts=3), plan.trajectory)
    print(f"{len(plan.trajectory)} segments, {plan.trajectory.duration_s:.2f} s, "
          f"{plan.trajectory.length_m:.2f} m; closed loop max tracking error "
          f"{run['max_tracking_error_m'] * 1000:.1f} mm; train max off-track "
          f"{max(train['max_offtrack_m']) * 100:.1f} cm")
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(rows[:, 1], rows[:, 2], label="plan")
    a.plot(run["truth"][:, 0], run["truth"][:, 1], "--", label="controlled robot")
    for c in range(1, train["poses"].shape[1]):
        a.plot(train["poses"][:, c, 0], train["poses"][:, c, 1], ":", label=f"cart {c + 1}")
    a.plot([p[0] for p in goals], [p[1] for p in goals], "ko", label="goals")
    a.set_aspect("equal")
    a.set_xlabel("x (m)")
    a.set_ylabel("y (m)")
    a.legend(fontsize=7)
    b.plot(rows[:, 0], rows[:, 4], label="left")
    b.plot(rows[:, 0], rows[:, 5], label="right")
    b.set_xlabel("t (s)")
    b.set_ylabel("wheel speed (rad/s)")
    b.legend()
    fig.tight_layout()
    fig.savefig(args.png, dpi=80)
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
