"""The README cannot rot: its Python snippets run, its commands table lists every sub-command,
and CI runs the test command it tells a new user to run."""

from __future__ import annotations

import re

import pytest
from conftest import ROOT

from robojac.cli import build_parser

README = (ROOT / "README.md").read_text()


def python_snippets() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README, flags=re.DOTALL)


@pytest.mark.parametrize("index", range(len(python_snippets())))
def test_python_snippet_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # snippets that write files write them here
    exec(compile(python_snippets()[index], f"README.md snippet {index}", "exec"), {})


def test_commands_table_lists_every_subcommand():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    table = set(re.findall(r"^\| `robojac (\w[\w-]*)", README, flags=re.MULTILINE))
    assert set(sub.choices) == table


def test_ci_runs_the_readme_test_command():
    quick_start = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    assert "scripts/test" in quick_start and "scripts/run " in quick_start
    assert "scripts/test" in (ROOT / ".ci" / "run").read_text()
