"""Result files (quadgait_env.results) and the CLIs' output paths: atomic writes get the
umask's mode (0644, not mkstemp's 0600), and bad --out/--json paths fail before any work."""

import os
import stat

import pytest

from quadgait_env import results


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_write_atomic_respects_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        results.write_atomic(tmp_path / "a" / "x.csv", "1,2\n")
        assert mode(tmp_path / "a" / "x.csv") == 0o644
        os.umask(0o077)
        results.write_atomic(tmp_path / "y.md", "text")
        assert mode(tmp_path / "y.md") == 0o600
    finally:
        os.umask(old)
    assert (tmp_path / "a" / "x.csv").read_text() == "1,2\n"
    assert not [p for p in tmp_path.rglob(".*")]  # no temporary file left behind


@pytest.mark.parametrize("bad", ["", "   "])
def test_empty_out_is_refused(bad):
    with pytest.raises(ValueError, match="--out"):
        results.check_out_dir(bad)


def test_out_that_is_a_file_or_under_a_file_is_refused(tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(ValueError, match="is a file"):
        results.check_out_dir(f)
    with pytest.raises(ValueError, match="parent"):
        results.check_out_dir(f / "sub")


def test_unwritable_out_is_refused():
    # /proc refuses new entries even to root (chmod-based tests would pass as root).
    with pytest.raises(ValueError, match="--out"):
        results.check_out_dir("/proc/quadgait-test-out")
    with pytest.raises(ValueError, match="--json"):
        results.check_out_file("/proc/quadgait-test.json")


def test_json_to_a_folder_or_missing_folder_is_refused(tmp_path):
    with pytest.raises(ValueError, match="is a folder"):
        results.check_out_file(tmp_path)
    with pytest.raises(ValueError, match="does not exist"):
        results.check_out_file(tmp_path / "nope" / "r.json")


def test_tuning_json_path_is_checked_before_the_ga_runs(monkeypatch, capsys):
    from quadgait_env import tuning

    def no_ga(*args, **kwargs):
        raise AssertionError("the GA ran although --json cannot be written")

    monkeypatch.setattr(tuning, "tune", no_ga)
    with pytest.raises(SystemExit) as exc:
        tuning.main(["--velocity", "0.3", "--json", "/proc/nope/r.json"])
    assert exc.value.code == 2
    assert "--json" in capsys.readouterr().err


@pytest.mark.parametrize("module", ["reproduce_thesis", "sensitivity", "benchmark"])
def test_training_clis_refuse_bad_out_before_work(module, tmp_path, capsys):
    import importlib

    cli = importlib.import_module(f"training.{module}")
    f = tmp_path / "file"
    f.write_text("")
    for bad in ("", str(f), "/proc/quadgait-out"):
        with pytest.raises(SystemExit) as exc:
            cli.main(["--out", bad, "--quick", "--no-progress"])
        assert exc.value.code == 2
        assert "--out" in capsys.readouterr().err


def test_generations_zero_is_refused(tmp_path, capsys):
    from training import reproduce_thesis

    with pytest.raises(SystemExit) as exc:
        reproduce_thesis.main(["--out", str(tmp_path), "--generations", "0", "--no-progress"])
    assert exc.value.code == 2
    assert ">= 1" in capsys.readouterr().err
    assert not (tmp_path / "cells").exists()


@pytest.mark.parametrize(
    "module",
    [
        "quadgait_env.tuning",
        "training.reproduce_thesis",
        "training.sensitivity",
        "training.benchmark",
        "training.chapter4",
        "training.demo",
    ],
)
def test_help_names_the_extra_and_shows_defaults(module, capsys):
    import importlib

    cli = importlib.import_module(module)
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "extra" in text
    assert "default" in text.lower()
