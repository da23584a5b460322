"""``robojac serve``: the robot in a browser, with the analyses drawn on it."""

from __future__ import annotations

import argparse
import json
import re
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robojac.cli._common import (
    add_json_arg,
    add_q_arg,
    add_robot_args,
    joint_positions,
    load_robot,
    warn,
)
from robojac.exceptions import InvalidArgument

# robojac.viewer's OVERLAYS, DEFAULT_HOST and DEFAULT_PORT, repeated so that building the
# parser does not import the viewer (tests/test_viewer.py keeps them equal)
_SHOWABLE = ("screws", "ellipsoid", "frames", "lost", "trace")
_DEFAULT_HOST = "127.0.0.1"
_DEFAULT_PORT = 7000

# load warnings about dynamics only (masses, inertias): the viewer draws kinematics
_DYNAMICS_ONLY = ("mass is zero", "mass is negative", "(zero mass in dynamics)")
_MISSING_MESH = re.compile(r"\bmesh ('[^']*'|\"[^\"]*\") not found; looked in")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``serve`` to ``robojac``."""
    p = sub.add_parser(
        "serve",
        help="show the robot in a browser (meshcat), with joint sliders, live analysis, IK",
        description="Serve a meshcat viewer of ROBOT at Q without opening a browser, print "
        "its URL and serve until interrupted (Ctrl-C or SIGTERM). The page has a control "
        "panel: joint sliders, the singularity readouts live, overlay toggles and an IK target "
        "to drag; every open page shows the same pose. From another machine use SSH port "
        "forwarding: ssh -L 7000:127.0.0.1:7000 HOST, then open http://127.0.0.1:7000/static/. "
        "With any --host but the loopback the URL carries an access token, and requests "
        "without it are refused.",
    )
    add_robot_args(p)
    add_q_arg(p)
    p.add_argument(
        "--host",
        default=_DEFAULT_HOST,
        help="interface to listen on (default: %(default)s, this machine only; any other "
        "host gets a token in the printed URL)",
    )
    p.add_argument(
        "--port",
        type=_port,
        default=_DEFAULT_PORT,
        help="web port (default: %(default)s; 0 picks a free one). A busy port moves to the "
        "next free one, with a message, unless --strict-port",
    )
    p.add_argument("--strict-port", action="store_true", help="fail when --port is busy")
    p.add_argument(
        "--show",
        type=_show_list,
        default=[],
        metavar="LIST",
        help=f"overlays, comma-separated: {','.join(_SHOWABLE)} (trace needs --trace)",
    )
    p.add_argument(
        "--trace",
        type=Path,
        default=None,
        metavar="FILE",
        help="JSON configurations to animate: a list of joint vectors, or an object whose "
        "'trace' is a list of them or of {'q': [...]} iterates (`robojac ik --trace --json`)",
    )
    p.add_argument(
        "--reach",
        type=Path,
        default=None,
        metavar="DIR",
        help="draw the reachability map `robojac reach ROBOT -o DIR` wrote: the voxels that "
        "reach a pose, coloured by the reachability index D (viridis, 0 to 100 %%), with a "
        "toggle and the colour scale in the panel",
    )
    p.add_argument(
        "--export",
        type=Path,
        default=None,
        metavar="FILE.html",
        help="also write a self-contained page of the scene (opens without a server)",
    )
    p.add_argument(
        "--no-wait",
        action="store_true",
        help="set the scene up (and export it), then stop instead of serving",
    )
    add_json_arg(p)
    p.set_defaults(handler=run)


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port must be in 0..65535, got {port}")
    return port


def _show_list(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in _SHOWABLE]
    if unknown:
        raise argparse.ArgumentTypeError(
            f"unknown overlay {unknown[0]!r}; choose from {', '.join(_SHOWABLE)}"
        )
    return list(dict.fromkeys(names))


def check_export_path(path: Path) -> None:
    """Raise :class:`InvalidArgument` unless ``--export`` can write a file at ``path``: not a
    folder, in a folder that exists (it is not created: a typo would go unnoticed)."""
    if path.is_dir():
        raise InvalidArgument(
            f"--export {path}: {path} is a folder; give a file name, e.g. {path / 'scene.html'}"
        )
    parent = path.parent
    if not parent.exists():
        raise InvalidArgument(f"--export {path}: folder {parent} does not exist; create it first")
    if not parent.is_dir():
        raise InvalidArgument(f"--export {path}: {parent} is not a folder")


def read_trace(path: Path) -> list[Any]:
    """Configurations from a JSON file: ``[[...], ...]``, ``{"trace": [[...], ...]}`` or
    ``{"trace": [{"q": [...]}, ...]}`` (entries may also be ``{name: value}`` dicts)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidArgument(f"--trace {path}: cannot read: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise InvalidArgument(f"--trace {path}: not JSON ({exc})") from None
    items = data.get("trace") if isinstance(data, dict) else data
    if not isinstance(items, list) or not items:
        raise InvalidArgument(
            f"--trace {path}: expected a non-empty list of configurations (or an object "
            "with a 'trace' list)"
        )
    return [item["q"] if isinstance(item, dict) and "q" in item else item for item in items]


def run(args: argparse.Namespace) -> int:
    from robojac.viewer import Viewer

    if "trace" in args.show and args.trace is None:
        raise InvalidArgument("--show trace needs --trace FILE (the configurations to play)")
    if args.export is not None:
        check_export_path(args.export)
    robot = load_robot(args)
    q = joint_positions(robot, args.q)
    trace = read_trace(args.trace) if args.trace is not None else None
    reach_map = None
    if args.reach is not None:  # read first: a bad folder fails before the server starts
        from robojac.viewer.reachmap import load_map

        reach_map, _ = load_map(robot, args.reach)

    with warnings.catch_warnings():  # printed below as one-line warnings
        warnings.simplefilter("ignore", UserWarning)
        viewer = Viewer(
            robot,
            host=args.host,
            port=args.port,
            strict_port=args.strict_port,
            frame=args.frame,
            q=q,
        )
    try:
        for message in (*_load_warnings(robot.warnings, viewer.warnings), *viewer.warnings):
            warn(message)
        if viewer.port != viewer.requested_port and viewer.requested_port != 0:
            print(
                f"robojac serve: port {viewer.requested_port} on {viewer.host} is busy; "
                f"serving on port {viewer.port} instead",
                file=sys.stderr,
            )
        drawn = viewer.show(n for n in args.show if n != "trace")
        if "lost" in drawn and not drawn["lost"].singular:
            warn(f"{viewer.frame!r} loses no direction at this configuration (not singular)")
        if reach_map is not None:
            viewer.show_reach(reach_map)
        if trace is not None:
            viewer.animate(trace)
        exported = viewer.export(args.export) if args.export is not None else None
        _report(args, viewer, exported)
        if not args.no_wait:
            _serve_until_signalled()
    finally:
        viewer.close()
    if not args.json:
        print("robojac serve: stopped", file=sys.stderr)
    return 0


def _load_warnings(loaded: Sequence[str], drawn: Sequence[str]) -> list[str]:
    """The robot's load warnings worth printing next to the viewer's ``drawn`` ones: not those
    about dynamics only, and not a missing mesh the viewer names again (its warning says how
    the mesh is drawn instead: one warning per mesh)."""
    out = []
    for message in loaded:
        if any(part in message for part in _DYNAMICS_ONLY):
            continue
        mesh = _MISSING_MESH.search(message)
        if mesh and any(f"visual mesh {mesh.group(1)} not found" in d for d in drawn):
            continue
        out.append(message)
    return out


def _report(args: argparse.Namespace, viewer: Any, exported: Path | None) -> None:
    if args.json:
        info = {
            "url": viewer.url,
            "token": viewer.token,
            "host": viewer.host,
            "port": viewer.port,
            "requested_port": viewer.requested_port,
            "robot": viewer.robot.name,
            "frame": viewer.frame,
            "q": viewer.q.tolist(),
            "show": args.show,
            "export": str(exported) if exported is not None else None,
            "reach": viewer.reach.summary() if viewer.reach is not None else None,
            "camera": viewer.camera.to_dict() if viewer.camera is not None else None,
            "warnings": viewer.warnings,
        }
        sys.stdout.write(json.dumps(info) + "\n")
    else:
        if exported is not None:
            print(f"wrote {exported}")
        print(f"robojac serve: {viewer.robot.name} at {viewer.url}")
        if not args.no_wait:
            print("press Ctrl-C to stop")
    sys.stdout.flush()


def _serve_until_signalled() -> None:
    """Block until SIGINT or SIGTERM; the server runs on its own thread meanwhile."""
    stop = threading.Event()
    handled = [signal.SIGINT, signal.SIGTERM]
    if hasattr(signal, "SIGHUP"):
        handled.append(signal.SIGHUP)
    previous = {}
    for sig in handled:
        previous[sig] = signal.signal(sig, lambda *_: stop.set())
    try:
        while not stop.wait(0.1):  # a signal is handled between waits: stop within 0.1 s
            pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
