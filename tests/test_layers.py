"""The layers point one way (docs/architecture.md, "Layers"), read from the source with ``ast``.

Every import counts: module level, function-local, under ``TYPE_CHECKING``, and the string
literals given to ``importlib.import_module`` / ``importlib.util.find_spec`` / ``__import__``.
The rules:

- no ``tvc_gym`` module imports ``tvc_gym.agents`` (the repo's ``agents/`` folder, installed
  under that name), ``agents`` or ``scripts``; ``tvc_gym.agents`` itself may import the package;
- no ``tvc_gym.physics`` module imports a ``tvc_gym`` module outside ``tvc_gym.physics``;
- no import cycle among the modules of ``tvc_gym`` (``tvc_gym.agents`` included). An import
  names one module: ``from tvc_gym.physics.wind import field`` is an edge to
  ``tvc_gym.physics.wind.field``; the parent packages it initializes on the way are not edges (a
  package's ``__init__`` is a module like any other when it is named).

The checker runs on small planted packages first, so a rule that stopped firing would fail here.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STRING_IMPORTERS = {"import_module", "find_spec", "__import__"}
MODULE_STRING = re.compile(r"(tvc_gym|agents|scripts)(\.\w+)+(:[\w.]+)?")
"""A string that is a dotted module path (an entry point ``module:attr`` too): an import."""


def module_files(root: Path) -> dict[str, Path]:
    """Dotted module name -> file, for ``tvc_gym/`` and ``agents/`` (as ``tvc_gym.agents``)."""
    modules = {}
    for top, prefix in (("tvc_gym", "tvc_gym"), ("agents", "tvc_gym.agents")):
        base = root / top
        for path in sorted(base.rglob("*.py")):
            parts = list(path.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join([prefix, *parts])] = path
    return modules


def _resolve(module: str, level: int, current: str, is_package: bool) -> str:
    if level == 0:
        return module
    base = current.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join([*base, module] if module else base)


def imported_names(path: Path, current: str) -> set[str]:
    """Every dotted name ``path`` imports (see the module docstring for what counts)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(node.module or "", node.level, current, is_package)
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Call):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            if name in STRING_IMPORTERS and node.args:
                arg = node.args[0]
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    names.add(arg.value)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            if MODULE_STRING.fullmatch(node.value):  # handed to an importer elsewhere
                names.add(node.value.split(":")[0])
    return names


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the project modules it imports (names that are not modules are dropped)."""
    files = module_files(root)
    graph = {}
    for module, path in files.items():
        targets = set()
        for name in imported_names(path, module):
            if name.split(".")[0] in ("agents", "scripts") or name.startswith("tvc_gym.agents"):
                targets.add(name)  # kept for the rules even if no such module exists
            elif name in files and name != module:
                targets.add(name)
        graph[module] = targets
    return graph


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """The first two rules of the module docstring, one line per offending import."""
    problems = []
    for module, targets in sorted(graph.items()):
        in_agents = module == "tvc_gym.agents" or module.startswith("tvc_gym.agents.")
        for target in sorted(targets):
            top = target.split(".")[0]
            if not in_agents and (
                top in ("agents", "scripts")
                or target == "tvc_gym.agents"
                or target.startswith("tvc_gym.agents.")
            ):
                problems.append(f"{module} imports {target} (tvc_gym never imports agents)")
            if module.startswith("tvc_gym.physics") and not (
                target == "tvc_gym.physics" or target.startswith("tvc_gym.physics.")
            ):
                problems.append(f"{module} imports {target} (physics imports only physics)")
    return problems


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    counter = [0]

    def visit(node: str) -> None:
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on_stack.add(node)
        for succ in graph.get(node, ()):
            if succ not in graph:
                continue
            if succ not in index:
                visit(succ)
                low[node] = min(low[node], low[succ])
            elif succ in on_stack:
                low[node] = min(low[node], index[succ])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def _plant(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_checker_finds_planted_violations(tmp_path):
    root = _plant(
        tmp_path,
        {
            "tvc_gym/__init__.py": "",
            "tvc_gym/physics/__init__.py": "",
            "tvc_gym/physics/model.py": "def f():\n    from tvc_gym.config import base\n",
            "tvc_gym/physics/ok.py": "from tvc_gym.physics import model\nfrom . import model\n",
            "tvc_gym/config/__init__.py": "",
            "tvc_gym/config/base.py": "",
            "tvc_gym/evaluation.py": (
                "import importlib\nimportlib.import_module('tvc_gym.agents.pid')\n"
                "LAZY = {'lqr': 'tvc_gym.agents.lqr:LQRController'}\n"
            ),
            "tvc_gym/lazy.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
            "    import scripts.train\n",
            "tvc_gym/a.py": "from tvc_gym import b\n",
            "tvc_gym/b.py": "def g():\n    from .a import x\n",
            "agents/__init__.py": "",
            "agents/pid.py": "from tvc_gym.physics import model\nfrom . import __init__\n",
        },
    )
    graph = import_graph(root)
    assert graph["tvc_gym.physics.ok"] == {"tvc_gym.physics", "tvc_gym.physics.model"}
    problems = layer_violations(graph)
    assert problems == [
        "tvc_gym.evaluation imports tvc_gym.agents.lqr (tvc_gym never imports agents)",
        "tvc_gym.evaluation imports tvc_gym.agents.pid (tvc_gym never imports agents)",
        "tvc_gym.lazy imports scripts.train (tvc_gym never imports agents)",
        "tvc_gym.physics.model imports tvc_gym.config (physics imports only physics)",
        "tvc_gym.physics.model imports tvc_gym.config.base (physics imports only physics)",
    ]
    assert cycles(graph) == [["tvc_gym.a", "tvc_gym.b"]]


@pytest.fixture(scope="module")
def graph():
    return import_graph(ROOT)


def test_layers_point_one_way(graph):
    assert layer_violations(graph) == []


def test_no_import_cycles(graph):
    assert cycles(graph) == []


def test_pyproject_lists_every_package():
    """The packages list is explicit (package-dir mapping): it must name every package folder."""
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(project["packages"])
    found = {name for name, path in module_files(ROOT).items() if path.name == "__init__.py"}
    found.add("tvc_gym.configs")
    assert listed == found
    assert project["package-dir"] == {
        "tvc_gym": "tvc_gym",
        "tvc_gym.agents": "agents",
        "tvc_gym.configs": "configs",
    }


@pytest.mark.parametrize("name", ["agents", "configs"])
def test_mapped_folders_have_one_import_name(name):
    """``agents/`` and ``configs/`` are ``tvc_gym.agents`` / ``tvc_gym.configs`` only."""
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "-c", f"import {name}"], cwd=ROOT, capture_output=True, text=True
    )
    assert run.returncode != 0
    assert f"this package is tvc_gym.{name}" in run.stderr
