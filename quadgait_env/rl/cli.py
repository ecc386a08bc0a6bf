"""What the command lines of both envs share (``python -m quadgait_env.rl``): the env choice,
torch's thread count, and the top-level ``--help`` that points at each env's options. Imports
neither torch nor Stable-Baselines3, so ``--help`` and the missing-extra message work without
the ``rl`` extra."""

from __future__ import annotations

import argparse

ENVS = ("QuadTrot-v0", "QuadCPG-v0")

#: Torch's intra-op threads in the RL entry points. One, measured on the 2-core machine
#: (BENCHMARKS.md, "Torch and Rust threads in the RL entry points"): the policy MLPs are too
#: small to gain from a second thread, and a second torch thread competes with the native
#: batch's Rust threads for the cores: ``--evaluate`` 3.5x and SB3 training 9x slower.
TORCH_THREADS = 1


def thread_count(text: str) -> int:
    """``--torch-threads`` value: an integer in [1, 256]."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not 1 <= value <= 256:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: expected an integer in [1, 256]")
    return value


def add_common_arguments(parser: argparse.ArgumentParser, env: str | None) -> None:
    """Adds the options every env's command line has: ``--env`` (``env``'s page, or None for
    the common page) and ``--torch-threads``."""
    text = (
        "The env (default QuadTrot-v0); its options: --env ENV --help."
        if env is None
        else f"The env: this page lists {env}'s options (the other's: --env OTHER --help)."
    )
    parser.add_argument("--env", choices=ENVS, default=env or "QuadTrot-v0", help=text)
    parser.add_argument(
        "--torch-threads",
        type=thread_count,
        default=TORCH_THREADS,
        help="Torch's intra-op threads while training and evaluating (the Rust batch has its "
        "own, --num-threads where offered); 1 is measured fastest on 2 cores.",
    )


def top_parser() -> argparse.ArgumentParser:
    """The parser of the common part (``python -m quadgait_env.rl --help``)."""
    from quadgait_env.results import HelpFormatter

    parser = argparse.ArgumentParser(
        prog="python -m quadgait_env.rl",
        description=(
            "PPO on the native Rust batches of QuadTrot-v0 (CPG parameters per 0.25 s "
            "decision) and QuadCPG-v0 (per-leg CPG modulation at 50 Hz). Each env has its own "
            "options: 'python -m quadgait_env.rl --env QuadTrot-v0 --help', "
            "'python -m quadgait_env.rl --env QuadCPG-v0 --help' (training on SB3 or Ray "
            "RLlib, --evaluate), or both pages with --help-all. 'python -m quadgait_env.ppo' "
            "is the same command. Needs the 'rl' extra: pip install 'quadgait-env[rl]'."
        ),
        formatter_class=HelpFormatter,
    )
    add_common_arguments(parser, None)
    parser.add_argument("--help-all", action="store_true", help="Print every env's options.")
    return parser
