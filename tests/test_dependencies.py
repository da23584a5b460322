"""What a plain ``pip install robojac`` brings is enough for every command (issue 12, item 10).

The README's main job, ``robojac report ROBOT -o DIR``, draws its plots with matplotlib; when
matplotlib was an extra, a plain install ended in a ``ModuleNotFoundError`` traceback. These
tests read the package's own imports and its declared dependencies, so a new third-party import
that is not a core dependency (and not one of the guarded optional ones) fails here.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python 3.11+

ROOT = Path(__file__).resolve().parent.parent

# distribution name (pyproject) -> the module it installs
_MODULE_OF = {
    "pin": "pinocchio",
    "example-robot-data": "example_robot_data",
    "example-robot-data-loaders": "example_robot_data",
    "yourdfpy": "yourdfpy",
    "numpy": "numpy",
    "meshcat": "meshcat",
    "xacro": "xacro",
    "matplotlib": "matplotlib",
}
# optional modules robojac may import, each only where a missing one is handled: hppfcl (the
# name of coal before Pinocchio 3), pytest (robojac's pytest plugin, which only pytest itself
# loads), mujoco (the MJCF audit's third implementation, mj_jac, when installed)
_OPTIONAL = {"hppfcl", "pytest", "mujoco"}


def _project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def _dist_name(requirement: str) -> str:
    return re.split(r"[<>=!~\[; ]", requirement, maxsplit=1)[0].strip().lower()


def _imported_modules() -> dict[str, list[str]]:
    """Top-level module -> the robojac files that import it."""
    found: dict[str, list[str]] = {}
    for path in sorted((ROOT / "robojac").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                found.setdefault(top, []).append(path.relative_to(ROOT).as_posix())
    return found


def test_matplotlib_is_a_core_dependency_and_the_plot_extra_is_gone():
    project = _project()
    core = {_dist_name(r) for r in project["dependencies"]}
    assert "matplotlib" in core
    assert "plot" not in project.get("optional-dependencies", {})


def _installed_closure(dists: set[str]) -> set[str]:
    """``dists`` and every distribution they require, transitively (installed metadata)."""
    import importlib.metadata as md

    seen: set[str] = set()
    todo = list(dists)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        try:
            requires = md.requires(name) or []
        except md.PackageNotFoundError:
            continue
        todo += [_dist_name(r) for r in requires if "extra ==" not in r]
    return seen


def test_every_third_party_import_is_a_core_dependency_or_a_guarded_optional_one():
    import importlib.metadata as md

    dists = _installed_closure({_dist_name(r) for r in _project()["dependencies"]})
    module_dists = md.packages_distributions()
    core = {_MODULE_OF.get(d, d.replace("-", "_")) for d in dists}
    core |= {m for m, owners in module_dists.items() if {o.lower() for o in owners} & dists}
    third_party = {
        module: files
        for module, files in _imported_modules().items()
        if module not in sys.stdlib_module_names and module != "robojac"
    }
    unknown = {m: f for m, f in third_party.items() if m not in core and m not in _OPTIONAL}
    assert not unknown, f"imports that a plain install does not bring: {unknown}"


def test_setup_script_installs_no_extra_by_default():
    setup = (ROOT / "scripts" / "_setup.sh").read_text(encoding="utf-8")
    assert 'EXTRAS="${ROBOJAC_EXTRAS:-}"' in setup
    assert "plot" not in setup
