"""PPO on Ray RLlib (``--backend rllib``): a local Ray with 2 env runners trains 2
iterations through the command line, writes its curve, checkpoint and policy, and the steps
its env runners saw (``first_steps.json``: seeds, observations, the actions RLlib sent and the
rewards) are exactly a native batch's, replayed here with the same seeds and actions."""

import csv
import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("ray.rllib")

from quadgait_env import ppo  # noqa: E402
from quadgait_env.envs.quadcpg_vector import QuadCPGVectorEnv  # noqa: E402
from quadgait_env.rl import rllib  # noqa: E402


@pytest.mark.rllib
def test_two_env_runners_train_on_the_native_batch_bits(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["--env", "QuadCPG-v0", "--backend", "rllib", "--out", str(out), "--seed", "5"]
    args += ["--num-workers", "2", "--num-envs", "4", "--num-threads", "1", "--timesteps", "512"]
    args += ["episode_duration=1.0", "--ppo", "n_steps=64", "batch_size=64", "n_epochs=1"]
    assert ppo.main(args) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["timesteps"] == 512 and result["episodes"] >= 8  # 1 s = 50-step episodes
    with open(out / "curve.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["timesteps"]) for r in rows] == [256, 512]  # 64 steps x 4 sub-envs each
    assert all(float(r["env_steps_per_second"]) > 0 for r in rows)
    assert json.loads((out / "config.json").read_text())["backend"] == "rllib"
    assert (out / "checkpoints" / "000000000512" / "algorithm").is_dir()
    assert (out / "rllib_policy").is_dir() and any((out / "tensorboard").iterdir())
    traces = json.loads((out / "first_steps.json").read_text())
    traces.sort(key=lambda t: t["worker_index"])
    # Runner w is reset with seed 5 + w: its 2 sub-envs get (5 + w) * 2 + i.
    assert [t["seeds"] for t in traces] == [[12, 13], [14, 15]]
    for trace in traces:
        batch = QuadCPGVectorEnv(num_envs=2, episode_duration=1.0)
        obs, _ = batch.reset(seed=trace["seeds"])
        np.testing.assert_array_equal(obs, trace["reset_obs"])
        assert len(trace["steps"]) == rllib.TRACE_STEPS
        for step in trace["steps"]:
            actions = np.array(step["actions"])
            assert np.all(np.abs(actions) <= 1.0)  # RLlib clips to the action space
            obs, rewards, *_ = batch.step(actions)
            np.testing.assert_array_equal(obs, step["obs"])
            np.testing.assert_array_equal(rewards, step["rewards"])


def test_settings_rllib_cannot_honour_are_refused(tmp_path, capsys):
    base = ["--env", "QuadCPG-v0", "--backend", "rllib", "--out", str(tmp_path / "bad")]
    for extra, message in (
        (["--timesteps", "4096", "--num-envs", "3"], "num_envs = 3 is invalid with num_workers"),
        (["--minutes", "1"], "lr_decay = True is invalid with the rllib backend"),
        (["--timesteps", "4096", "--randomize"], "--randomize is invalid with --backend rllib"),
        (["--timesteps", "4096", "--num-workers", "-1"], "num_workers = -1 is invalid"),
        (["--timesteps", "4096", "--ppo", "use_sde=True"], "['use_sde'] is invalid with"),
        (["--timesteps", "4096", "--num-threads", "999"], "num_threads"),
    ):
        with pytest.raises(SystemExit) as exc:
            ppo.main([*base, *extra])
        assert exc.value.code == 2
        assert message in capsys.readouterr().err, extra
    assert not (tmp_path / "bad" / "config.json").exists()
