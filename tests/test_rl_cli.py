"""The RL command line's help pages: the common page points at each env's, each env's page
lists every option its parser has (``--evaluate`` and the RLlib backend's for QuadCPG-v0),
``--help-all`` prints both, and a bad ``--torch-threads`` is refused with the range."""

import subprocess
import sys

import pytest

pytest.importorskip("stable_baselines3")

from quadgait_env.rl import __main__ as rl_main  # noqa: E402
from quadgait_env.rl import quadcpg, quadtrot  # noqa: E402


def options(parser):
    return {s for a in parser._actions for s in a.option_strings if s.startswith("--")}


def help_text(capsys, *argv):
    with pytest.raises(SystemExit) as exc:
        code = rl_main.main(list(argv))
        raise SystemExit(code)
    assert exc.value.code == 0
    return capsys.readouterr().out


def test_the_common_page_points_at_each_env_page(capsys):
    out = " ".join(help_text(capsys, "--help").split())
    for text in ("--env QuadTrot-v0 --help", "--env QuadCPG-v0 --help", "--help-all"):
        assert text in out, text
    # The common options only: each env's own are on its page.
    assert "--torch-threads" in out and "--velocity" not in out and "--ray-address" not in out


@pytest.mark.parametrize(("env", "module"), [("QuadTrot-v0", quadtrot), ("QuadCPG-v0", quadcpg)])
def test_each_env_page_lists_every_option(capsys, env, module):
    out = help_text(capsys, "--env", env, "--help")
    expected = options(module.parser())
    assert {"--env", "--torch-threads"} <= expected
    if env == "QuadCPG-v0":
        assert {"--evaluate", "--backend", "--ray-address", "--num-workers"} <= expected
    for option in expected:
        assert option in out, option


def test_help_all_prints_both_pages(capsys):
    out = help_text(capsys, "--help-all")
    for option in options(quadtrot.parser()) | options(quadcpg.parser()):
        assert option in out, option
    assert out.count("usage:") == 3


def test_the_module_aliases_show_the_same_pages():
    out = subprocess.run(
        [sys.executable, "-m", "quadgait_env.ppo_cpg", "--help"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "python -m quadgait_env.rl --env QuadCPG-v0" in out and "--evaluate" in out


@pytest.mark.parametrize("env", ["QuadTrot-v0", "QuadCPG-v0"])
@pytest.mark.parametrize("value", ["0", "x", "257"])
def test_bad_torch_threads_are_refused_with_the_range(capsys, env, value):
    with pytest.raises(SystemExit) as exc:
        rl_main.main(["--env", env, "--torch-threads", value, "--out", "unused"])
    assert exc.value.code == 2
    assert f"--torch-threads: {value!r} is invalid: expected an integer in [1, 256]" in (
        capsys.readouterr().err
    )
