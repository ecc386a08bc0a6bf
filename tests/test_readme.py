"""Every code block of README.md is checked: the ```python blocks run as written; the ```bash
blocks parse (`bash -n`) and every module, script, path and pip extra they name exists; the
paths of the layout block and the modules of the entry-point table exist. Long jobs (the
thesis reproduction, the test suite) are not run here: they have their own tests."""

import importlib.util
import re
import shlex
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"^```(\w*)\n(.*?)^```", README, flags=re.S | re.M)
PYTHON = [code for lang, code in BLOCKS if lang == "python"]
BASH = [code for lang, code in BLOCKS if lang == "bash"]
PLAIN = [code for lang, code in BLOCKS if lang == ""]


def test_the_readme_has_the_blocks_this_file_checks():
    assert PYTHON and BASH and PLAIN
    assert {lang for lang, _ in BLOCKS} <= {"python", "bash", ""}


@pytest.mark.parametrize("code", PYTHON, ids=[f"python{i}" for i in range(len(PYTHON))])
def test_python_block_runs(code):
    exec(compile(code, "README.md", "exec"), {"__name__": "readme"})


def extras():
    """Names of the pip extras in pyproject.toml (tomllib is not in Python 3.10)."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    section = text.split("[project.optional-dependencies]")[1].split("\n[")[0]
    return set(re.findall(r"^([\w-]+) = \[", section, flags=re.M))


def check_command(words):
    """The module, script or pip extra a README command names exists."""
    if words[:2] == ["python", "-m"]:
        assert importlib.util.find_spec(words[2]) is not None, words
    elif words[0] == "bash":
        assert (ROOT / words[1]).is_file(), words
    elif words[:2] == ["pip", "install"]:
        target = words[-1]
        assert target.startswith("."), words
        named = re.fullmatch(r"\.(?:\[(.*)\])?", target)
        assert named, words
        if named.group(1):
            assert set(named.group(1).split(",")) <= extras(), words
    else:
        pytest.fail(f"unchecked command in a README bash block: {words}")


@pytest.mark.parametrize("code", BASH, ids=[f"bash{i}" for i in range(len(BASH))])
def test_bash_block_parses_and_names_existing_things(code):
    subprocess.run(["bash", "-n"], input=code, text=True, check=True)
    for line in code.splitlines():
        line = line.split("#")[0].strip()
        for command in filter(None, (c.strip() for c in line.split("&&"))):
            check_command(shlex.split(command))


def test_layout_block_names_existing_paths():
    (layout,) = [b for b in PLAIN if "pyproject.toml" in b]
    for line in layout.splitlines():
        first = line.split()[0] if line.strip() and not line.startswith(" ") else None
        if first:
            assert (ROOT / first).exists(), first
    # The modules the layout names per folder exist there.
    # Continuation lines (indented) belong to the entry above them.
    joined = re.sub(r",\n\s+", ", ", layout)
    folders = re.findall(r"^(rust/src/\w+/)\s+(.*)$", joined, flags=re.M)
    assert len(folders) == 5
    for folder, names in folders:
        for item in re.sub(r"\([^)]*\)", "", names).split(","):
            name = item.split()[0]
            assert list((ROOT / folder).glob(f"{name}*")), (folder, name)


def test_entry_point_table_names_existing_modules_and_files():
    commands = re.findall(r"^\| `((?:python|cargo) [^`]+)`", README, flags=re.M)
    assert len(commands) >= 5
    for command in commands:
        words = command.split()
        if words[:2] == ["python", "-m"]:
            assert importlib.util.find_spec(words[2]) is not None, command
        elif words[0] == "python":
            assert (ROOT / words[1]).is_file(), command
        elif words[:2] == ["cargo", "bench"]:
            for bench in re.findall(r"(\w+)", command.split("--bench")[1]):
                assert (ROOT / "rust" / "benches" / f"{bench}.rs").is_file(), bench
