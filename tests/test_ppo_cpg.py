"""PPO on ``QuadCPG-v0`` (``quadgait_env.ppo_cpg``): the CLI (through ``python -m
quadgait_env.ppo --env QuadCPG-v0``) trains, checkpoints, resumes, saves, loads and evaluates;
the same seed gives the same policy; the randomised batch is its native parts side by side;
bad arguments are refused with the bound. A few hundred control steps of 1 s episodes."""

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from quadgait_env import ppo, ppo_cpg  # noqa: E402
from quadgait_env.envs.sb3 import make_vec_env  # noqa: E402

#: Two sub-envs, rollouts of 2 x 64 = 128 control steps, one epoch; 1 s (50-step) episodes.
SMALL = ["--num-envs", "2", "--ppo", "n_steps=64", "batch_size=64", "n_epochs=1"]
SHORT = ["episode_duration=1.0"]


def run(out, *args):
    return ppo.main(["--env", "QuadCPG-v0", "--out", str(out), *args])


def test_cli_trains_checkpoints_resumes_loads_and_evaluates(tmp_path, capsys):
    out = tmp_path / "run"
    common = [*SMALL, "--eval-minutes", "0", "--eval-episodes", "2", "--final-episodes", "3"]
    assert run(out, "--timesteps", "128", *common, *SHORT) == 0
    first = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert first["timesteps"] == 128 and first["episodes"] >= 2  # 64 steps per sub-env
    for name in ("policy.zip", "vecnormalize.pkl", "config.json", "curve.csv", "evaluation.json"):
        assert (out / name).is_file(), name
    assert any((out / "tensorboard").iterdir())
    latest = json.loads((out / "checkpoints" / "latest.json").read_text())["checkpoint"]
    assert int(latest) == 128
    # Resume: settings from config.json, the budget is the new total.
    resume = ["--resume", "--final-episodes", "3", "--checkpoint-minutes", "0"]
    assert run(out, "--timesteps", "384", *resume) == 0
    second = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert second["timesteps"] == 384 and second["episodes"] >= first["episodes"] + 4
    assert second["wall_seconds"] > first["wall_seconds"]
    curve = (out / "curve.csv").read_text().splitlines()
    steps = [int(line.split(",")[1]) for line in curve[1:]]
    assert steps == [0, 128, 256, 384]  # one row per rollout start, and the end
    # A checkpoint per rollout start after the resume; only the newest two are kept.
    kept = sorted(p.name for p in (out / "checkpoints").iterdir() if p.name.isdigit())
    assert [int(k) for k in kept] == [256, 384]
    # Load, act within the bounds, evaluate deterministically.
    policy = ppo_cpg.load_policy(out)
    assert policy.env_kwargs == {"episode_duration": 1.0}
    obs = np.random.default_rng(0).normal(size=(5, policy.model.observation_space.shape[0]))
    actions = policy(obs)
    assert actions.shape == (5, 12) and np.all(np.abs(actions) <= 1.0)
    np.testing.assert_array_equal(policy(obs[2]), policy(obs[2:3])[0])
    ev = ppo_cpg.evaluate(policy, episodes=3)
    assert ev == json.loads((out / "evaluation.json").read_text())
    per = ev["episodes"]
    assert len(per["abs_error"]) == 3 and all(t <= 1.0 + 1e-9 for t in per["episode_time"])
    assert all(0.1 <= v <= 0.5 for v in per["command_velocity"])  # the default range
    np.testing.assert_allclose(
        per["abs_error"],
        np.abs(np.array(per["episode_mean_velocity"]) - per["command_velocity"]),
    )
    assert ev["walks"] == (
        ev["falls"] == 0 and ev["median_abs_error"] <= ppo_cpg.CRITERION["max_median_abs_error"]
    )
    # The --evaluate command line gives the same numbers.
    args = ["--env", "QuadCPG-v0", "--evaluate", str(out), "--episodes", "3"]
    assert ppo.main([*args, "--json", str(tmp_path / "ev.json")]) == 0
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert printed == {k: v for k, v in ev.items() if k != "episodes"}
    assert json.loads((tmp_path / "ev.json").read_text())["episodes"] == ev["episodes"]
    # A checkpoint loads as a policy too.
    assert ppo_cpg.load_policy(out / "checkpoints" / kept[0]).config["seed"] == 0


def test_same_seed_same_policy(tmp_path):
    kw = {"episode_duration": 1.0, "final_episodes": 0, "eval_episodes": 0}
    settings = {"n_steps": 64, "batch_size": 64, "n_epochs": 1}
    params = []
    for name in ("a", "b"):
        ppo_cpg.train(tmp_path / name, timesteps=128, num_envs=2, ppo_kwargs=settings, **kw)
        model = ppo_cpg.load_policy(tmp_path / name).model
        params.append([p.detach().numpy().copy() for p in model.policy.parameters()])
    for a, b in zip(*params, strict=True):
        np.testing.assert_array_equal(a, b)


def test_lr_decay_reaches_zero_at_the_end_of_the_budget(tmp_path):
    assert ppo_cpg.PPO_DEFAULTS["lr_decay"] is True
    settings = {"n_steps": 64, "batch_size": 64, "n_epochs": 1}
    kw = {"episode_duration": 1.0, "final_episodes": 0, "eval_episodes": 0}
    ppo_cpg.train(tmp_path / "run", timesteps=256, num_envs=2, ppo_kwargs=settings, **kw)
    model = ppo_cpg.load_policy(tmp_path / "run").model
    assert isinstance(model.learning_rate, ppo_cpg.BudgetDecay)
    assert model.learning_rate.lr0 == 1e-3 and model.learning_rate.fraction == 0.0
    assert model.lr_schedule(1.0) == 0.0


def test_randomized_batch_is_its_native_parts_side_by_side():
    parts = ppo_cpg.randomized_parts(16, seed=2)
    assert [c for _, c, _ in parts] == [4, 3, 3, 3, 3]
    assert [c for _, c, _ in ppo_cpg.randomized_parts(5, seed=0)] == [1] * 5
    rough = [kw["terrain_seed"] for _, _, kw in parts if kw.get("terrain") == "rough"]
    assert rough == [900_021, 900_022]
    mixed = ppo_cpg.make_training_env(5, seed=0, randomize=True, episode_duration=1.0)
    singles = [
        make_vec_env(c, env_id="QuadCPG-v0", **{**kw, "episode_duration": 1.0})
        for _, c, kw in ppo_cpg.randomized_parts(5, seed=0)
    ]
    mixed.seed(7)
    obs = mixed.reset()
    for k, single in enumerate(singles):
        single.seed(7 + k)
        np.testing.assert_array_equal(obs[k], single.reset()[0])
    rng = np.random.default_rng(1)
    for _ in range(60):  # past the 50-step episode end: the same-step resets line up too
        actions = rng.uniform(-1, 1, (5, 12)).astype(np.float32)
        obs, rewards, dones, infos = mixed.step(actions)
        for k, single in enumerate(singles):
            s_obs, s_rew, s_done, s_info = single.step(actions[k : k + 1])
            np.testing.assert_array_equal(obs[k], s_obs[0])
            assert rewards[k] == s_rew[0] and dones[k] == s_done[0]
            assert infos[k]["x_velocity"] == s_info[0]["x_velocity"]
    assert mixed.env_is_wrapped(object) == [False] * 5


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--timesteps", "100", *SMALL], "timesteps = 100 is invalid: expected an integer >= 128"),
        (["--minutes", "0", *SMALL], "minutes = 0.0 is invalid: expected 0 < minutes <= 1440"),
        (["--timesteps", "128", "--minutes", "1"], "not allowed with argument"),
        (["--timesteps", "128", "--resume"], "resume = True is invalid"),
        (["--timesteps", "512", "--num-envs", "3", "--randomize"], "num_envs = 3 is invalid"),
        (["--timesteps", "128", "--num-envs", "0"], "num_envs = 0 is invalid"),
        (["--timesteps", "4096", "--ppo", "lr=1"], "ppo_kwargs = ['lr'] is invalid"),
        (["--timesteps", "4096", "--ppo", "gamma=1.5"], "gamma = 1.5 is invalid"),
        (["--timesteps", "4096", "episode_duration"], "keyword = 'episode_duration' is invalid"),
        (["--timesteps", "4096", "control_frequency=-1"], "control_frequency"),
    ],
)
def test_bad_arguments_are_refused_with_the_bound(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        run(tmp_path / "bad", *args)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "bad" / "config.json").exists()


def test_a_finished_run_is_not_overwritten_and_resume_keeps_its_settings(tmp_path, capsys):
    out = tmp_path / "run"
    args = [*SMALL, "--eval-episodes", "0", "--final-episodes", "0", *SHORT]
    assert run(out, "--timesteps", "128", *args) == 0
    for extra, message in (
        ([], "holds a run"),
        (["--resume", "--seed", "1"], "seed = 1 is invalid: the run being resumed has 0"),
        (["--resume", "episode_duration=2.0"], "env_kwargs = "),
        (["--resume"], "timesteps = 128 is invalid: expected an integer >= 129"),
    ):
        with pytest.raises(SystemExit):
            run(out, "--timesteps", "128", *extra)
        assert message in capsys.readouterr().err
