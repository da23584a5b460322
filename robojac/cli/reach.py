"""``robojac reach`` (a reachability and capability map on Dask) and ``robojac place`` (where
to mount the robot for a task, from a map)."""

from __future__ import annotations

import argparse
import math
import sys

from robojac._io import format_number, format_table
from robojac.cli._common import (
    add_json_arg,
    add_robot_args,
    load_robot,
    number,
    print_json,
    seed,
    warn,
)


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return n


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return n


def _length(text: str) -> float:
    value = number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive length [m], got {text!r}")
    return value


def add_engine_args(p: argparse.ArgumentParser, default_workers: str) -> None:
    """``--workers N | --scheduler ADDRESS`` and ``--progress/--no-progress``."""
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=_positive,
        default=None,
        metavar="N",
        help=f"worker processes of a local Dask cluster (default: {default_workers})",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on an existing Dask cluster (tcp://HOST:PORT of `dask scheduler`)",
    )
    bar = p.add_mutually_exclusive_group()
    bar.add_argument(
        "--progress",
        dest="progress",
        action="store_true",
        default=None,
        help="progress bar on stderr (default: on a terminal)",
    )
    bar.add_argument("--no-progress", dest="progress", action="store_false")


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``reach`` to ``robojac``."""
    from robojac.reach import CHUNK_POSES, DEFAULT_RESTARTS

    p = sub.add_parser(
        "reach",
        help="reachability and capability map (IK per pose, on Dask)",
        description="Cut the workspace into voxels of side R, give each K orientations (the "
        "frame's z axis along directions spread over the sphere; angles about z for a planar "
        "robot), solve the IK of every pose and write DIR/reach.npz (poses, q), reach.json "
        "(summary), reach.h5 (Reuleaux's layout, with its capability map: per voxel the cone of "
        "reachable approach directions) and PNG plots. Finished chunks are kept in "
        "DIR/chunks: an interrupted run started again with the same arguments resumes.",
    )
    add_robot_args(p)
    p.add_argument(
        "--resolution",
        type=_length,
        default=0.05,
        metavar="R",
        help="voxel side [m] (default: 0.05)",
    )
    p.add_argument(
        "--orientations", type=_positive, default=50, metavar="K",
        help="approach directions (planar: angles) per voxel (default: 50)",
    )  # fmt: skip
    p.add_argument(
        "--rolls", type=_positive, default=1, metavar="N",
        help="turns about each approach direction (default: 1)",
    )  # fmt: skip
    p.add_argument(
        "--axes", default=None, metavar="A",
        help="x,y,z,rx,ry,rz (default; x,y,rz for a planar robot), x,y,rz or x,y,z",
    )  # fmt: skip
    p.add_argument(
        "--restarts", type=_count, default=DEFAULT_RESTARTS, metavar="N",
        help=f"IK restarts per pose (default: {DEFAULT_RESTARTS})",
    )  # fmt: skip
    p.add_argument(
        "--max-iterations", type=_positive, default=None, metavar="N",
        help="IK iterations per pose over all its starts (default: 50 a start)",
    )  # fmt: skip
    p.add_argument("--seed", type=seed, default=0, help="seed of the random restarts (default: 0)")
    p.add_argument(
        "--chunk-poses", type=_positive, default=CHUNK_POSES, metavar="N",
        help=f"poses per task, in whole blocks of voxels (default: {CHUNK_POSES})",
    )  # fmt: skip
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--overwrite", action="store_true",
        help="replace a map in DIR made with other arguments",
    )  # fmt: skip
    add_engine_args(p, "one per core")
    add_json_arg(p)
    p.set_defaults(handler=cmd_reach)

    p = sub.add_parser(
        "place",
        help="where to mount the robot for a task (inverse reachability, confirmed by IK)",
        description="Rank base placements on the floor (x, y, yaw) by how many of the task's "
        "poses the map says are reachable from there (then by manipulability), solve the IK "
        "of the task poses from the best candidates, and print the ranking and the confirmed "
        "best placement; writes a plot of the candidates (default DIR/place.png). A planar map "
        "refuses task poses off its plane (height above --floor, or tilt) by index.",
    )
    add_robot_args(p, frame=False)
    p.add_argument("--reach", required=True, metavar="DIR", help="a map written by robojac reach")
    p.add_argument(
        "--task", required=True, metavar="POSES.json",
        help="task poses: a list of 4x4 matrices or {position, rpy|quaternion|rotation}",
    )  # fmt: skip
    p.add_argument(
        "--yaw-steps", type=_positive, default=36, metavar="N", help="yaws tried (default: 36)"
    )
    p.add_argument(
        "--step", type=_length, default=None, metavar="M",
        help="grid step of base positions [m] (default: the map's resolution)",
    )  # fmt: skip
    p.add_argument("--floor", type=number, default=0.0, metavar="Z", help="floor height [m]")
    p.add_argument(
        "--confirm", type=_positive, default=5, metavar="N",
        help="best candidates confirmed with IK (default: 5)",
    )  # fmt: skip
    p.add_argument("--plot", default=None, metavar="PNG", help="plot file (default: DIR/place.png)")
    add_json_arg(p)
    p.set_defaults(handler=cmd_place)


def _capability_row(s: dict) -> tuple[str, str] | None:
    """The capability line of the table: the cones' (planar: arcs') mean half-angle over the
    voxels reached from some but not every direction, those reached from every direction, and
    the mean shape fit error; None for a position map."""
    kind = s.get("capability_kind")
    if kind not in ("cone", "arc"):
        return None
    mean = s["capability_cone_angle_mean_deg"]
    what = "cones" if kind == "cone" else "arcs"
    n = s["capability_voxels_cones"]
    text = f"{n} {what}, mean half-angle {mean:.1f} deg" if mean is not None else f"no {what}"
    every = "every direction" if kind == "cone" else "every angle"
    text += f"; {s['capability_voxels_all_directions']} voxels reached from {every}"
    if s["capability_cone_error_mean"] is not None:
        text += f", mean fit error {s['capability_cone_error_mean']:.3f}"
    return ("capability", text)


def format_reach(summary: dict) -> str:
    """The text ``robojac reach`` prints for a map's summary."""
    s = summary
    rows = [
        ("voxels", f"{s['voxels']} ({s['voxels_reachable']} reach a pose)"),
        ("poses", f"{s['poses']} ({s['orientations_per_voxel']} a voxel)"),
        ("reachable", f"{s['poses_reachable']} ({100 * s['fraction_reachable']:.2f}%)"),
        ("mean D of reached voxels", f"{s['index_mean_reachable_voxels']:.1f} %"),
        ("max manipulability", format_number(s["manipulability_max"])),
        ("reach bound", f"{format_number(s['radius'])} m about {s['base']}"),
        ("IK budget", f"{s['restarts']} restarts, tolerances {s['position_tolerance']:g} m, "
                      f"{s['orientation_tolerance']:g} rad, seed {s['seed']}"),
        ("wall time", f"{s['seconds']:.2f} s on {s['workers']} worker(s), {s['chunks']} chunks"
                      + (f" ({s['chunks_resumed']} resumed)" if s["chunks_resumed"] else "")),
        ("poses per second", f"{s['poses_per_second'] or 0.0:,.0f}"),
    ]  # fmt: skip
    cap = _capability_row(s)
    if cap is not None:
        rows.insert(4, cap)
    head = (
        f"reachability map of {s['robot']}: frame {s['frame']}, axes {','.join(s['axes'])}, "
        f"{s['resolution']:g} m voxels"
    )
    return head + "\n" + format_table(rows, ["", ""])


def cmd_reach(args: argparse.Namespace) -> int:
    from robojac.reach import reachability_map
    from robojac.reach_io import write_reach

    robot = load_robot(args)
    m = reachability_map(
        robot,
        resolution=args.resolution,
        orientations=args.orientations,
        frame=args.frame,
        axes=args.axes,
        rolls=args.rolls,
        workers=args.workers,
        scheduler=args.scheduler,
        restarts=args.restarts,
        max_iterations=args.max_iterations,
        seed=args.seed,
        chunk_poses=args.chunk_poses,
        checkpoint=args.out,
        overwrite=args.overwrite,
        progress=args.progress,
        notify=lambda line: print(line, file=sys.stderr, flush=True),
    )
    files = write_reach(m, args.out)
    summary = m.to_dict()
    if args.axes is None and len(summary["axes"]) > robot.dof:
        warn(
            f"{robot.name} has {robot.dof} degrees of freedom for a {len(summary['axes'])}-axis "
            "task: most poses are out of reach by construction; --axes x,y,z maps positions only"
        )
    if args.json:
        print_json({**summary, "files": {k: str(v) for k, v in files.items()}})
        return 0
    print(format_reach(summary))
    print(f"\nwrote {', '.join(str(p) for p in files.values())}")
    return 0


def cmd_place(args: argparse.Namespace) -> int:
    from pathlib import Path

    from robojac._io import atomic_write_bytes
    from robojac.place import place, plot_placement, read_task
    from robojac.reach_io import read_reach

    m = read_reach(args.reach)
    robot = load_robot(args)
    tasks = read_task(args.task)
    result = place(
        robot, m, tasks, yaw_steps=args.yaw_steps, step=args.step, floor=args.floor,
        confirm=args.confirm,
    )  # fmt: skip
    plot = Path(args.plot) if args.plot else Path(args.reach) / "place.png"
    atomic_write_bytes(plot, plot_placement(result, tasks))
    if args.json:
        print_json({**result.to_dict(), "plot": str(plot)})
        return 0
    b = result.best
    rows = [
        (
            "*" if p is b else "",
            format_number(p.x, 3),
            format_number(p.y, 3),
            f"{math.degrees(p.yaw):.0f}",
            f"{p.map_reached}/{result.tasks}",
            f"{p.reached}/{result.tasks}",
            format_number(p.manipulability or 0.0),
        )
        for p in result.ranking
    ]
    print(
        f"base placements for {result.robot} ({result.frame}), {result.tasks} task poses, "
        f"{len(result.candidates)} candidates on the floor z = {result.floor:g} m"
    )
    print(format_table(rows, ["", "x [m]", "y [m]", "yaw [deg]", "map", "IK", "manipulability"]))
    print(
        f"\nbest: x = {b.x:.4g} m, y = {b.y:.4g} m, yaw = {math.degrees(b.yaw):.1f} deg: "
        f"{b.reached} of {result.tasks} task poses reached by IK"
    )
    print(f"wrote {plot}")
    return 0
