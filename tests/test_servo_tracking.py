"""``python -m training.servo_tracking``: the toe tracking error study, end to end (short runs)."""

import csv

import pytest

from training import servo_tracking


def test_writes_the_table_with_the_criterion_first(tmp_path):
    assert servo_tracking.main(["--out", str(tmp_path), "--duration", "6"]) == 0
    with open(tmp_path / "servo_tracking.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["gait"], float(r["servo_gain_scale"])) for r in rows] == [
        (g, s) for g in servo_tracking.GAITS for s in servo_tracking.SCALES
    ]
    for r in rows:
        # Errors are distances in m (toes within a leg's reach, < 1 m), mean ≤ max.
        assert 0.0 <= float(r["mean_toe_error_m"]) <= float(r["max_toe_error_m"]) < 1.0
    md = (tmp_path / "servo_tracking.md").read_text()
    assert md.startswith("Criteria (stated before the numbers)")
    assert md.index("Criteria") < md.index("| gait |") < md.index("- C1 at")


def test_refuses_a_window_shorter_than_the_steady_state_start(tmp_path, capsys):
    with pytest.raises(SystemExit):
        servo_tracking.main(["--out", str(tmp_path), "--duration", "5"])
    assert "--duration" in capsys.readouterr().err


def test_refuses_a_bad_out_before_any_run(tmp_path, capsys, monkeypatch):
    def no_run(*args, **kwargs):
        raise AssertionError("a run started although --out cannot be written")

    monkeypatch.setattr(servo_tracking, "measure", no_run)
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(SystemExit) as exc:
        servo_tracking.main(["--out", str(f)])
    assert exc.value.code == 2
    assert "--out" in capsys.readouterr().err


def test_help_shows_the_defaults(capsys):
    with pytest.raises(SystemExit):
        servo_tracking.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "extra" in text and "default: 20.0" in text
