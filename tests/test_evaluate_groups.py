"""``evaluate_groups``: several ``evaluate`` calls as one native batch, bit for bit, and its
refusals."""

import numpy as np
import pytest

from quadgait_env import evaluate, evaluate_groups

_GROUPS = [
    dict(
        params=[[0.06, 1.0], [0.04, 1.5]],
        seed=[3, 3],
        decision_interval=0.4,
        episode_duration=0.8,
        target_velocity=0.2,
    ),
    dict(
        params=np.zeros((5, 2)),
        seed=11,
        normalized=True,
        episode_duration=0.5,
        fitness="energy",
        target_velocity=0.35,
    ),
    dict(
        params=[[0.07, 1.1]],
        seed=[0],
        episode_duration=0.25,
        virtual_aid=False,
        fitness="energy",
        servo_gain_scale=0.8,
    ),
]


@pytest.mark.parametrize("num_threads", [1, 2])
def test_groups_together_give_each_groups_bits(num_threads):
    together = evaluate_groups(_GROUPS, num_threads=num_threads)
    assert len(together) == len(_GROUPS)
    for (fit, infos), group in zip(together, _GROUPS, strict=True):
        fit_alone, infos_alone = evaluate(**group, num_threads=1)
        assert fit.tobytes() == fit_alone.tobytes()
        assert infos == infos_alone
    # The groups differ in window and length: the summaries say so.
    assert [infos[0]["simulated_time"] for _, infos in together] == pytest.approx([0.8, 0.5, 0.25])


def test_no_groups_give_no_results():
    assert evaluate_groups([]) == []


@pytest.mark.parametrize(
    ("groups", "message"),
    [
        ([{"seed": 0}], r"groups\[0\] is invalid: expected a dict .* 'params'"),
        ([[[0.05, 1.0]]], r"groups\[0\] is invalid"),
        (
            [_GROUPS[0], {"params": [[0.05, 1.0]], "num_threads": 2}],
            r"groups\[1\] sets num_threads",
        ),
        ([_GROUPS[0], {"params": [[0.05, np.nan]]}], r"groups\[1\]: params contain NaN"),
        ([{"params": [[0.5, 1.0]]}], r"groups\[0\]: params\[0, 0\] = 0.5 is out of range"),
        ([{"params": [[0.05, 1.0]], "gait": "gallop"}], r"groups\[0\]: .*gait"),
    ],
)
def test_bad_groups_are_refused_by_index(groups, message):
    with pytest.raises(ValueError, match=message):
        evaluate_groups(groups)


def test_num_threads_is_checked():
    with pytest.raises(
        ValueError, match=r"num_threads = -1 is invalid: expected an integer in \[0, 256\]"
    ):
        evaluate_groups(_GROUPS[:1], num_threads=-1)
