"""Drop the robot, let it stand, and print what it did.

``python -m training.demo`` — a quick look at the simulation core on built-in defaults: the
robot starts in the standing pose 5 cm above the ground with its servos holding the stance,
falls, lands and settles; the script prints the trunk height, the ground reaction and the
foot positions over time.
"""

from __future__ import annotations

import argparse

import numpy as np

import quadgait_env as qg
from quadgait_env.results import HelpFormatter


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Drops the robot, lets it stand, and prints its trunk height, ground "
        "reaction and foot positions every 0.25 s. Needs only the base install; no extra.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--duration", type=float, default=3.0, help="Simulated time in s, > 0.")
    parser.add_argument(
        "--drop-height",
        type=float,
        default=0.05,
        help="Initial gap between the lowest foot and the ground in m, in [0, 1].",
    )
    args = parser.parse_args(argv)
    if not (np.isfinite(args.duration) and args.duration > 0):
        parser.error(f"--duration must be > 0 s, got {args.duration}")
    if not (np.isfinite(args.drop_height) and 0 <= args.drop_height <= 1):
        parser.error(f"--drop-height must be in [0, 1] m, got {args.drop_height}")

    sim = qg.Simulator()
    q = sim.q
    q[2] += args.drop_height
    sim.reset(q)
    weight = sim.total_mass * 9.81
    print(f"quadgait demo: {sim.total_mass:.1f} kg robot, dt = {sim.dt * 1e3:.2f} ms")
    print(f"{'t [s]':>6} {'trunk z [m]':>12} {'sum Fz / mg':>12} {'feet x [m]':>34}")
    steps = int(round(0.25 / sim.dt))
    for _ in range(int(round(args.duration / 0.25))):
        sim.step(steps)
        fz = sim.contact_forces[:, 2].sum()
        feet = " ".join(f"{x:+.4f}" for x in sim.foot_positions[:, 0])
        print(f"{sim.time:6.2f} {sim.base_position[2]:12.5f} {fz / weight:12.4f} {feet:>34}")
    rpy = np.degrees(sim.roll_pitch_yaw)
    print(f"final roll/pitch/yaw: {rpy[0]:+.3f} {rpy[1]:+.3f} {rpy[2]:+.3f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
