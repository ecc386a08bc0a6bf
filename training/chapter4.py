"""Regenerates the figures of thesis Chapter 4 (CPG walking with manual tuning) from real
closed-loop runs of the simulator (CPG → IK → servos → dynamics, no virtual aid).

``python -m training.chapter4 --out DIR``

Runs (all with the thesis's §4.2 parameters unless stated):

* **oscillator** — a trot whose step frequency and amplitudes are changed mid-run
  (Fig. 4.1): 1.6 → 1.0 Hz at 6 s, then step height 0.05 → 0.08 m and step size
  0.2 → 0.1 m at 11 s;
* **crawl** — 0.025 m, 0.1 m, 0.96 Hz, 20 s (Fig. 4.9);
* **trot** — 0.05 m, 0.2 m, 1.6 Hz, 20 s (Figs. 4.5–4.7, 4.10);
* **transition** — crawl switched to the trot connection matrix at 4 s with the crawl's step
  height, size and frequency and without the §4.5 start-up hold, as in §4.4
  (Figs. 4.11–4.13).

Writes ``DIR/fig4_01_oscillator.png`` … ``DIR/fig4_13_transition_roll_pitch.png`` and prints
a summary (mean speed against eq. 5.1's ``B f``, drift, RMS body angles).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from quadgait_env import LEG_NAMES, Rollout, simulate  # noqa: E402
from quadgait_env.results import HelpFormatter, check_out_dir  # noqa: E402

LEGS = [name.upper() for name in LEG_NAMES]
LEG_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
#: Start of the steady-state window, s: the §4.5 hold releases at about 2 s and the CPG
#: amplitudes settle within 1.33 s after that.
STEADY_FROM = 5.0
SWITCH_TIME = 4.0


def runs() -> dict[str, Rollout]:
    """The four closed-loop runs the figures are drawn from."""
    return {
        "oscillator": simulate(
            "trot",
            duration=16.0,
            changes=[
                (6.0, {"step_frequency": 1.0}),
                (11.0, {"step_height": 0.08, "step_size": 0.1}),
            ],
        ),
        "crawl": simulate("crawl"),
        "trot": simulate("trot"),
        "transition": simulate(
            "crawl",
            duration=12.0,
            switch_to="trot",
            switch_time=SWITCH_TIME,
            hold_until_locked=False,
        ),
    }


def window(r: Rollout, start: float, stop: float) -> np.ndarray:
    """Boolean mask of the samples with ``start <= t < stop``."""
    return (r.time >= start) & (r.time < stop)


def mean_speed(r: Rollout, start: float = STEADY_FROM) -> float:
    """Mean forward (world x) speed from ``start`` to the last sample, m/s."""
    k = int(np.searchsorted(r.time, start))
    return float((r.base_position[-1, 0] - r.base_position[k, 0]) / (r.time[-1] - r.time[k]))


def rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values**2)))


def summary(name: str, r: Rollout) -> str:
    p = r.params
    k = r.time >= STEADY_FROM
    v, bf = mean_speed(r), p["step_size"] * p["step_frequency"]
    roll, pitch = r.roll_pitch_yaw[k, 0], r.roll_pitch_yaw[k, 1]
    return (
        f"{name:10s} fell={r.fell!s:5s} v={v:.3f} m/s (B f = {bf:.3f}, ratio {v / bf:.2f}) "
        f"lateral {r.base_position[-1, 1]:+.3f} m, yaw {r.roll_pitch_yaw[-1, 2]:+.3f} rad, "
        f"RMS roll {rms(roll):.4f} rad, pitch {rms(pitch):.4f} rad"
    )


def save(fig: plt.Figure, out: Path, name: str) -> None:
    fig.tight_layout()
    fig.savefig(out / name, dpi=120)
    plt.close(fig)


def fig_oscillator(r: Rollout, out: Path) -> None:
    """Fig. 4.1: the front-left oscillator's outputs while frequency, then amplitude change."""
    t = r.time
    fig, (ax_z, ax_x) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    ax_z.plot(t, 100 * r.toe_target[:, 0, 2], color="tab:blue", label="FL toe target z")
    ax_x.plot(t, 100 * r.toe_target[:, 0, 0], color="tab:purple", label="FL toe target x")
    for ax in (ax_z, ax_x):
        for change, text in ((6.0, "f: 1.6 → 1.0 Hz"), (11.0, "h: 5 → 8 cm, B: 20 → 10 cm")):
            ax.axvline(change, color="grey", linestyle="--", linewidth=1)
            ax.text(
                change + 0.1,
                0.97,
                text,
                transform=ax.get_xaxis_transform(),
                va="top",
                bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "none"},
            )
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(alpha=0.3)
    ax_z.set_ylabel("z, hip frame [cm]")
    ax_x.set_ylabel("x, hip frame [cm]")
    ax_x.set_xlabel("time [s]")
    ax_z.set_title(
        "Fig. 4.1 — oscillator output: frequency change at 6 s, amplitude change at 11 s"
    )
    save(fig, out, "fig4_01_oscillator.png")


def fig_toe_axis(r: Rollout, out: Path, axis: int, number: str, name: str) -> None:
    """Figs. 4.5 / 4.6: toe target and actual toe along z or x for the four legs, trot."""
    k = window(r, 10.0, 12.5)
    label = "xyz"[axis]
    fig, axes = plt.subplots(4, 1, figsize=(9, 7), sharex=True)
    for leg, ax in enumerate(axes):
        colour = LEG_COLOURS[leg]
        ax.plot(r.time[k], 100 * r.toe_target[k, leg, axis], color=colour, label="target")
        ax.plot(
            r.time[k], 100 * r.toe_hip[k, leg, axis], color=colour, linestyle=":", label="actual"
        )
        ax.set_ylabel(f"{LEGS[leg]} {label} [cm]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(
        f"Fig. {number} — toe tip along {label} in the hip frame, trot "
        "(h = 0.05 m, B = 0.2 m, f = 1.6 Hz)"
    )
    save(fig, out, name)


def fig_toe_xz(r: Rollout, out: Path) -> None:
    """Fig. 4.7: toe path in the x–z plane (hip frame), trot, front-left and hind-left."""
    k = window(r, 10.0, 10.0 + 2.0 / r.params["step_frequency"])
    fig, ax = plt.subplots(figsize=(7, 5))
    # With no foot spread every leg has the same target path (only the phase differs).
    ax.plot(
        100 * r.toe_target[k, 0, 0],
        100 * r.toe_target[k, 0, 2],
        color="black",
        label="target (every leg)",
    )
    for leg in (0, 2):
        colour = LEG_COLOURS[leg]
        ax.plot(
            100 * r.toe_hip[k, leg, 0],
            100 * r.toe_hip[k, leg, 2],
            color=colour,
            linestyle=":",
            label=f"{LEGS[leg]} actual",
        )
    ax.set_xlabel("x, hip frame [cm] (forward)")
    ax.set_ylabel("z, hip frame [cm] (up)")
    ax.set_title("Fig. 4.7 — toe tip path in the x–z plane, trot (two cycles)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, out, "fig4_07_toe_xz.png")


def fig_roll_pitch(
    r: Rollout, out: Path, title: str, name: str, switch: float | None = None
) -> None:
    """Figs. 4.9, 4.10, 4.13: trunk roll and pitch."""
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(r.time, np.degrees(r.roll_pitch_yaw[:, 0]), label="roll")
    ax.plot(r.time, np.degrees(r.roll_pitch_yaw[:, 1]), label="pitch")
    if switch is not None:
        ax.axvline(switch, color="grey", linestyle="--", linewidth=1, label="crawl → trot")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("angle [deg]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save(fig, out, name)


def fig_transition_pattern(r: Rollout, out: Path) -> None:
    """Fig. 4.11: gait diagram (swing bars) and phase differences across the switch."""
    k = window(r, 1.0, 9.0)
    t = r.time[k]
    dt = r.params["record_interval"]
    fig, (ax_g, ax_p) = plt.subplots(
        2, 1, figsize=(9, 6), sharex=True, gridspec_kw={"height_ratios": [1, 1.3]}
    )
    for row, leg in enumerate((0, 1, 2, 3)):
        swing = r.in_swing[k, leg]
        starts = t[swing]
        ax_g.broken_barh(
            [(s, dt) for s in starts], (3 - row - 0.35, 0.7), facecolors=LEG_COLOURS[leg]
        )
    ax_g.set_yticks([3, 2, 1, 0], LEGS)
    ax_g.set_ylabel("leg (bar = swing)")
    ax_g.axvline(SWITCH_TIME, color="grey", linestyle="--", linewidth=1)
    ax_g.set_title("Fig. 4.11 — crawl to trot: gait pattern and phase differences")
    # Unwrapped in time so that a leg converging to 0 (≡ 360°) draws a continuous curve.
    relative = np.degrees(np.unwrap(np.mod(r.phase[k] - r.phase[k, :1], 2 * np.pi), axis=0))
    for leg in (1, 2, 3):
        ax_p.plot(t, relative[:, leg], ".", markersize=2, color=LEG_COLOURS[leg], label=LEGS[leg])
    ax_p.axvline(SWITCH_TIME, color="grey", linestyle="--", linewidth=1, label="switch")
    ax_p.set_yticks([0, 90, 180, 270, 360])
    ax_p.set_ylabel("phase − FL phase [deg]")
    ax_p.set_xlabel("time [s]")
    ax_p.grid(alpha=0.3)
    ax_p.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), markerscale=4)
    save(fig, out, "fig4_11_transition_pattern.png")


def fig_transition_toe(r: Rollout, out: Path) -> None:
    """Fig. 4.12: toe targets along x and z across the switch, four legs."""
    k = window(r, 2.0, 8.0)
    fig, (ax_x, ax_z) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for leg in range(4):
        ax_x.plot(r.time[k], 100 * r.toe_target[k, leg, 0], color=LEG_COLOURS[leg], label=LEGS[leg])
        ax_z.plot(r.time[k], 100 * r.toe_target[k, leg, 2], color=LEG_COLOURS[leg], label=LEGS[leg])
    for ax, label in ((ax_x, "x"), (ax_z, "z")):
        ax.axvline(SWITCH_TIME, color="grey", linestyle="--", linewidth=1)
        ax.set_ylabel(f"toe target {label}, hip frame [cm]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    ax_z.set_xlabel("time [s]")
    ax_x.set_title("Fig. 4.12 — toe targets across the crawl → trot switch at 4 s")
    save(fig, out, "fig4_12_transition_toe.png")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description="Regenerates the figures of thesis Chapter 4 (CPG walking with manual "
        "tuning) from closed-loop runs, aid off. Needs no extra (matplotlib comes with the "
        "base install). Every run uses the thesis's §4.2 parameters "
        "(the simulate() defaults).",
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--out", required=True, help="Output folder for the PNG files; created if missing."
    )
    args = parser.parse_args(argv)
    try:
        out = check_out_dir(args.out)
    except ValueError as exc:
        parser.error(str(exc))
    r = runs()
    for name in ("crawl", "trot", "transition"):
        print(summary(name, r[name]))
    fig_oscillator(r["oscillator"], out)
    fig_toe_axis(r["trot"], out, 2, "4.5", "fig4_05_toe_z.png")
    fig_toe_axis(r["trot"], out, 0, "4.6", "fig4_06_toe_x.png")
    fig_toe_xz(r["trot"], out)
    fig_roll_pitch(
        r["crawl"],
        out,
        "Fig. 4.9 — trunk roll and pitch, crawl (h = 0.025 m, B = 0.1 m, f = 0.96 Hz)",
        "fig4_09_crawl_roll_pitch.png",
    )
    fig_roll_pitch(
        r["trot"],
        out,
        "Fig. 4.10 — trunk roll and pitch, trot (h = 0.05 m, B = 0.2 m, f = 1.6 Hz)",
        "fig4_10_trot_roll_pitch.png",
    )
    fig_transition_pattern(r["transition"], out)
    fig_transition_toe(r["transition"], out)
    fig_roll_pitch(
        r["transition"],
        out,
        "Fig. 4.13 — trunk roll and pitch across the crawl → trot switch",
        "fig4_13_transition_roll_pitch.png",
        switch=SWITCH_TIME,
    )
    print(f"figures written to {out}")


if __name__ == "__main__":
    main()
