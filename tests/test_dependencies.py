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


def test_setup_script_remakes_a_venv_left_without_pip(tmp_path):
    """A venv whose creation failed (Debian without python3-venv) or was interrupted has
    bin/python but no pip; scripts/run used to keep it and die on `No module named pip` at
    every run. A stand-in Python (shell stubs, nothing installed) shows which branch runs."""
    import os
    import shutil
    import subprocess

    root = tmp_path / "proj"
    (root / "scripts").mkdir(parents=True)
    for name in ("_setup.sh", "run"):
        shutil.copy2(ROOT / "scripts" / name, root / "scripts" / name)
    (root / "pyproject.toml").write_text("[project]\nname = 'probe'\n")
    log = tmp_path / "log"
    stub_python = (  # fails on `-m pip` unless pip sits beside it, as a real venv's python
        "#!/bin/sh\n"
        f'echo "python $*" >> {log}\n'
        'case "$*" in *"-m pip"*) [ -x "$(dirname "$0")/pip" ] || exit 1;; esac\n'
    )
    fake = tmp_path / "python3"  # `python3 -m venv --clear DIR`: a venv with pip
    fake.write_text(
        "#!/bin/sh\n"
        f'echo "venv $*" >> {log}\n'
        'for d; do :; done\nmkdir -p "$d/bin"\n'
        f"cat > \"$d/bin/python\" <<'X'\n{stub_python}X\n"
        'printf "#!/bin/sh\\n" > "$d/bin/pip"\n'
        'printf "#!/bin/sh\\necho robojac-stub \\"\\$@\\"\\n" > "$d/bin/robojac"\n'
        'chmod +x "$d/bin/python" "$d/bin/pip" "$d/bin/robojac"\n'
    )
    fake.chmod(0o755)
    broken = root / ".venv" / "bin"
    broken.mkdir(parents=True)
    (broken / "python").write_text(stub_python)
    (broken / "python").chmod(0o755)
    env = {**os.environ, "PYTHON": str(fake)}
    run = subprocess.run(
        [str(root / "scripts" / "run"), "list"], capture_output=True, text=True, env=env
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "robojac-stub list"
    assert f"venv -m venv --clear {root / '.venv'}" in log.read_text()
    assert (root / ".venv" / ".robojac-installed-core").exists()
