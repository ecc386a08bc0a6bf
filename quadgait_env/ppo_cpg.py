"""The earlier home of :mod:`quadgait_env.rl.quadcpg`: every name re-exported;
``python -m quadgait_env.ppo_cpg`` = ``python -m quadgait_env.rl --env QuadCPG-v0``."""

from __future__ import annotations

if __name__ == "__main__":
    import sys

    from quadgait_env.rl.__main__ import main

    raise SystemExit(main(["--env", "QuadCPG-v0", *sys.argv[1:]]))

from quadgait_env.rl.quadcpg import *  # noqa: E402, F403
from quadgait_env.rl.quadcpg import _Run  # noqa: E402, F401
