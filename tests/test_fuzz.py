"""Seeded fuzzing of the loader: nothing but a robojac error leaves robojac (issue 12, item 2).

Mutants of the bundled robots, of the test data's continuous-joint and mimic-joint robots and of
real arms from example-robot-data: attributes deleted or set to ``nan``, ``inf``, ``1e400``,
``abc`` or empty; elements dropped or duplicated; link names swapped; undeclared namespace
prefixes; a byte-order mark, CRLF line ends, non-ASCII comments; truncation at a random byte; a
small ``<!DOCTYPE>`` with entities. Each mutant is written to a file and must

- load, or raise a :class:`RobojacError` whose message names the file;
- finish within a few seconds (a SIGALRM guard per case, and a faulthandler watchdog that ends
  the run with a traceback should C++ code hang where no signal is delivered);
- make ``robojac check FILE`` exit 0 exactly when ``load`` succeeded, and ``robojac inspect
  FILE`` exit 0 or 1 (never raise);
- given as a string instead of a file, load or fail alike.

The default suite runs a few hundred cases; the ``slow`` part runs more seeds of the bigger
robots.
"""

from __future__ import annotations

import contextlib
import faulthandler
import io
import random
import re
import signal
from pathlib import Path

import numpy as np
import pytest
from conftest import CONTINUOUS, MIMIC, ROBOTS

import robojac
from robojac.cli import main
from robojac.exceptions import RobojacError
from robojac.model import available_robots

CASE_SECONDS = 15  # [s] a hang guard: a case takes ~10-100 ms (up to 4 s seen on a loaded machine)
_ERD = ("ur5", "panda", "kinova", "so100", "xarm7", "talos_arm", "double_pendulum_continuous")
_BAD_NUMBERS = ("nan", "inf", "-inf", "1e400", "abc", "", "  ", "1 2", "0x10", "-1", "0")
_ATTR = re.compile(r'(\s)([A-Za-z_:][\w:.-]*)="([^"]*)"')
_ELEMENT = re.compile(
    r"<(link|joint|origin|axis|limit|inertial|mass|inertia|parent|child|mimic|visual|collision|geometry)\b"
)


def _sources() -> dict[str, Path]:
    paths = {p.stem: p for p in sorted(ROBOTS.glob("*.urdf"))}
    paths["continuous_2r"] = Path(CONTINUOUS)
    paths["mimic_gripper"] = Path(MIMIC)
    erd = {r.name: r.path for r in available_robots() if r.origin == "example-robot-data"}
    for name in _ERD:
        if name in erd:
            paths[name] = erd[name]
    return paths


SOURCES = _sources()


def _element_span(text: str, start: int) -> int:
    """End offset of the element whose start tag begins at ``start`` (self-closing or not;
    the mutated files have no nested same-name tags except <link> inside nothing)."""
    tag = re.match(r"<([\w:]+)", text[start:]).group(1)
    close = text.index(">", start)
    if text[close - 1] == "/":
        return close + 1
    depth, i = 1, close + 1
    pattern = re.compile(rf"<(/?){re.escape(tag)}\b[^>]*?(/?)>")
    while depth:
        m = pattern.search(text, i)
        if m is None:
            return len(text)
        if m.group(1):
            depth -= 1
        elif not m.group(2):
            depth += 1
        i = m.end()
    return i


def mutate(text: str, rng: random.Random) -> tuple[str, str]:
    """One random mutation of a URDF text -> (mutant, description)."""
    kind = rng.choice(
        (
            "attr_delete",
            "attr_bad",
            "attr_bad",
            "element_drop",
            "element_duplicate",
            "swap_links",
            "undeclared_prefix",
            "bom_crlf",
            "non_ascii_comment",
            "truncate",
            "doctype_entities",
        )
    )
    attrs = list(_ATTR.finditer(text))
    elements = list(_ELEMENT.finditer(text))
    if kind == "attr_delete" and attrs:
        m = rng.choice(attrs)
        return text[: m.start()] + text[m.end() :], f"{kind} {m.group(2)} at {m.start()}"
    if kind == "attr_bad" and attrs:
        m = rng.choice(attrs)
        value = rng.choice(_BAD_NUMBERS)
        if rng.random() < 0.5 and " " in m.group(3):  # one number of a vector
            parts = m.group(3).split()
            parts[rng.randrange(len(parts))] = value or "nan"
            value = " ".join(parts)
        new = f'{m.group(1)}{m.group(2)}="{value}"'
        return text[: m.start()] + new + text[m.end() :], f"{kind} {m.group(2)}={value!r}"
    if kind in ("element_drop", "element_duplicate") and elements:
        m = rng.choice(elements)
        end = _element_span(text, m.start())
        if kind == "element_drop":
            return text[: m.start()] + text[end:], f"{kind} <{m.group(1)}> at {m.start()}"
        return text[:end] + text[m.start() : end] + text[end:], f"{kind} <{m.group(1)}>"
    if kind == "swap_links":
        names = re.findall(r'<link\s+name="([^"]+)"', text)
        if len(names) >= 2:
            a, b = rng.sample(names, 2)
            out = re.sub(
                rf'(<link\s+name=")({re.escape(a)}|{re.escape(b)})"',
                lambda m: f'{m.group(1)}{b if m.group(2) == a else a}"',
                text,
            )
            return out, f"{kind} {a} <-> {b}"
    if kind == "undeclared_prefix" and elements:
        m = rng.choice(elements)
        choice = rng.randrange(3)
        if choice == 0:  # an attribute
            at = m.end()
            return text[:at] + ' gz:extra="1"' + text[at:], f"{kind} attribute on <{m.group(1)}>"
        if choice == 1:  # a foreign element inside
            at = text.index(">", m.start()) + 1
            if text[at - 2] == "/":
                at = m.start()
            piece = '<sensor:camera name="c"><sensor:fov>1</sensor:fov></sensor:camera>'
            return text[:at] + piece + text[at:], f"{kind} element near <{m.group(1)}>"
        end = _element_span(text, m.start())  # the element itself renamed
        body = text[m.start() : end]
        body = re.sub(rf"^<{m.group(1)}\b", f"<x:{m.group(1)}", body)
        body = re.sub(rf"</{m.group(1)}>$", f"</x:{m.group(1)}>", body)
        return text[: m.start()] + body + text[end:], f"{kind} <x:{m.group(1)}>"
    if kind == "bom_crlf":
        return "\ufeff" + text.replace("\n", "\r\n"), kind
    if kind == "non_ascii_comment":
        at = rng.choice([m.start() for m in elements] or [len(text)])
        comment = "<!-- Gelenk für den Ellbogen — 肘关节 ✓ -->"
        return text[:at] + comment + text[at:], kind
    if kind == "truncate":
        at = rng.randrange(1, max(2, len(text)))
        return text[:at], f"{kind} at {at}/{len(text)}"
    if kind == "doctype_entities":
        numbers = list(re.finditer(r'="(-?\d+\.?\d*)"', text))
        declaration = '<!DOCTYPE robot [<!ENTITY len "0.5"><!ENTITY joke "&len;&len;">]>\n'
        start = text.find("<robot")
        out = text[:start] + declaration + text[start:]
        if numbers:
            m = rng.choice(numbers)
            shift = len(declaration)
            out = out[: m.start(1) + shift] + "&len;" + out[m.end(1) + shift :]
        return out, kind
    return text[: len(text) // 2], "truncate at half"


class _Timeout(Exception):
    pass


@contextlib.contextmanager
def _deadline(seconds: float, what: str):
    def alarm(_signum, _frame):
        raise _Timeout(f"{what} took more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    faulthandler.dump_traceback_later(4 * seconds, exit=True)  # C++ code ignores SIGALRM
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        faulthandler.cancel_dump_traceback_later()


def _cli(*argv: str) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue() + err.getvalue()


def run_case(source: str, seed: int, folder: Path) -> str | None:
    """Mutate ``source`` with ``seed``; None when every promise holds, else what broke."""
    path = SOURCES[source]
    rng = random.Random(f"{source}-{seed}")
    mutant, what = mutate(path.read_text(encoding="utf-8"), rng)
    target = folder / f"{source}-{seed}.urdf"
    target.write_bytes(mutant.encode("utf-8"))
    label = f"{source} seed {seed} ({what}): {target}"
    with _deadline(CASE_SECONDS, label):
        try:
            robot = robojac.load(target)
        except RobojacError as exc:
            loaded = False
            if str(target) not in str(exc):
                return f"{label}: the error does not name the file: {exc}"
        except Exception as exc:  # exactly what the test is looking for
            return f"{label}: {type(exc).__name__} escaped load: {exc}"
        else:
            loaded = True
            try:  # the analyses read the loaded robot: their only errors are robojac's
                robot.frame_id()  # the tool frame exists
                if robot.dof:
                    q = robot.random_configuration(seed)
                    robojac.jacobian(robot, q)
                    robojac.screw_jacobian(robot, q)  # yourdfpy reads robot.urdf again
                    robojac.singularity(robot, q)
            except RobojacError:
                pass
            except Exception as exc:
                return f"{label}: {type(exc).__name__} escaped an analysis: {exc}"
        try:  # the same text as a string source: the same verdict
            robojac.load(mutant)
            string_loaded = True
        except RobojacError:
            string_loaded = False
        except Exception as exc:
            return f"{label}: {type(exc).__name__} escaped load of the text: {exc}"
        if string_loaded != loaded:
            return f"{label}: the file {'loads' if loaded else 'fails'}, its text does not"
        try:
            code, output = _cli("check", str(target))
            if code != (0 if loaded else 1):
                return f"{label}: check exit {code} but load {'succeeded' if loaded else 'failed'}"
            code, output = _cli("inspect", str(target))
        except Exception as exc:
            return f"{label}: {type(exc).__name__} escaped the command line: {exc}"
        if code not in (0, 1) or "Traceback" in output:
            return f"{label}: inspect exit {code}: {output[-300:]}"
    return None


def _run(cases: list[tuple[str, int]], tmp_path: Path) -> None:
    failures = [f for f in (run_case(s, k, tmp_path) for s, k in cases) if f]
    assert not failures, f"{len(failures)} of {len(cases)} mutants broke a promise:\n" + "\n".join(
        failures
    )


_SMALL = [
    s for s in SOURCES if s not in ("talos_arm", "panda", "xarm7", "kinova")
]  # robots whose load takes a few milliseconds


@pytest.mark.parametrize("source", _SMALL)
def test_mutants_load_or_raise_a_robojac_error(source, tmp_path):
    _run([(source, seed) for seed in range(30)], tmp_path)


@pytest.mark.parametrize("source", ["panda", "kinova", "xarm7", "talos_arm"])
def test_mutants_of_bigger_robots(source, tmp_path):
    if source not in SOURCES:
        pytest.skip(f"example-robot-data has no {source}")
    _run([(source, seed) for seed in range(12)], tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("source", sorted(SOURCES))
def test_more_mutants(source, tmp_path):
    _run([(source, seed) for seed in range(100, 200)], tmp_path)


def test_the_mutations_cover_every_kind():
    """The generator really produces each kind of mutant named in the module docstring."""
    kinds = set()
    text = SOURCES["puma560"].read_text(encoding="utf-8")
    for seed in range(300):
        kinds.add(mutate(text, random.Random(seed))[1].split(" ")[0])
    assert kinds >= {
        "attr_delete",
        "attr_bad",
        "element_drop",
        "element_duplicate",
        "swap_links",
        "undeclared_prefix",
        "bom_crlf",
        "non_ascii_comment",
        "truncate",
        "doctype_entities",
    }


# -- public functions with arguments of the wrong kind ----------------------------------------

_BAD_ARGUMENTS = (None, 123, 1.5, b"<robot/>", "", "nope", "1,2,3", [], {}, object(), -1, True)
_BAD_ARGUMENTS += (float("nan"), [1, 2], np.full(3, np.nan))
_NOT_PATHS = (None, 123, 1.5, [], {}, object(), True, float("nan"), [1, 2])

_CALLS = {
    "load": lambda r, a: robojac.load(a),
    "load(package_dirs)": lambda r, a: robojac.load("planar_3r", package_dirs=a),
    "load(tool)": lambda r, a: robojac.load("planar_3r", tool=a),
    "load(xacro_args)": lambda r, a: robojac.load("planar_3r", xacro_args=a),
    "check_urdf": lambda r, a: robojac.check_urdf(a),
    "check_urdf(text)": lambda r, a: robojac.check_urdf("x.urdf", text=a),
    "jacobian": lambda r, a: robojac.jacobian(r, a),
    "jacobian(frame)": lambda r, a: robojac.jacobian(r, [0, 0, 0], frame=a),
    "jacobian(reference)": lambda r, a: robojac.jacobian(r, [0, 0, 0], reference=a),
    "jacobian_time_variation": lambda r, a: robojac.jacobian_time_variation(r, [0, 0, 0], a),
    "screw_jacobian": lambda r, a: robojac.screw_jacobian(r, a),
    "singularity": lambda r, a: robojac.singularity(r, a),
    "audit(frames)": lambda r, a: robojac.audit(r, a, samples=1),
    "audit(samples)": lambda r, a: robojac.audit(r, samples=a),
    "solve_ik": lambda r, a: robojac.solve_ik(r, a),
    "propagate_errors": lambda r, a: robojac.propagate_errors(r, a, [1e-3] * 3),
    "snapshot": lambda r, a: robojac.snapshot(a, samples=1),
    "regress": lambda r, a: robojac.regress(a),
    "Robot.joint": lambda r, a: r.joint(a),
    "Robot.random_configurations": lambda r, a: r.random_configurations(a),
    "Robot.from_pinocchio": lambda r, a: r.from_pinocchio(a),
}


@pytest.mark.parametrize("call", sorted(_CALLS))
def test_public_functions_raise_robojac_errors_for_bad_arguments(call, tmp_path, monkeypatch):
    """Found by a sweep of the public functions (issue 12, item 2): a TypeError or ValueError
    escaped from each of these for some argument of the wrong kind."""
    monkeypatch.chdir(tmp_path)  # a string argument taken for a path stays in here
    robot = robojac.load("planar_3r")
    for value in _BAD_ARGUMENTS:
        try:
            _CALLS[call](robot, value)
        except RobojacError:
            pass


@pytest.mark.parametrize("value", _NOT_PATHS, ids=lambda v: type(v).__name__)
def test_write_report_refuses_a_folder_that_is_not_a_path(value):
    with pytest.raises(robojac.InvalidArgument):
        robojac.write_report(robojac.load("planar_3r"), value)
