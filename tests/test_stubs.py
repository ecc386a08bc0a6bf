"""The type stub ``quadgait_env/_core.pyi`` matches the built native module ``_core``."""

import ast
import importlib.util
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

from quadgait_env import _core

STUB = Path(__file__).resolve().parents[1] / "quadgait_env" / "_core.pyi"


def _public(name: str) -> bool:
    return not name.startswith("_")


def _stub_tree() -> ast.Module:
    return ast.parse(STUB.read_text(encoding="utf-8"), filename=str(STUB))


def _top_level_names(tree: ast.Module) -> dict[str, ast.stmt]:
    """Names the stub defines at module level (functions, classes, annotated constants)."""
    names: dict[str, ast.stmt] = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            names[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = node
        elif isinstance(node, ast.Assign):
            for target in node.targets:
                if isinstance(target, ast.Name):
                    names[target.id] = node
    return names


def _stub_class(tree: ast.Module, name: str) -> ast.ClassDef:
    node = _top_level_names(tree)[name]
    assert isinstance(node, ast.ClassDef)
    return node


def _decorators(node: ast.FunctionDef) -> set[str]:
    out = set()
    for d in node.decorator_list:
        if isinstance(d, ast.Name):
            out.add(d.id)
        elif isinstance(d, ast.Attribute):
            out.add(d.attr)
    return out


def _class_members(cls: ast.ClassDef) -> dict[str, list[ast.FunctionDef]]:
    """Every def in the class body, grouped by name (a property and its setter share one)."""
    members: dict[str, list[ast.FunctionDef]] = {}
    for node in cls.body:
        if isinstance(node, ast.FunctionDef):
            members.setdefault(node.name, []).append(node)
    return members


def _stub_params(node: ast.FunctionDef) -> list[str]:
    a = node.args
    return [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs]


def test_module_names_match():
    tree = _stub_tree()
    stub = {n for n in _top_level_names(tree) if _public(n)}
    runtime = {n for n in dir(_core) if _public(n)}
    assert stub == runtime, (
        f"in the stub only: {sorted(stub - runtime)}; in _core only: {sorted(runtime - stub)}"
    )


def test_stub_all_matches_runtime_all():
    node = _top_level_names(_stub_tree())["__all__"]
    assert isinstance(node, ast.Assign)
    stub_all = ast.literal_eval(node.value)
    assert sorted(stub_all) == sorted(_core.__all__)


def test_simulator_members_match():
    cls = _stub_class(_stub_tree(), "Simulator")
    stub = _class_members(cls)
    stub_public = {n for n in stub if _public(n)}
    runtime_public = {n for n in dir(_core.Simulator) if _public(n)}
    assert stub_public == runtime_public, (
        f"in the stub only: {sorted(stub_public - runtime_public)}; "
        f"in _core only: {sorted(runtime_public - stub_public)}"
    )
    for dunder in ("__new__", "__getstate__", "__setstate__"):
        assert dunder in stub, dunder
        assert dunder in vars(_core.Simulator), dunder


def test_properties_and_methods_have_the_stub_kind():
    cls = _stub_class(_stub_tree(), "Simulator")
    sim = _core.Simulator()
    for name, defs in _class_members(cls).items():
        if not _public(name):
            continue
        runtime = inspect.getattr_static(_core.Simulator, name)
        decorators = set().union(*(_decorators(d) for d in defs))
        if "property" in decorators:
            assert inspect.isdatadescriptor(runtime), f"{name} is a property in the stub"
            value = getattr(sim, name)
            if "setter" in decorators:
                setattr(sim, name, value)
            else:
                with pytest.raises(AttributeError):
                    setattr(sim, name, value)
        else:
            assert callable(runtime) and not inspect.isdatadescriptor(runtime), name


def test_signatures_match():
    """Parameter names (and order) of every stub function and method equal the runtime ones."""
    tree = _stub_tree()
    for name, node in _top_level_names(tree).items():
        if isinstance(node, ast.FunctionDef):
            runtime = list(inspect.signature(getattr(_core, name)).parameters)
            assert _stub_params(node) == runtime, name
    cls = _stub_class(tree, "Simulator")
    for name, defs in _class_members(cls).items():
        node = defs[0]
        if name == "__new__":
            runtime = ["cls", *inspect.signature(_core.Simulator).parameters]
        elif "property" in _decorators(node):
            continue
        else:
            runtime = list(inspect.signature(getattr(_core.Simulator, name)).parameters)
        assert _stub_params(node) == runtime, name


def test_every_public_stub_entry_is_documented():
    tree = _stub_tree()
    assert ast.get_docstring(tree)
    undocumented = []
    for name, node in _top_level_names(tree).items():
        if isinstance(node, ast.FunctionDef | ast.ClassDef) and not ast.get_docstring(node):
            undocumented.append(name)
    # Constants are documented by the string literal that follows them.
    for i, node in enumerate(tree.body):
        if isinstance(node, ast.AnnAssign):
            nxt = tree.body[i + 1] if i + 1 < len(tree.body) else None
            documented = isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
            if not documented:
                undocumented.append(ast.unparse(node.target))
    cls = _stub_class(tree, "Simulator")
    for name, defs in _class_members(cls).items():
        if _public(name) and not ast.get_docstring(defs[0]):
            undocumented.append(f"Simulator.{name}")
    assert not undocumented, undocumented


def test_mypy_stubtest(tmp_path):
    if importlib.util.find_spec("mypy") is None:
        pytest.skip("mypy is not installed (pip install mypy)")
    # Run outside the work tree: mypy leaves a .mypy_cache in its working directory.
    # The stub imports only typing and numpy, but mypy also analyses the parent package's
    # __init__ and everything it imports (gymnasium, the envs, ...): ~60 s of the suite. Not
    # following those imports leaves what is compared for _core unchanged (7 s).
    config = tmp_path / "mypy.ini"
    config.write_text(
        "[mypy]\n\n[mypy-gymnasium.*,matplotlib.*,torch.*,stable_baselines3.*,ray.*,tqdm.*,"
        "cma.*,scipy.*,pandas.*,quadgait_env.envs.*,quadgait_env.evaluation]\n"
        "follow_imports = skip\n"
    )
    result = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "quadgait_env._core", "--mypy-config-file", config],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
