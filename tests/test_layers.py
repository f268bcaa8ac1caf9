"""The package layering of docs/design.md, checked from the import graph (function-level imports included).

The contracts live in pyproject.toml ([tool.importlinter]); `make test` also runs `lint-imports`.
A contract that cannot fail proves nothing, so the same checker is shown to catch a cycle in a
throw-away package first.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _lint_imports(cwd: Path, config: Path | None = None) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("lint-imports")
    cmd = [str(exe), "--no-cache"] + ([str(config)] if config else [])
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env={"PYTHONPATH": str(cwd), "PATH": ""})


def test_the_layer_check_fails_on_a_function_level_cycle(tmp_path):
    pkg = tmp_path / "layered"
    (pkg / "low").mkdir(parents=True)
    (pkg / "high").mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "high" / "__init__.py").write_text("from ..low import thing\n")
    (pkg / "low" / "__init__.py").write_text(
        textwrap.dedent(
            """
            thing = 1

            def late():
                from ..high import thing  # an upward import hidden in a function
                return thing
            """
        )
    )
    cfg = tmp_path / "contracts.toml"
    cfg.write_text(
        textwrap.dedent(
            """
            [tool.importlinter]
            root_package = "layered"

            [[tool.importlinter.contracts]]
            name = "downward only"
            type = "layers"
            layers = ["layered.high", "layered.low"]
            """
        )
    )
    res = _lint_imports(tmp_path, cfg)
    assert res.returncode != 0, res.stdout
    assert "BROKEN" in res.stdout and "layered.low -> layered.high" in res.stdout


def test_parasafe_packages_import_downward_only_and_the_real_time_core_never_loads_mujoco():
    res = _lint_imports(ROOT / "src", ROOT / "pyproject.toml")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "7 kept, 0 broken" in res.stdout


@pytest.mark.parametrize(
    "packages", [("parasafe.model", "parasafe.contact", "parasafe.control"), ("parasafe.bridge.control",)]
)
def test_importing_the_real_time_packages_loads_no_mujoco(packages):
    """In a fresh interpreter: what runs on the robot's real-time computer never loads MuJoCo
    (nor the learning and plotting stacks)."""
    code = "; ".join(
        [f"import {p}" for p in packages]
        + [
            "import sys",
            "import parasafe.control.controller, parasafe.contact.fnn, parasafe.control.planner",
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('mujoco', 'sklearn', 'matplotlib'))",
            "print(bad)",
        ]
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


def test_importing_every_module_chooses_no_matplotlib_backend():
    """Figures are Figure objects saved where they are written: importing any parasafe module (the
    CLI included) neither imports pyplot nor sets the backend, so a user's own choice stands."""
    code = "\n".join(
        [
            "import importlib, pkgutil, sys",
            "import matplotlib",
            "before = dict.__getitem__(matplotlib.rcParams, 'backend')",
            "import parasafe",
            "for m in pkgutil.walk_packages(parasafe.__path__, 'parasafe.'):",
            "    importlib.import_module(m.name)",
            "print('matplotlib.pyplot' in sys.modules, dict.__getitem__(matplotlib.rcParams, 'backend') == before)",
        ]
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["False", "True"]


def test_no_module_uses_pyplot_or_chooses_a_backend_when_it_writes_a_figure():
    """The import test above cannot see a function that, once called, imports pyplot or sets the
    backend (a study's figure did both): the source is read for either, function bodies included."""
    import ast

    found = []
    for path in sorted((ROOT / "src" / "parasafe").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, (ast.Import, ast.ImportFrom)) else []
            module = node.module if isinstance(node, ast.ImportFrom) else None
            if (
                "matplotlib.pyplot" in names
                or module == "matplotlib.pyplot"
                or (module == "matplotlib" and "pyplot" in names)
            ):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} imports pyplot")
            call = node.func if isinstance(node, ast.Call) else None
            if isinstance(call, ast.Attribute) and call.attr == "use" and getattr(call.value, "id", "") == "matplotlib":
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} calls matplotlib.use")
    assert found == []


def test_every_study_module_has_its_place_in_the_studies_contract():
    """A study module the layers contract does not name is checked by nothing: a sibling import
    (a circle) through it would pass. Every module of parasafe.studies is in one of its layers."""
    import tomllib

    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
    (studies,) = [c for c in contracts if c.get("containers") == ["parasafe.studies"]]
    named = {m.strip() for layer in studies["layers"] for m in layer.split("|")}
    modules = {p.stem for p in (ROOT / "src" / "parasafe" / "studies").glob("*.py")} - {"__init__"}
    assert modules == named
