"""The committed PPO policies' evaluation files still describe them: each records the env
fingerprint it ran on, which must equal the current env's, and a few of its episodes,
re-played now, give the recorded per-episode values bit for bit (an episode does not depend
on the others beside it). A failure means the env's bits changed: regenerate the files with
``python -m quadgait_env.rl --env QuadCPG-v0 --evaluate RUN --json RUN/evaluation.json``
(``--seed 50000 --json RUN/evaluation_heldout.json``)."""

import json
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from quadgait_env.rl import quadcpg  # noqa: E402

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "ppo_cpg"
RUNS = sorted(p.parent for p in RESULTS.glob("*/policy.zip"))
FILES = sorted(f for run in RUNS for f in run.glob("evaluation*.json"))


def regenerate(path):
    return (
        f"{path.relative_to(RESULTS.parents[2])} is stale: regenerate it with python -m "
        f"quadgait_env.rl --env QuadCPG-v0 --evaluate {path.parent.name} --seed SEED --json FILE"
    )


def test_every_committed_policy_has_its_evaluations():
    assert [r.name for r in RUNS] == ["feedback", "flat", "flat_decay", "randomized"]
    # Flat and held-out seeds for each, plus the feedback run's 2 cm rough ground.
    assert len(FILES) == 2 * len(RUNS) + 1


@pytest.mark.parametrize("path", FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_the_file_records_the_current_env(path):
    record = json.loads(path.read_text())
    fingerprint = quadcpg.env_fingerprint(**quadcpg.json_keywords(record["env_kwargs"]))
    assert record["evaluated_on"]["env_fingerprint"] == fingerprint, regenerate(path)
    assert len(record["episodes"]["abs_error"]) == 20


def test_two_recorded_episodes_replay_bit_for_bit():
    # Two episodes from the middle of the default policy's evaluation (about 5 s).
    path, first = RESULTS / "flat_decay" / "evaluation.json", 7
    record = json.loads(path.read_text())
    policy = quadcpg.load_policy(path.parent)
    kw = quadcpg.json_keywords(record["env_kwargs"])
    now = quadcpg.evaluate(policy, episodes=2, seed=record["seed"] + first, **kw)
    for key, values in now["episodes"].items():
        assert values == record["episodes"][key][first : first + 2], (key, regenerate(path))
