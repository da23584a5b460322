"""The control channel: browsers move the robot, Python computes and every page follows.

A page of the served viewer opens the websocket ``/control`` and exchanges JSON text messages
with :class:`ControlChannel`:

* browser -> Python: ``{"type": "pose", "q": {DOF: value, ...}, "seq": n}`` (joint positions
  in user coordinates, keyed by :attr:`robojac.Robot.dof_names`; missing ones keep their
  value), ``{"type": "ik", "target": {"x", "y", "z", "roll", "pitch", "yaw"}, "mode":
  "solve" | "drag", "seq": n}`` (metres, radians, ``R = Rz(yaw) Ry(pitch) Rx(roll)`` as
  ``robojac ik --rpy``), ``{"type": "overlay", "name": ..., "visible": bool}``,
  ``{"type": "reset"}``; ``{"type": "overlay", "name": "reach", ...}`` toggles a reachability
  map shown with :meth:`robojac.Viewer.show_reach` (the state's ``reach`` holds its summary and
  legend, None without a map);
* Python -> browser: ``{"type": "init", ...}`` once (the robot, its sliders, the page's id),
  ``{"type": "state", ...}`` after every change (the pose, the readouts, the IK target and
  status, the overlays shown), ``{"type": "error", "message": ...}`` to the page whose message
  was refused.

A closed-chain robot (``robot.loops``) has a slider per actuated joint; its passive joints are
listed (``"passive": true``, disabled) and follow by assembly: a pose moves the actuators, the
loops are closed again from the pose shown, and where they cannot be the robot stays and the
state's ``status`` says why. The state's ``q`` is every tree joint's position; ``q_text`` names
every joint (``--q a1=...,rho1=...``).

Every message is validated before it reaches the robot: an unknown joint, a mimic follower, a
non-number or a non-finite number refuses the message (an ``error`` reply); a joint position
outside the limits is clipped to them (the state says which were). Nothing a browser sends can
stop the server.

Newest wins: the server thread only files requests; one worker thread computes. A pose or an
IK target replaces the one still waiting (a slider storm is never queued: the robot jumps to
the newest pose), overlay toggles are kept per overlay, and the state sent after each
computation is the one of the pose shown. So every page shows the same pose, the last one
asked for, as soon as the worker is free.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import math
import sys
import threading
import traceback
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robojac.exceptions import InvalidArgument
from robojac.model import Robot
from robojac.viewer.server import write_quietly

if TYPE_CHECKING:
    from robojac.viewer.viewer import Viewer

TOGGLES = ("screws", "frames", "ellipsoid", "lost")
"""Overlays the page can switch on and off."""

IK_FIELDS = ("x", "y", "z", "roll", "pitch", "yaw")
"""The IK target's fields: position [m], then roll, pitch, yaw [rad] (URDF rpy)."""

READOUTS = (
    "rank",
    "singular",
    "manipulability",
    "sigma_min",
    "condition_number",
    "lost",
    "position",
    "rpy",
)
"""The page's live readouts, in the order shown."""

DRAG_RESTARTS = 2
"""Restarts of an IK solve while the handle is dragged (the pose stays near the current one,
and the next drag event comes soon); a press of ``solve`` uses :func:`robojac.solve_ik`'s
default."""

SOLVE_MAX_TIME = 2.0
"""Time budget [s] of one IK solve from the page."""

SOLVE_KINEMATICS = "pinocchio"
"""The page's IK solves run :func:`robojac.solve_ik`'s Pinocchio loop, not its compiled kernel:
a first solve on a fresh install compiles the kernel for minutes (75-330 s measured on a loaded
2-core machine), which a live page must not wait for (the loop solves a UR5 target in a
fraction of a second; ``max_time`` bounds it)."""


class InvalidMessage(InvalidArgument):
    """A browser's control message that is refused (the reason goes back to that page)."""


# --------------------------------------------------------------------------------------------
# Validation of what browsers send


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidMessage(f"{what} must be a number, got {json.dumps(value)[:40]}")
    x = float(value)
    if not math.isfinite(x):
        raise InvalidMessage(f"{what} must be finite, got {x}")
    return x


def slider_ranges(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(dof,) lower and upper ends [rad or m] of each degree of freedom's slider: the joint's
    limits, or -pi..pi for an angle without limits (continuous joints) and -1..1 m for an
    unlimited translation."""
    lower, upper = robot.lower, robot.upper
    angular = np.array([_is_angle(robot, name) for name in robot.dof_names], dtype=bool)
    span = np.where(angular, math.pi, 1.0)
    lo = np.where(np.isfinite(lower), lower, -span)
    hi = np.where(np.isfinite(upper), upper, span)
    return lo, hi


def _is_angle(robot: Robot, dof: str) -> bool:
    name, _, part = dof.partition(".")
    joint = robot.joint(name) if name in robot.joint_names else None
    if joint is None:
        return True
    if joint.type in ("revolute", "continuous"):
        return True
    if joint.type == "prismatic":
        return False
    # free-flyer: x y z then a rotation vector; planar: x y then an angle
    return part not in ("x", "y", "z")


def parse_pose(robot: Robot, q: Any, current: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Joint positions from a browser's ``q``: a dict ``{dof name: value}`` (missing names keep
    their ``current`` value) or a list of ``dof`` numbers.

    Returns:
        ((dof,) joint positions clipped into the limits, names of the clipped ones).

    Raises:
        InvalidMessage: unknown name (or a mimic follower), not a number, not finite, wrong
            length.
    """
    if robot.loops is not None:
        return _parse_actuated(robot, q, current)
    out = np.array(current, dtype=float)
    names = robot.dof_names
    if isinstance(q, dict):
        index = {n: i for i, n in enumerate(names)}
        for key, value in q.items():
            if key not in index:
                follower = next((j for j in robot.joints if j.name == key and j.mimic), None)
                if follower is not None:
                    raise InvalidMessage(
                        f"joint {key!r} is a mimic joint following {follower.mimic.leader!r}; "
                        "move its leader instead"
                    )
                raise InvalidMessage(f"robot {robot.name!r} has no joint {str(key)[:60]!r}")
            out[index[key]] = _number(value, f"joint {key!r}")
    elif isinstance(q, list):
        if len(q) != robot.dof:
            raise InvalidMessage(f"expected {robot.dof} joint positions, got {len(q)}")
        for i, value in enumerate(q):
            out[i] = _number(value, f"joint {names[i]!r}")
    else:
        raise InvalidMessage("'q' must be an object {joint: value} or a list of numbers")
    lower, upper = robot.lower, robot.upper
    clipped = np.clip(out, lower, upper)
    moved = [names[i] for i in np.flatnonzero(clipped != out)]
    return clipped, moved


def _parse_actuated(robot: Robot, q: Any, current: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """:func:`parse_pose` of a closed-chain robot: only the actuated joints move (a dict of
    some of them, or a list of all in ``loops.actuated`` order); the result is ``current``
    (dof,) with the actuated entries replaced, clipped to their limits (the passive entries
    are stale until the loops are closed again)."""
    loops = robot.loops
    out = np.array(current, dtype=float)
    index = {n: int(i) for n, i in zip(loops.actuated, loops.actuated_index)}
    if isinstance(q, dict):
        for key, value in q.items():
            if key not in index:
                if key in robot.dof_names:
                    raise InvalidMessage(
                        f"joint {key!r} is passive: the loops move it; move an actuated joint "
                        f"({', '.join(loops.actuated)})"
                    )
                raise InvalidMessage(f"robot {robot.name!r} has no joint {str(key)[:60]!r}")
            out[index[key]] = _number(value, f"joint {key!r}")
    elif isinstance(q, list):
        if len(q) != len(loops.actuated):
            raise InvalidMessage(
                f"expected {len(loops.actuated)} actuated joint positions "
                f"({', '.join(loops.actuated)}), got {len(q)}"
            )
        for name, value in zip(loops.actuated, q):
            out[index[name]] = _number(value, f"joint {name!r}")
    else:
        raise InvalidMessage("'q' must be an object {joint: value} or a list of numbers")
    a_idx = loops.actuated_index
    clipped = out.copy()
    clipped[a_idx] = np.clip(out[a_idx], robot.lower[a_idx], robot.upper[a_idx])
    moved = [robot.dof_names[i] for i in a_idx if clipped[i] != out[i]]
    return clipped, moved


def parse_target(target: Any) -> np.ndarray:
    """(6,) ``x y z roll pitch yaw`` [m, rad] from a browser's ``{"x": ..., ...}``.

    Raises:
        InvalidMessage: a field missing, unknown, not a number or not finite.
    """
    if not isinstance(target, dict):
        raise InvalidMessage("'target' must be an object with x, y, z, roll, pitch, yaw")
    unknown = sorted(set(target) - set(IK_FIELDS))
    if unknown:
        raise InvalidMessage(
            f"unknown target field {unknown[0][:40]!r}; use {', '.join(IK_FIELDS)}"
        )
    missing = [k for k in IK_FIELDS if k not in target]
    if missing:
        raise InvalidMessage(f"target field {missing[0]!r} missing")
    return np.array([_number(target[k], f"target {k}") for k in IK_FIELDS])


def target_se3(target: np.ndarray) -> pin.SE3:
    """The pose of a (6,) ``x y z roll pitch yaw`` target (``robojac ik --rpy``'s rotation)."""
    R = pin.rpy.rpyToMatrix(float(target[3]), float(target[4]), float(target[5]))
    return pin.SE3(R, np.asarray(target[:3], dtype=float))


# --------------------------------------------------------------------------------------------
# What the page shows


def _g(x: float | None) -> str:
    """A readout number: 6 significant digits (``inf``, ``nan`` as such)."""
    if x is None:
        return "-"
    return f"{float(x):.6g}"


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else float(x)


def q_text(q: np.ndarray, robot: Robot | None = None) -> str:
    """Joint positions as ``robojac --q`` text: comma-separated, each number in full (it reads
    back to the same float). For a closed-chain ``robot``, every joint as ``name=value`` (the
    assembly shown, whatever branch: ``--q`` checks it closed instead of assembling)."""
    if robot is not None and robot.loops is not None:
        return ",".join(f"{n}={float(v)!r}" for n, v in zip(robot.dof_names, q))
    return ",".join(repr(float(v)) for v in q)


def readouts(robot: Robot, q: np.ndarray, frame: str) -> dict[str, Any]:
    """The page's readouts at ``q``: the numbers of :func:`robojac.singularity` (its default
    reference and task, as ``robojac singularity ROBOT --q Q`` prints them) and the frame's
    position [m] and rpy [rad] in the world.

    Returns:
        ``{"text": {readout: text}, "values": {readout: number or list}}``; each text starts
        with the number, to 6 significant digits.
    """
    from robojac.singularity import singularity

    M = robot.transform_frame_to_world(q, frame)
    position = M.translation.copy()
    rpy = np.asarray(pin.rpy.matrixToRpy(M.rotation)).reshape(3)
    text: dict[str, str] = {
        "position": ", ".join(_g(v) for v in position) + " m",
        "rpy": ", ".join(_g(v) for v in rpy) + " rad",
    }
    values: dict[str, Any] = {"position": position.tolist(), "rpy": rpy.tolist()}
    if robot.nv == 0:  # nothing moves: no Jacobian (Pinocchio's crashes without joints)
        for name in READOUTS[:6]:
            text[name] = "- (no joints)"
            values[name] = None
        return {"text": text, "values": values}
    if robot.loops is not None:  # the closed chain's report, at the assembly shown
        from robojac.loops import check_closed

        report = singularity(robot, check_closed(robot, q), frame=frame)
    else:
        report = singularity(robot, q, frame=frame)
    k = report.singular_values.size
    lost = [d.text for d in report.lost_directions]
    text |= {
        "rank": f"{report.rank} of {k}",
        "singular": "yes" if report.singular else "no",
        "manipulability": _g(report.manipulability),
        "sigma_min": _g(report.distance_to_singularity),
        "condition_number": _g(report.condition_number),
        "lost": f"{len(lost)}" + (": " + "; ".join(lost) if lost else " (none)"),
    }
    values |= {
        "rank": int(report.rank),
        "singular": bool(report.singular),
        "manipulability": float(report.manipulability),
        "sigma_min": float(report.distance_to_singularity),
        "condition_number": _finite(report.condition_number),
        "lost": lost,
    }
    return {"text": text, "values": values}


def joint_table(robot: Robot) -> list[dict[str, Any]]:
    """The page's sliders: one per degree of freedom (name, slider range, whether an angle),
    and one per mimic follower (disabled, moved by its leader: ``value = multiplier *
    leader + offset``)."""
    lo, hi = slider_ranges(robot)
    rows: list[dict[str, Any]] = []
    if robot.loops is not None:
        return _closed_joint_table(robot, lo, hi)
    for i, name in enumerate(robot.dof_names):
        rows.append(
            {
                "name": name,
                "index": i,
                "min": float(lo[i]),
                "max": float(hi[i]),
                "angle": _is_angle(robot, name),
            }
        )
    index = {n: i for i, n in enumerate(robot.dof_names)}
    for joint in robot.joints:
        if joint.mimic is None or joint.mimic.leader not in index:
            continue
        m = joint.mimic
        i = index[m.leader]
        ends = sorted((m.multiplier * lo[i] + m.offset, m.multiplier * hi[i] + m.offset))
        rows.append(
            {
                "name": joint.name,
                "leader": m.leader,
                "multiplier": m.multiplier,
                "offset": m.offset,
                "min": float(ends[0]),
                "max": float(ends[1]),
                "angle": joint.type in ("revolute", "continuous"),
            }
        )
    return rows


def _closed_joint_table(robot: Robot, lo: np.ndarray, hi: np.ndarray) -> list[dict[str, Any]]:
    """:func:`joint_table` of a closed chain: a slider per actuated joint, then the passive
    joints (disabled, ``"passive": true``: the loops move them). ``index`` is the joint's
    position in the tree's user coordinates (the state's ``q``)."""
    loops = robot.loops
    rows: list[dict[str, Any]] = []
    for passive, indices in ((False, loops.actuated_index), (True, loops.passive_index)):
        for i in indices:
            name = robot.dof_names[i]
            row = {
                "name": name,
                "index": int(i),
                "min": float(lo[i]),
                "max": float(hi[i]),
                "angle": _is_angle(robot, name),
            }
            if passive:
                row["passive"] = True
            rows.append(row)
    return rows


# --------------------------------------------------------------------------------------------
# The channel


@dataclass
class _Pending:
    """What waits for the worker: the newest motion (pose, IK target or reset) and the newest
    visibility asked for each overlay."""

    motion: dict[str, Any] | None = None
    overlays: dict[str, bool] = field(default_factory=dict)
    refresh: bool = False  # Python moved the robot: send the state again

    def empty(self) -> bool:
        return self.motion is None and not self.overlays and not self.refresh


def _errors(result: Any) -> str:
    """The residual errors of an IK result that did not succeed, for the status line."""
    errors = []
    if result.position_error is not None:
        errors.append(f"position error {result.position_error:.3g} m")
    if result.orientation_error is not None:
        errors.append(f"orientation error {result.orientation_error:.3g} rad")
    return ", ".join(errors)


class ControlChannel:
    """The browsers' control channel of one :class:`robojac.Viewer` (see the module docstring).

    The ``opened``/``received``/``closed``/``shutdown`` methods run on the server thread;
    :meth:`refresh`, :meth:`on_change` from any thread; the computing on the worker thread.

    Attributes:
        computed: number of motions computed (for the load tests: fewer than received when
            stale ones were dropped).
        received_motions: number of motions received.
    """

    def __init__(self, viewer: Viewer, start: np.ndarray) -> None:
        self._viewer = weakref.ref(viewer)  # the worker keeps no viewer alive
        self.start = np.array(start, dtype=float)
        self.computed = 0
        self.received_motions = 0
        self._sockets: dict[Any, int] = {}  # websocket -> page id (server thread only)
        self._ids = itertools.count(1)
        self._pending = _Pending()
        self._wake = threading.Condition()
        self._stopped = False
        self._callbacks: list[Callable[[np.ndarray], None]] = []
        self._state: dict[str, Any] | None = None  # the last state sent
        self._target: np.ndarray | None = None  # the IK target; None: at the tool
        self._ik_status = ""
        self._status = ""  # why the last pose asked for was not shown (a closed chain's)
        self._shown: dict[str, bool] = dict.fromkeys(TOGGLES, False)
        self._reach_shown = False  # the reachability map's toggle (once a map is shown)
        self._init = {
            "type": "init",
            "robot": viewer.robot.name,
            "frame": viewer.frame,
            "joints": joint_table(viewer.robot),
            "overlays": list(TOGGLES),
            "ik_fields": list(IK_FIELDS),
            "readouts": list(READOUTS),
        }
        self._worker = threading.Thread(target=self._run, name="robojac-viewer-control")
        self._worker.daemon = True
        self._worker.start()

    @property
    def viewer(self) -> Viewer:
        viewer = self._viewer()
        if viewer is None:
            raise RuntimeError("the viewer is gone")
        return viewer

    # -- Python side ---------------------------------------------------------------------------

    @property
    def pages(self) -> int:
        """Number of pages connected to the control channel now."""
        return len(self._sockets)

    def on_change(self, callback: Callable[[np.ndarray], None]) -> None:
        self._callbacks.append(callback)

    def remove_callback(self, callback: Callable[[np.ndarray], None]) -> None:
        with contextlib.suppress(ValueError):
            self._callbacks.remove(callback)

    def refresh(self, overlays: dict[str, bool] | None = None) -> None:
        """Python changed the scene: send every page the state again (from the worker)."""
        with self._wake:
            if overlays:
                self._shown.update({k: v for k, v in overlays.items() if k in TOGGLES})
                if "reach" in overlays:
                    self._reach_shown = bool(overlays["reach"])
            self._target = None
            self._pending.refresh = True
            self._wake.notify()

    def stop(self, timeout: float = 2.0) -> None:
        with self._wake:
            self._stopped = True
            self._wake.notify()
        if self._worker.is_alive() and threading.current_thread() is not self._worker:
            self._worker.join(timeout)

    # -- server thread -------------------------------------------------------------------------

    def opened(self, ws: Any) -> None:
        page = next(self._ids)
        self._sockets[ws] = page
        init = {**self._init, "page": page, "size": self.viewer._size()}
        write_quietly(ws, json.dumps(init))
        if self._state is not None:
            write_quietly(ws, json.dumps(self._state))
        else:
            self.refresh()

    def closed(self, ws: Any) -> None:
        self._sockets.pop(ws, None)

    def shutdown(self) -> list[Any]:
        """The sockets to close (the server is stopping); the worker stops."""
        sockets = list(self._sockets)
        self._sockets.clear()
        with self._wake:
            self._stopped = True
            self._wake.notify()
        return sockets

    def received(self, ws: Any, message: str | bytes) -> None:
        try:
            self._file(self._sockets.get(ws, 0), message)
        except InvalidMessage as exc:
            write_quietly(ws, json.dumps({"type": "error", "message": str(exc)}))
        except Exception as exc:  # never let a message take the server down
            write_quietly(ws, json.dumps({"type": "error", "message": f"refused: {exc}"}))

    def _file(self, page: int, message: str | bytes) -> None:
        if isinstance(message, bytes):
            raise InvalidMessage("control messages are JSON text")
        try:
            data = json.loads(message, parse_constant=_refuse_constant)
        except ValueError as exc:
            raise InvalidMessage(f"not JSON: {exc}") from None
        if not isinstance(data, dict):
            raise InvalidMessage("a control message is a JSON object with a 'type'")
        kind = data.get("type")
        seq = data.get("seq", 0)
        if isinstance(seq, bool) or not isinstance(seq, int):
            raise InvalidMessage("'seq' must be an integer")
        robot = self.viewer.robot
        if kind == "pose":
            # validated now against the shown pose for the error reply; the worker applies
            # the dict again to the pose it then shows (other pages may have moved it)
            parse_pose(robot, data.get("q"), self.viewer._q)
            motion = {"kind": "pose", "q": data["q"], "page": page, "seq": seq}
        elif kind == "ik":
            mode = data.get("mode", "solve")
            if mode not in ("solve", "drag"):
                raise InvalidMessage("'mode' must be 'solve' or 'drag'")
            target = parse_target(data.get("target"))
            motion = {"kind": "ik", "target": target, "mode": mode, "page": page, "seq": seq}
        elif kind == "reset":
            motion = {"kind": "reset", "page": page, "seq": seq}
        elif kind == "overlay":
            name, visible = data.get("name"), data.get("visible")
            if name == "reach" and self.viewer.reach is None:
                raise InvalidMessage("no reachability map is shown (serve --reach DIR)")
            if name not in TOGGLES and name != "reach":
                raise InvalidMessage(
                    f"unknown overlay {str(name)[:40]!r}; use {', '.join(TOGGLES)}"
                )
            if not isinstance(visible, bool):
                raise InvalidMessage("'visible' must be true or false")
            with self._wake:
                self._pending.overlays[name] = visible
                self._wake.notify()
            return
        else:
            raise InvalidMessage(
                f"unknown message type {str(kind)[:40]!r}; use pose, ik, overlay or reset"
            )
        with self._wake:
            self.received_motions += 1
            self._pending.motion = motion  # newest wins: a waiting one is dropped
            self._wake.notify()

    def _broadcast(self, text: str) -> None:
        for ws in list(self._sockets):
            write_quietly(ws, text)

    # -- worker thread -------------------------------------------------------------------------

    def _run(self) -> None:
        while True:
            with self._wake:
                while self._pending.empty() and not self._stopped:
                    self._wake.wait()
                if self._stopped:
                    return
                pending, self._pending = self._pending, _Pending()
            if self._viewer() is None:
                return
            try:
                self._compute(pending)
            except Exception:  # a bug must not end the worker: say it, keep serving
                print("robojac viewer: control request failed:", file=sys.stderr)
                traceback.print_exc()

    def _compute(self, pending: _Pending) -> None:
        viewer = self.viewer
        motion = pending.motion
        moved = False
        clipped: list[str] = []
        with viewer._lock:
            for name, visible in pending.overlays.items():
                if name == "reach":
                    viewer._show_reach_quietly(visible)
                    self._reach_shown = visible
                    continue
                if visible:
                    viewer._show_quietly(name)
                else:
                    viewer._hide_quietly(name)
                self._shown[name] = visible
            if motion is not None:
                self.computed += 1
                kind = motion["kind"]
                self._status = ""
                if kind == "pose":
                    q, clipped = parse_pose(viewer.robot, motion["q"], viewer._q)
                    self._target, self._ik_status = None, ""
                    q = self._assembled(q)
                elif kind == "reset":
                    q = self.start.copy()
                    self._target, self._ik_status = None, ""
                else:
                    q = self._solve(motion["target"], motion["mode"])
                viewer._display_quietly(q)
                moved = True
            state = self._state_message(motion, clipped)
        self._state = state
        text = json.dumps(state)
        viewer.server.call_soon(self._broadcast, text)
        if moved:
            for callback in list(self._callbacks):
                try:
                    callback(viewer.q)
                except Exception:
                    print("robojac viewer: an on_change callback failed:", file=sys.stderr)
                    traceback.print_exc()

    def _assembled(self, q: np.ndarray) -> np.ndarray:
        """A closed chain's pose asked for (its actuators in ``q``) with the loops closed,
        continuing from the pose shown; where it cannot be assembled, the pose shown (the
        status says why). An open chain's ``q`` as it is."""
        viewer = self.viewer
        loops = viewer.robot.loops
        if loops is None:
            return q
        from robojac.loops import AssemblyError, assemble

        try:
            return assemble(viewer.robot, q[loops.actuated_index], start=viewer._q).joints
        except AssemblyError as exc:
            self._status = f"not moved: {exc}"
            return viewer._q.copy()

    def _solve(self, target: np.ndarray, mode: str) -> np.ndarray:
        """Solve IK for ``target`` from the pose shown; the solution, or the best effort (the
        status says which)."""
        import robojac

        viewer = self.viewer
        if viewer.robot.loops is not None:
            return self._solve_closed(target, mode)
        options: dict[str, Any] = {"max_time": SOLVE_MAX_TIME, "kinematics": SOLVE_KINEMATICS}
        if mode == "drag":
            options["restarts"] = DRAG_RESTARTS
        result = robojac.solve_ik(
            viewer.robot, target_se3(target), frame=viewer.frame, q0=viewer._q, **options
        )
        self._target = np.array(target, dtype=float)
        if result.success:
            self._ik_status = "solved"
        else:
            why = {
                "unreachable": "out of reach",
                "stalled": "the solver stalled",
                "max_time": "out of time",
                "max_iterations": "out of iterations",
            }.get(result.status, result.status)
            self._ik_status = f"not solved ({why}): best effort shown, {_errors(result)}"
        return np.asarray(result.q, dtype=float)

    def _solve_closed(self, target: np.ndarray, mode: str) -> np.ndarray:
        """IK of a closed chain (:func:`robojac.parallel.solve_closed_ik`, from the pose
        shown, with the open chain's time budget and drag restarts): the assembled solution,
        or the best effort (the status says which)."""
        from robojac.loops import check_closed
        from robojac.parallel import solve_closed_ik

        viewer = self.viewer
        robot = viewer.robot
        options: dict[str, Any] = {"max_time": SOLVE_MAX_TIME}
        if mode == "drag":
            options["restarts"] = DRAG_RESTARTS
        result = solve_closed_ik(
            robot,
            target_se3(target),
            frame=viewer.frame,
            q0=check_closed(robot, viewer._q),
            **options,
        )
        self._target = np.array(target, dtype=float)
        if result.success:
            self._ik_status = "solved"
        else:
            self._ik_status = f"not solved ({result.status}): best effort shown, {_errors(result)}"
        return robot.as_array(result.joints)

    def _state_message(self, motion: dict[str, Any] | None, clipped: list[str]) -> dict:
        viewer = self.viewer
        q = viewer._q
        data = readouts(viewer.robot, q, viewer.frame)
        target = self._target
        if target is None:  # the handle sits at the tool
            target = np.concatenate([data["values"]["position"], data["values"]["rpy"]])
        followers = {}
        for row in self._init["joints"]:
            if "leader" in row:
                lead = q[viewer.robot.dof_names.index(row["leader"])]
                followers[row["name"]] = row["multiplier"] * float(lead) + row["offset"]
        return {
            "type": "state",
            "q": q.tolist(),
            "q_text": q_text(q, viewer.robot),
            "status": self._status,
            "followers": followers,
            "readouts": data["text"],
            "values": data["values"],
            "target": [float(v) for v in target],
            "ik_status": self._ik_status,
            "overlays": dict(self._shown),
            "reach": _reach_state(viewer, self._reach_shown),
            "clipped": clipped,
            "page": motion["page"] if motion else 0,
            "seq": motion["seq"] if motion else 0,
        }


def _reach_state(viewer: Viewer, shown: bool) -> dict[str, Any] | None:
    """The state's reachability map: None without one, else its summary (counts, legend) and
    whether it is shown."""
    cloud = viewer.reach
    if cloud is None:
        return None
    return {**cloud.summary(), "visible": bool(shown)}


def _refuse_constant(name: str) -> float:
    raise InvalidMessage(f"{name} is not a number a control message may hold")
