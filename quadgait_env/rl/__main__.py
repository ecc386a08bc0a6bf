"""``python -m quadgait_env.rl [--env QuadTrot-v0|QuadCPG-v0] …``: the PPO command line of the
chosen env. ``--help`` alone shows the common part and how to get each env's options
(``--env QuadCPG-v0 --help``), ``--help-all`` every env's."""

from __future__ import annotations

import argparse
import sys

from quadgait_env.rl.cli import ENVS, top_parser


def env_parser(env: str) -> argparse.ArgumentParser:
    """The full parser of ``env``'s command line."""
    if env == "QuadCPG-v0":
        from quadgait_env.rl.quadcpg import parser
    else:
        from quadgait_env.rl.quadtrot import parser
    return parser()


def main(argv: list[str] | None = None) -> int:
    """Runs the command line of ``--env`` (default ``QuadTrot-v0``) on the arguments."""
    argv = sys.argv[1:] if argv is None else list(argv)
    pre = argparse.ArgumentParser(prog="python -m quadgait_env.rl", add_help=False)
    pre.add_argument("--env", choices=ENVS)
    pre.add_argument("--help-all", action="store_true")
    pre.add_argument("-h", "--help", action="store_true")
    known, _ = pre.parse_known_args(argv)
    try:
        if known.help_all:
            pages = [top_parser().format_help()]
            pages += [env_parser(env).format_help() for env in ENVS]
            print("\n\n".join(pages), end="")
            return 0
        if known.help and known.env is None:
            top_parser().print_help()
            return 0
        if known.env == "QuadCPG-v0":
            from quadgait_env.rl.quadcpg import main as env_main
        else:
            from quadgait_env.rl.quadtrot import main as env_main
    except ImportError as exc:
        raise SystemExit(str(exc)) from None
    return env_main(argv)


if __name__ == "__main__":
    raise SystemExit(main())
