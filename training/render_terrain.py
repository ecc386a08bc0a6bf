"""Example ``rgb_array`` frames of the robot on each terrain.

``python -m training.render_terrain --out docs/figures/terrain`` writes ``flat.png``,
``rough.png``, ``slope.png`` and ``steps.png``: ``QuadTrot-v0`` with ``render_mode="rgb_array"``
on the plane, rough ground (``terrain_rms``, default 0.02 m), a slope (``terrain_angle``,
default 0.1 rad) and steps (the environment's default riser and tread), each after
``--decisions`` decision intervals of the mid-range gait (action 0) from ``reset(seed=0)``.
The slope and the steps begin ``terrain_start`` = 1 m ahead of the robot (the environment's
default), so the frame shows level ground, the start of the relief and the relief itself.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import gymnasium as gym
import matplotlib.image
import numpy as np

import quadgait_env  # noqa: F401  (registers the environments)
from quadgait_env.results import HelpFormatter, check_out_dir, file_mode


def terrains(rms: float, angle: float) -> dict[str, dict[str, object]]:
    """The environment keywords of each example, by file stem."""
    return {
        "flat": {"terrain": "flat"},
        "rough": {"terrain": "rough", "terrain_rms": rms},
        "slope": {"terrain": "slope", "terrain_angle": angle},
        "steps": {"terrain": "steps"},
    }


def render_frame(size: tuple[int, int], decisions: int, **kw: object) -> np.ndarray:
    """The ``(height, width, 3)`` uint8 frame after ``decisions`` steps of action 0."""
    env = gym.make("QuadTrot-v0", render_mode="rgb_array", render_size=size, **kw)
    try:
        env.reset(seed=0)
        action = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
        for _ in range(decisions):
            env.step(action)
        return env.render()
    finally:
        env.close()


def save_png(path: Path, frame: np.ndarray) -> None:
    """Writes ``frame`` as a PNG atomically (temporary file in the folder, then renamed)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".png")
    try:
        os.fchmod(fd, file_mode())
        with os.fdopen(fd, "wb") as f:
            matplotlib.image.imsave(f, frame, format="png")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Writes one rgb_array frame of QuadTrot-v0 per terrain (flat, rough, "
        "slope, steps) as PNGs. Needs only the base install.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--out", required=True, help="Output folder (created if missing).")
    parser.add_argument("--width", type=int, default=320, help="Frame width in px, [16, 4096].")
    parser.add_argument("--height", type=int, default=240, help="Frame height in px, [16, 4096].")
    parser.add_argument(
        "--decisions", type=int, default=2, help="Decision intervals (0.25 s) before the frame."
    )
    parser.add_argument("--rms", type=float, default=0.02, help="Rough ground RMS height, m.")
    parser.add_argument("--angle", type=float, default=0.1, help="Slope inclination, rad.")
    args = parser.parse_args(argv)
    if args.decisions < 0:
        parser.error(f"--decisions must be >= 0, got {args.decisions}")
    try:
        out = check_out_dir(args.out)
    except ValueError as exc:
        parser.error(str(exc))
    for name, kw in terrains(args.rms, args.angle).items():
        frame = render_frame((args.width, args.height), args.decisions, **kw)
        path = out / f"{name}.png"
        save_png(path, frame)
        print(f"{path}: {frame.shape[1]} x {frame.shape[0]} px, {kw}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
