"""One self-contained HTML report of a robot, plus the same numbers as JSON.

``write_report(robot, out_dir)`` writes ``out_dir/index.html`` and ``out_dir/report.json``:

* the robot summary (``robot.summary()``: joints, limits, frames, tool frame, warnings);
* the Jacobian audit (:func:`robojac.audit.audit`: Pinocchio against the chapter's screw
  construction and finite differences, a few seeded configurations);
* at each configuration (default: the zero configuration and three seeded random ones): the
  singularity report (:func:`robojac.singularity`) and the error report
  (:func:`robojac.propagate_errors`) for a stated default joint error, ``1e-3`` per joint
  (rad for revolute joints, m for prismatic ones) taken as bounds, with a Monte Carlo check;
* a workspace sweep (:func:`robojac.sweep`) summary with its plots.

A closed-chain robot (``robot.loops``) gets the same report over its actuated joints: the robot
summary lists the loops, the actuated joints and the mobility; the configurations are
assemblies (default: the reference assembly and seeded ones near it,
:func:`robojac.loops.sample_assemblies`; given ones are actuated positions or every joint by
name), where the singularity report classifies serial / parallel singularities and the errors
are the actuators'; the sweep samples the actuators and says how many samples could not be
assembled (:mod:`robojac.closed_sweep`).

The HTML needs no network: the style sheet is inline and every plot is a base64 PNG data URI,
so the file can be mailed or archived alone. Both files are written atomically (a temporary
file, then a rename), the JSON first and ``index.html`` last, so a reader never sees a
half-written file.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robojac._io import (
    _is_number,
    atomic_write_text,
    dumps_json,
    format_number,
    format_vector,
    infinite_to_rounding,
    largest_magnitude,
    to_jsonable,
    zero_to_rounding,
)
from robojac.exceptions import InvalidArgument
from robojac.model import JointPositions, Robot

DEFAULT_JOINT_ERROR = 1e-3
"""Default joint error bound per joint [rad or m] of the report's error propagation."""
DEFAULT_RANDOM_CONFIGURATIONS = 3
DEFAULT_SWEEP_SAMPLES = 5000
DEFAULT_AUDIT_SAMPLES = 5
DEFAULT_MONTE_CARLO = 500


@dataclass(frozen=True)
class ReportResult:
    """What :func:`write_report` wrote.

    Attributes:
        out_dir: the folder.
        index_html: path of the HTML report.
        report_json: path of the JSON report.
        content: the JSON report as a dict (what ``report.json`` holds).
    """

    out_dir: Path
    index_html: Path
    report_json: Path
    content: dict = field(repr=False)

    def to_dict(self) -> dict:
        return self.content


@dataclass(frozen=True)
class _Configuration:
    label: str
    q: np.ndarray  # user joint positions; a closed chain's actuated positions
    config: Any = None  # a closed chain's robojac.loops.ClosedConfiguration

    @property
    def analysed(self) -> Any:
        """What the analyses take: the assembly of a closed chain, else ``q``."""
        return self.config if self.config is not None else self.q

    def to_dict(self) -> dict:
        out = {"label": self.label, "q": self.q.tolist()}
        if self.config is not None:
            out["joints"] = self.config.by_name
        return out


def write_report(
    robot: Robot,
    out_dir: str | os.PathLike,
    q: Sequence[JointPositions] | None = None,
    *,
    frame: str | None = None,
    seed: int = 0,
    random_configurations: int = DEFAULT_RANDOM_CONFIGURATIONS,
    joint_error: float = DEFAULT_JOINT_ERROR,
    sweep_samples: int = DEFAULT_SWEEP_SAMPLES,
    audit_samples: int = DEFAULT_AUDIT_SAMPLES,
    monte_carlo: int = DEFAULT_MONTE_CARLO,
    axes: str | Sequence[str] | None = None,
    command: str | None = None,
    reach: str | os.PathLike | None = None,
) -> ReportResult:
    """Analyse ``robot`` and write ``index.html`` and ``report.json`` into ``out_dir``.

    Args:
        robot: the robot.
        out_dir: output folder (created, with parents).
        q: configurations to report on (each user joint positions or a dict by joint name);
            default: the zero configuration and ``random_configurations`` seeded random ones.
        frame: frame to analyse (default: the tool frame).
        seed: seed of the random configurations, the audit, the Monte Carlo check and the
            sweep.
        random_configurations: how many random configurations join the zero one by default.
        joint_error: joint error bound per joint for the error reports [rad or m].
        sweep_samples: configurations of the workspace sweep.
        audit_samples: random configurations of the Jacobian audit.
        monte_carlo: Monte Carlo samples of each error report.
        axes: task rows of the singularity and error reports and the sweep (``"x,y,rz"``,
            ``"all"``, ...); default: the planar task of a planar mechanism, else all six.
        command: the command line that made the report (shown in it).
        reach: a folder written by ``robojac reach`` (of this robot): its summary and plots
            join the report.

    Returns:
        :class:`ReportResult` with the paths and the JSON content.

    Raises:
        InvalidArgument: a non-positive joint error or sample count.
        InvalidConfiguration: bad joint positions in ``q``.
        FrameNotFound: unknown ``frame``.
    """
    from robojac import __version__
    from robojac.audit import audit
    from robojac.propagation import propagate_errors
    from robojac.singularity import singularity
    from robojac.sweep import _positive_int, plot_histograms, plot_workspace, sweep

    if not isinstance(out_dir, str | os.PathLike):
        raise InvalidArgument(f"write_report: out_dir must be a folder path, got {out_dir!r}")
    if not (joint_error > 0 and math.isfinite(joint_error)):
        raise InvalidArgument(f"joint error must be a positive number, got {joint_error}")
    sweep_samples = _positive_int(sweep_samples, "sweep samples")
    if int(random_configurations) != random_configurations or random_configurations < 0:
        raise InvalidArgument(
            f"random configurations must be an integer >= 0, got {random_configurations!r}"
        )
    frame_name = robot.model.frames[robot.frame_id(frame)].name
    configs = _configurations(robot, q, seed, random_configurations)
    reach_map = None
    if reach is not None:  # read first: a bad folder fails before the long work
        from robojac.reach_io import read_reach

        reach_map = read_reach(reach)
        if reach_map.robot != robot.name:
            raise InvalidArgument(
                f"{reach}: a map of robot {reach_map.robot!r}, not {robot.name!r}"
            )

    audit_result = audit(robot, frame_name, samples=audit_samples, seed=seed)
    singularity_reports = [
        singularity(robot, c.analysed, frame=frame_name, axes=axes) for c in configs
    ]
    error_reports = [
        propagate_errors(
            robot,
            c.analysed,
            joint_error,
            frame=frame_name,
            kind="bound",
            monte_carlo=monte_carlo,
            seed=seed,
            axes=axes,
        )
        for c in configs
    ]
    swept = sweep(
        robot, samples=sweep_samples, seed=seed, frame=frame_name, progress=False, axes=axes
    )
    sweep_summary = swept.summary()
    plots = {
        "workspace": plot_workspace(swept),
        "histograms": plot_histograms(swept),
        "sensitivity": _plot_sensitivity(configs, error_reports),
    }
    if reach_map is not None:
        from robojac.reach_io import plot_index_histogram, plot_slices

        plots["reach_slices"] = plot_slices(reach_map)
        plots["reach_index"] = plot_index_histogram(reach_map)

    generated = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()
    content = {
        "robojac_version": __version__,
        "generated": generated,
        "command": command,
        "robot": robot.summary(),
        "frame": frame_name,
        "configurations": [c.to_dict() for c in configs],
        "audit": audit_result.to_dict(),
        "singularity": [
            {"label": c.label, **r.to_dict()} for c, r in zip(configs, singularity_reports)
        ],
        "errors": {
            "joint_error": joint_error,
            "kind": "bound",
            "note": f"every joint off by at most {joint_error:g} (rad for revolute joints, "
            f"m for prismatic ones), first order, with a {monte_carlo}-sample Monte Carlo "
            "check through the true forward kinematics",
            "reports": [{"label": c.label, **r.to_dict()} for c, r in zip(configs, error_reports)],
        },
        "sweep": sweep_summary.to_dict(),
        "plots": sorted(plots),
    }
    if reach_map is not None:
        content["reach"] = {**reach_map.to_dict(), "folder": str(reach)}
    content = to_jsonable(content)
    page = _render(
        robot,
        content,
        audit_result,
        configs,
        singularity_reports,
        error_reports,
        sweep_summary,
        plots,
    )

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path = out / "report.json"
    html_path = out / "index.html"
    atomic_write_text(json_path, dumps_json(content) + "\n")
    atomic_write_text(html_path, page)
    return ReportResult(out, html_path, json_path, content)


def _configurations(
    robot: Robot, q: Sequence[JointPositions] | None, seed: int, n_random: int
) -> list[_Configuration]:
    if robot.loops is not None:
        return _closed_configurations(robot, q, seed, n_random)
    if q is not None:
        items = list(q)
        if not items:
            raise InvalidArgument("no configuration given")
        return [_Configuration(f"q{i + 1}", robot.as_array(x)) for i, x in enumerate(items)]
    out = [_Configuration("zero", robot.neutral())]
    if n_random:
        Q = robot.random_configurations(n_random, np.random.default_rng(seed))
        out += [_Configuration(f"random {i + 1} (seed {seed})", x) for i, x in enumerate(Q)]
    return out


def _closed_configurations(
    robot: Robot, q: Sequence[Any] | None, seed: int, n_random: int
) -> list[_Configuration]:
    """A closed chain's configurations: each given one assembled (actuated positions) or
    checked (every joint by name); default the reference assembly and seeded assemblies near
    it."""
    from robojac.loops import configuration, sample_assemblies

    def item(label: str, x: Any) -> _Configuration:
        config = configuration(robot, x)
        return _Configuration(label, config.actuated.copy(), config)

    if q is not None:
        items = list(q)
        if not items:
            raise InvalidArgument("no configuration given")
        return [item(f"q{i + 1}", x) for i, x in enumerate(items)]
    names = robot.dof_names
    theta = sample_assemblies(robot, n_random, seed)
    out = [item("reference assembly", dict(zip(names, theta[0])))]
    out += [
        item(f"assembly {i} (seed {seed})", dict(zip(names, t))) for i, t in enumerate(theta[1:], 1)
    ]
    return out


# --------------------------------------------------------------------------------------------
# Plots


def _plot_sensitivity(configs: list[_Configuration], reports: list) -> bytes:
    """Per-joint position error [mm] caused by the joint error alone, one group per
    configuration."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = [s.joint for s in reports[0].sensitivity]
    fig = Figure(figsize=(max(6.0, 1.1 * len(names) + 2), 3.6), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    width = 0.8 / max(len(configs), 1)
    x = np.arange(len(names))
    for i, (c, r) in enumerate(zip(configs, reports)):
        values = [1e3 * s.position for s in r.sensitivity]
        ax.bar(x + (i - (len(configs) - 1) / 2) * width, values, width, label=c.label)
    ax.set_xticks(x, names, rotation=30, ha="right")
    ax.set_ylabel("tool position error [mm]")
    ax.set_title(f"position error from each joint's error alone ({reports[0].joint_errors[0]:g})")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="small")
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


# --------------------------------------------------------------------------------------------
# HTML

_CSS = """
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; color: #1d232b;
       max-width: 1180px; margin: 0 auto; padding: 1.5em 2em 4em; }
h1 { margin-bottom: 0.1em; } h2 { border-bottom: 2px solid #d7dde4; padding-bottom: 0.2em;
       margin-top: 2em; } h3 { margin-bottom: 0.3em; }
.meta { color: #5a6573; }
table { border-collapse: collapse; margin: 0.6em 0 1em; font-size: 14px; }
th, td { border: 1px solid #d7dde4; padding: 0.25em 0.6em; text-align: left;
         vertical-align: top; }
th { background: #f1f4f7; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
.ok { color: #137333; font-weight: 600; } .bad { color: #b3261e; font-weight: 600; }
.warn { color: #8a5300; }
img { max-width: 100%; border: 1px solid #e3e7ec; margin: 0.5em 0; }
code, .mono { font-family: ui-monospace, "SFMono-Regular", Menlo, monospace; font-size: 13px; }
nav a { margin-right: 1em; }
.config { border-left: 4px solid #3a6ea5; padding-left: 1em; margin: 1.5em 0; }
"""


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _table(
    header: Sequence[str],
    rows: Sequence[Sequence[Any]],
    digits: int = 4,
    scales: Sequence[float | None] | None = None,
) -> str:
    """An HTML table; ``scales`` (one per column, as for ``robojac._io.format_table``) shows
    numbers that are zero to rounding relative to their column's scale as 0."""
    out = ["<table>", "<tr>" + "".join(f"<th>{_e(h)}</th>" for h in header) + "</tr>"]
    for row in rows:
        cells = []
        for i, v in enumerate(row):
            if _is_number(v):
                scale = scales[i] if scales is not None and i < len(scales) else None
                cells.append(f'<td class="num">{format_number(v, digits, scale=scale)}</td>')
            elif isinstance(v, _Raw):
                cells.append(f"<td>{v.html}</td>")
            else:
                cells.append(f"<td>{_e(v)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


@dataclass(frozen=True)
class _Raw:
    html: str


def _img(png: bytes, alt: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{_e(alt)}">'


def _verdict(ok: bool, yes: str = "pass", no: str = "FAIL") -> _Raw:
    return _Raw(f'<span class="{"ok" if ok else "bad"}">{_e(yes if ok else no)}</span>')


def _render(robot, content, audit_result, configs, sing, errs, summary, plots) -> str:
    parts: list[str] = []
    s = content["robot"]
    parts.append(f"<h1>robojac report: {_e(robot.name)}</h1>")
    parts.append(
        f'<p class="meta">source <code>{_e(robot.source)}</code> · {s["dof"]} degrees of '
        f"freedom (nq {s['nq']}, nv {s['nv']}) · analysed frame <code>{_e(content['frame'])}"
        f"</code> · generated {_e(content['generated'])} by robojac "
        f"{_e(content['robojac_version'])}</p>"
    )
    if content.get("command"):
        parts.append(f'<p class="meta">command: <code>{_e(content["command"])}</code></p>')
    parts.append(
        '<nav><a href="#robot">Robot</a><a href="#audit">Jacobian audit</a>'
        '<a href="#configurations">Configurations</a><a href="#sweep">Workspace sweep</a>'
        '<a href="#json">JSON</a></nav>'
    )

    # -- robot
    parts.append('<h2 id="robot">Robot</h2>')
    rows = []
    for j in robot.joints:
        limits = "-"
        if j.type in ("revolute", "prismatic"):
            limits = f"[{format_number(j.lower[0], 3)}, {format_number(j.upper[0], 3)}]"
        axis = (
            " ".join(format_number(a, 3) for a in j.axis)
            if j.type not in ("floating", "planar")
            else "-"
        )
        mimic = f"{j.mimic.multiplier:g} × {j.mimic.leader} {j.mimic.offset:+g}" if j.mimic else ""
        rows.append((j.name, j.type, f"{j.parent} → {j.child}", axis, limits, mimic))
    parts.append(_table(["joint", "type", "parent → child", "axis", "limits", "mimic"], rows))
    if robot.loops is not None:
        parts.append(_loops_section(robot))
    body_frames = [f.name for f in robot.frames if f.type == "body"]
    parts.append(
        f"<p>tool frame <code>{_e(robot.tool_frame)}</code>; {len(robot.frames)} frames, "
        f"links: {_e(', '.join(body_frames))}</p>"
    )
    if robot.warnings:
        parts.append('<p class="warn">warnings:</p><ul>')
        parts += [f'<li class="warn">{_e(w)}</li>' for w in robot.warnings]
        parts.append("</ul>")

    # -- audit
    a = audit_result
    parts.append('<h2 id="audit">Jacobian audit</h2>')
    parts.append(
        f"<p>Pinocchio's frame Jacobians of <code>{_e(', '.join(a.frames))}</code> in every "
        f"reference against the chapter's joint-screw construction and against finite "
        f"differences on the manifold, at the zero configuration and {a.samples} seeded random "
        f"ones (seed {_e(a.seed)}): {_verdict(a.ok).html}</p>"
    )
    parts.append(
        _table(
            ["comparison", "largest difference", "tolerance", "verdict"],
            [
                (
                    "screw construction vs Pinocchio",
                    a.screw_vs_pinocchio,
                    a.screw_tol,
                    _verdict(a.passed["screw_vs_pinocchio"]),
                ),
                (
                    "finite differences vs Pinocchio",
                    a.finite_difference_vs_pinocchio,
                    a.fd_tol,
                    _verdict(a.passed["finite_difference_vs_pinocchio"]),
                ),
            ],
            digits=3,
        )
    )
    if a.per_reference:
        pairs = sorted({p for v in a.per_reference.values() for p in v})
        parts.append(
            _table(
                ["reference", *pairs],
                [(ref, *(v.get(p) for p in pairs)) for ref, v in a.per_reference.items()],
                digits=3,
            )
        )
    for w in a.worst.values():
        if w.diagnosis is not None:
            parts.append(
                f'<p class="bad">{_e(w.pair)} at configuration {w.configuration}: '
                f"{_e(w.diagnosis.to_dict())}</p>"
            )

    # -- configurations
    err_note = content["errors"]["note"]
    parts.append('<h2 id="configurations">Singularities and error propagation</h2>')
    rows = f" Task rows: <code>{_e(' '.join(sing[0].labels))}</code>." if sing else ""
    parts.append(
        f"<p>At each configuration: the singular values of the "
        f"<code>local_world_aligned</code> Jacobian, rank, manipulability and what is lost; "
        f"then the tool error when {_e(err_note)}.{rows}</p>"
    )
    if sing and sing[0].plane is not None:
        from robojac.planar import planar_note

        parts.append(f"<p><b>{_e(planar_note(sing[0].plane))}</b> (<code>--axes</code>).</p>")
    parts.append(_img(plots["sensitivity"], "per-joint position error"))
    for c, r, e in zip(configs, sing, errs):
        parts.append(_config_section(robot, c, r, e))

    # -- sweep
    parts.append('<h2 id="sweep">Workspace sweep</h2>')
    parts.append(_sweep_section(summary, robot))
    parts.append(_img(plots["workspace"], "workspace coloured by manipulability"))
    parts.append(_img(plots["histograms"], "manipulability and inverse condition histograms"))
    if "reach" in content:
        parts.append(_reach_section(content["reach"], plots))

    parts.append('<h2 id="json">Machine-readable</h2>')
    parts.append(
        "<p>Every number on this page is in <code>report.json</code> next to this file "
        "(robot summary, audit, singularity and error reports, sweep summary).</p>"
    )
    body = "\n".join(parts)
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>robojac report: {_e(robot.name)}</title>\n<style>{_CSS}</style>\n</head>\n"
        f"<body>\n{body}\n</body>\n</html>\n"
    )


def _loops_section(robot: Robot) -> str:
    """The loop closures of a closed chain, its actuated joints and mobility."""
    loops = robot.loops
    rows = [(c.name, c.kind, ", ".join(c.joints)) for c in loops.closures]
    return "\n".join(
        [
            f"<p>closed chain (<code>{_e(loops.source)}</code>): mobility {loops.mobility} "
            f"(tree dof {robot.dof}, constraint rank {loops.constraint_rank}); actuated joints "
            f"<code>{_e(', '.join(loops.actuated))}</code>, the columns of every Jacobian "
            "below.</p>",
            _table(["loop", "closure", "joints on the loop"], rows),
        ]
    )


def _reach_section(m: dict, plots: dict) -> str:
    """The map written by ``robojac reach`` (its summary and plots)."""
    rows = [
        ("frame, axes", f"{m['frame']}, {','.join(m['axes'])}"),
        ("resolution", f"{m['resolution']:g} m, {m['orientations_per_voxel']} orientations"),
        ("voxels", f"{m['voxels']} ({m['voxels_reachable']} reach a pose)"),
        ("poses reachable", f"{m['poses_reachable']} of {m['poses']} "
                            f"({100 * m['fraction_reachable']:.2f}%)"),
        ("mean D of reached voxels", f"{m['index_mean_reachable_voxels']:.1f} %"),
        ("max manipulability", m["manipulability_max"]),
        ("IK budget", f"{m['restarts']} restarts, {m['position_tolerance']:g} m, "
                      f"{m['orientation_tolerance']:g} rad"),
        ("wall time", f"{m['seconds']:.1f} s on {m['workers']} worker(s)"),
    ]  # fmt: skip
    return "\n".join(
        [
            '<h2 id="reach">Reachability map</h2>',
            f"<p>From <code>{_e(m['folder'])}</code> (<code>robojac reach</code>).</p>",
            _table(["", ""], rows),
            _img(plots["reach_slices"], "slices through the base coloured by D"),
            _img(plots["reach_index"], "histogram of the reachability index D"),
        ]
    )


def _config_section(robot: Robot, c: _Configuration, r, e) -> str:
    from robojac.singularity import for_display

    parts = ['<div class="config">', f"<h3>{_e(c.label)}: q = {_e(format_vector(c.q))}</h3>"]
    state = "SINGULAR" if r.singular else "regular"
    parts.append(
        f"<p>rank {r.rank} of {r.singular_values.size} — "
        f'<span class="{"bad" if r.singular else "ok"}">{state}</span> '
        f"(relative tolerance {r.rtol:g})</p>"
    )
    shown = for_display(r)  # zero to rounding as 0; report.json keeps the raw numbers
    parts.append(
        _table(
            ["quantity", "value"],
            [
                (
                    "singular values",
                    " ".join(format_number(v, 5) for v in shown["singular_values"]),
                ),
                ("manipulability", shown["manipulability"]),
                ("manipulability (translation)", shown["manipulability_translation"]),
                ("manipulability (rotation)", shown["manipulability_rotation"]),
                (
                    "condition number",
                    "inf" if math.isinf(shown["condition_number"]) else shown["condition_number"],
                ),
                ("distance to singularity (sigma_min)", shown["distance_to_singularity"]),
                *([("det J", shown["determinant"])] if r.determinant is not None else []),
            ],
            digits=5,
        )
    )
    if r.lost_directions:
        parts.append(
            "<p>lost directions: " + "; ".join(_e(d.text) for d in r.lost_directions) + "</p>"
        )
    if r.null_space:
        parts.append(
            "<p>joint motions that do not move the tool: "
            + "; ".join(_e(m.text) for m in r.null_space)
            + "</p>"
        )
    cl = r.classification
    if cl is not None and cl.architecture is not None:
        verdict = ", ".join(cl.kinds) if cl.kinds else f"regular (nearest: {cl.nearest})"
        parts.append(f"<p>classification ({_e(cl.architecture)}): {_e(verdict)}</p>")
        parts.append(
            _table(
                ["kind", "measure", "unit", "singular", "joints", "description"],
                [
                    (
                        d.kind,
                        shown["classification"][d.kind],
                        d.unit,
                        "yes" if d.singular else "no",
                        ", ".join(d.joints),
                        d.description,
                    )
                    for d in cl.details
                ],
            )
        )
    stack_p = sum(s.position for s in e.sensitivity)  # what the error totals are compared with
    stack_r = math.degrees(sum(s.orientation for s in e.sensitivity))
    sens = [
        (s.joint, s.error, s.position, s.orientation, s.position_share, s.orientation_share)
        for s in e.sensitivity
    ]
    parts.append(
        f"<p>error propagation (bound {e.joint_errors[0]:g} per joint): worst-case position "
        f"error <b>{_e(format_number(e.position_error * 1e3, 4, scale=stack_p * 1e3))} mm</b>, "
        "orientation error "
        f"<b>{_e(format_number(math.degrees(e.orientation_error), 4, scale=stack_r))}°</b>; "
        "most influential "
        f"joint for position <code>{_e(e.most_influential_position)}</code>, for orientation "
        f"<code>{_e(e.most_influential_orientation)}</code>.</p>"
    )
    linear = [lab[1] != "r" for lab in e.labels]  # dx, du ... against drx, drn ...
    labels = [f"{lab} [{'m' if lin else 'rad'}]" for lab, lin in zip(e.labels, linear)]
    wc = e.worst_case
    top = {k: largest_magnitude(v for v, lin in zip(wc, linear) if lin == k) for k in (1, 0)}
    block = [top[lin] for lin in linear]
    parts.append(
        _table(["per axis (sum_j |J_ij| e_j)", *labels], [("worst case", *wc)], 3, [None, *block])
    )
    parts.append(
        _table(
            [
                "joint",
                "error",
                "position [m]",
                "orientation [rad]",
                "position share",
                "orientation share",
            ],
            sens,
            digits=4,
            scales=[None] + [largest_magnitude(row[i] for row in sens) for i in range(1, 6)],
        )
    )
    mc = e.monte_carlo
    if mc is not None:
        parts.append(
            f"<p>Monte Carlo ({mc.samples} samples through the true forward kinematics): "
            f"largest deviation of the true error from first order "
            f"{_e(format_number(mc.max_position_deviation, 3, scale=mc.position_error))} m / "
            f"{_e(format_number(mc.max_orientation_deviation, 3, scale=mc.orientation_error))} "
            "rad, "
            f"{_e(format_number(100 * mc.relative_deviation, 3))}% of the error itself.</p>"
        )
    parts.append("</div>")
    return "\n".join(parts)


def _sweep_section(summary, robot: Robot) -> str:
    parts = []
    if summary.closed is not None:
        from robojac.cli.sweep import closed_lines

        c = summary.closed
        parts.append(f"<p>{_e(closed_lines(c)[0])}.</p>")
        parts.append(
            f"<p>near parallel-singular (sigma_min / sigma_max of the passive constraint block "
            f"C_p &lt; {c.near_parallel_threshold:g}): <b>{c.near_parallel_count}</b> of "
            f"{c.assembled} ({_e(format_number(100 * c.near_parallel_fraction, 2))}%); "
            f"sigma_min(C_p) from {_e(format_number(c.passive_sigma_min.min, 4))} to "
            f"{_e(format_number(c.passive_sigma_min.max, 4))} (median "
            f"{_e(format_number(c.passive_sigma_min.median, 4))}).</p>"
        )
    what = "assemblies" if summary.closed is not None else "configurations"
    parts += [
        f"<p>{summary.samples} {what} sampled uniformly within the joint limits "
        f"(seed {_e(summary.seed)}), frame <code>{_e(summary.frame)}</code>, "
        f"task rows <code>{_e(' '.join(summary.rows))}</code>, "
        f"reference <code>{_e(summary.reference)}</code>, {summary.seconds:.2f} s. "
        f"Near singular (sigma_min / sigma_max &lt; {summary.near_singular_threshold:g}): "
        f"<b>{summary.near_singular_count}</b> "
        f"({_e(format_number(100 * summary.near_singular_fraction, 2))}%).</p>"
    ]
    dists = (
        ("manipulability", "manipulability", summary.manipulability),
        ("condition number", "", summary.condition_number),
        ("sigma_min", "sigma_min", summary.sigma_min),
        ("sigma_max", "sigma_max", summary.sigma_max),
    )
    scales = summary.display_scales
    parts.append(
        _table(
            ["quantity", "min", "p5", "p25", "median", "p75", "p95", "max", "mean"],
            [
                (
                    name,
                    *(
                        zero_to_rounding(v, scales[key]) if key else infinite_to_rounding(v)
                        for v in values
                    ),
                )
                for name, key, d in dists
                for values in [(d.min, d.p5, d.p25, d.median, d.p75, d.p95, d.max, d.mean)]
            ],
        )
    )
    lo, hi = summary.position_min, summary.position_max
    parts.append(
        "<p>workspace box: "
        + ", ".join(
            f"{a} [{format_number(lo[i], 3, scale=scales['position'])}, "
            f"{format_number(hi[i], 3, scale=scales['position'])}] m"
            for i, a in enumerate("xyz")
        )
        + "</p>"
    )
    parts.append("<p>the most singular configurations found:</p>")
    parts.append(
        _table(
            [
                "#",
                "sigma_min / sigma_max",
                "sigma_min",
                "manipulability",
                "position [m]",
                f"q ({', '.join(summary.dof_names)})",
            ],
            [
                (
                    str(s.index),
                    s.inverse_condition,
                    s.sigma_min,
                    s.manipulability,
                    format_vector(s.position, scale=scales["position"]),
                    format_vector(s.q),
                )
                for s in summary.most_singular
            ],
            digits=5,
            scales=[
                None,
                scales["inverse_condition"],
                scales["sigma_min"],
                scales["manipulability"],
            ],
        )
    )
    return "\n".join(parts)
