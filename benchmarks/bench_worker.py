"""Worker processes of the interleaved benchmarks (``bench_simd.py``, ``bench_legs.py``): each
worker runs one configuration (its environment variables), reports what it can run in a
first JSON line, then answers one JSON line per request line. The parent sends every worker
the same runs in turn — repeat 1 of every run in every worker, then repeat 2, … — so that a
load that changes during the benchmark weighs on the configurations alike."""

from __future__ import annotations

import json
import subprocess
import sys


class Worker:
    """A worker process: ``argv`` run by this Python under the environment ``env``."""

    def __init__(self, argv: list[str], env: dict[str, str], name: str) -> None:
        self.name = name
        self.proc = subprocess.Popen(
            [sys.executable, *argv],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
        self.hello = self._read()

    def _read(self):
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"{self.name} worker exited with {self.proc.wait()}")
        return json.loads(line)

    def ask(self, request: str):
        """The worker's JSON answer to one request line."""
        self.proc.stdin.write(request + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def interleave(workers: dict[str, Worker], names: list[str], repeats: int) -> dict:
    """Every run of ``names`` once in every worker (warm-up, not kept), then ``repeats``
    rounds of every run in every worker in turn: ``{worker: {name: [answer, …]}}``."""
    answers: dict[str, dict[str, list]] = {w: {n: [] for n in names} for w in workers}
    for name in names:
        for w in workers.values():
            w.ask(name)
    for _ in range(repeats):
        for name in names:
            for key, w in workers.items():
                answers[key][name].append(w.ask(name))
    return answers
