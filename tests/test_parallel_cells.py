"""The thesis reproduction's GA cells run side by side in threads (``training.cells``) and the
configuration check that ``evaluate`` remembers (``quadgait_env.evaluation``): the same bits as
one at a time, every requested episode simulated without the cache."""

import warnings

import numpy as np
import pytest

from quadgait_env import evaluate
from quadgait_env.envs.quadtrot import make_config
from quadgait_env.evaluation import checked_config
from quadgait_env.experiment import ExperimentOptions
from quadgait_env.ga import GAConfig
from training.cells import run_cells

#: Timings differ between runs; everything else in a cell record must not.
TIMINGS = ("wall_seconds", "simulation_wall_seconds")


def _cells(out, workers, use_cache):
    options = ExperimentOptions(window="fixed", fixed_window=0.5)
    cells = run_cells(
        out,
        (0.1, 0.3),
        GAConfig(population=8, generations=3),
        seed=2,
        options=options,
        progress=False,
        use_cache=use_cache,
        workers=workers,
    )
    return {k: {f: v for f, v in c.items() if f not in TIMINGS} for k, c in cells.items()}


def test_cells_in_threads_give_the_bits_of_one_at_a_time(tmp_path):
    alone = _cells(tmp_path / "a", workers=1, use_cache=False)
    side_by_side = _cells(tmp_path / "b", workers=4, use_cache=False)
    assert list(side_by_side) == list(alone)  # FITNESSES x velocities order
    assert side_by_side == alone
    for cell in alone.values():
        # --no-cache: every requested episode is simulated, repeats within a generation too.
        assert cell["episodes_simulated"] == cell["episodes_requested"] == 3 * 8
    cached = _cells(tmp_path / "c", workers=4, use_cache=True)
    for key, cell in cached.items():
        assert cell["history"] == alone[key]["history"]
        assert cell["episodes_simulated"] < cell["episodes_requested"]


def test_bad_worker_count_is_refused(tmp_path):
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="workers"):
            run_cells(tmp_path, (0.3,), GAConfig(), 0, ExperimentOptions(), workers=bad)


def test_checked_config_is_make_config_and_refusals_repeat():
    kwargs = {"target_velocity": 0.2, "fitness": "energy", "episode_duration": 1.0}
    assert checked_config(kwargs) == make_config(**kwargs)
    first = checked_config(kwargs)
    first["fitness"] = "changed"  # a copy: the remembered one is not touched
    assert checked_config(kwargs)["fitness"] == "energy"
    for _ in range(2):
        with pytest.raises(ValueError, match="episode_duration"):
            checked_config({"episode_duration": -1.0})
    # The warning of balance without the aid is given every time (not remembered).
    for _ in range(2):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            evaluate(
                np.array([[0.05, 1.0]]),
                fitness="balance",
                virtual_aid=False,
                episode_duration=0.01,
                decision_interval=0.01,
            )
        assert any("f_B" in str(w.message) for w in caught)
