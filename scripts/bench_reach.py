#!/usr/bin/env python
"""Benchmark ``robojac reach``: a whole map's wall time, the time per reachable and per
unreachable pose, Robotics Toolbox ``ik_LM`` on a sample of the same poses (extrapolated to the
map, as a ratio of core-seconds measured in the same run), and the false-negative rate (poses
marked unreachable that a high-budget solve reaches).

Steps (one run; every figure below comes from this run):

1. The map: ``reachability_map(robot, resolution, orientations, workers=N)`` on a Dask
   ``LocalCluster`` of N worker processes (default one per core), the cluster's start
   included in the wall time. Core-seconds: the CPU time the worker processes used (from their
   start) plus this process's, measured; wall time x N is printed too (an upper bound that
   counts a worker waiting for a shared core as busy).
2. Per-pose times, in this process (one thread): ``robojac.reach.reachable`` with the map's
   budget on a random sample of the map's reachable poses, and on one of its unreachable poses
   in voxels whose centre the position pre-pass reaches (those are solved in full), and the
   pre-pass cost per voxel it rules out.
3. RTB ``ik_LM`` (C++; ``joint_limits=True``, ``slimit = restarts + 1`` searches of
   ``ilimit = 50`` iterations, ``tol = 1e-14`` on ``E = 0.5 e^T e``, about the same accuracy as
   robojac's 1e-6 m / 1e-6 rad) on ``--rtb-n`` poses drawn uniformly from the map's poses,
   each answer judged by the same independent Pinocchio check; its mean time per pose times the
   map's pose count is its extrapolated core-seconds. robojac's core-seconds for the whole map
   (step 1) over that gives the ratio.
4. False negatives: ``--fn-n`` poses drawn from those marked unreachable in voxels that reach
   at least one pose (the hard ones: poses of voxels out of reach are not asked), solved again
   with ``--fn-restarts`` restarts and another seed; the fraction reached is the
   false-negative rate, with a Wilson 95% interval.

The machine may be shared: the figures are what this run measured.

Usage::

    .venv/bin/python scripts/bench_reach.py                     # UR5 tool0, 0.05 m, 50
    .venv/bin/python scripts/bench_reach.py --resolution 0.1 --orientations 20  # quicker
    .venv/bin/python scripts/bench_reach.py --resolution 0.025  # the moonshot
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # "this process, one thread" (before numba)

import numpy as np

import robojac
from robojac.engine import default_workers
from robojac.reach import reachability_map, reachable

sys.path.insert(0, str(Path(__file__).resolve().parent))


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def poses_of(m, v: np.ndarray, k: np.ndarray) -> np.ndarray:
    T = np.tile(np.eye(4), (len(v), 1, 1))
    T[:, :3, :3] = m.rotations[k]
    T[:, :3, 3] = m.centers[v]
    return T


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="ur5")
    ap.add_argument("--frame", default="tool0")
    ap.add_argument("--resolution", type=float, default=0.05)
    ap.add_argument("--orientations", type=int, default=50)
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--sample", type=int, default=2000, help="poses per per-pose timing")
    ap.add_argument("--rtb-n", type=int, default=1000)
    ap.add_argument("--fn-n", type=int, default=1000)
    ap.add_argument("--fn-restarts", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the figures here")
    args = ap.parse_args(argv)

    robot = robojac.load(args.robot)
    rng = np.random.default_rng(args.seed)
    # warm the compiled kernel (and numba's cache) before any timing
    reachable(robot, np.tile(np.eye(4), (4, 1, 1)), args.frame, restarts=1)

    # 1. the whole map on a local cluster
    from robojac.engine import Engine

    t0 = time.perf_counter()
    c0 = time.process_time()
    with Engine(workers=args.workers) as engine:
        m = reachability_map(
            robot,
            resolution=args.resolution,
            orientations=args.orientations,
            frame=args.frame,
            client=engine.client,
            progress=sys.stderr.isatty(),
        )
        # the CPU the worker processes used (start-up included) and this process's
        worker_cpu = sum(engine.client.run(time.process_time).values())
        workers = engine.workers
    wall = time.perf_counter() - t0
    client_cpu = time.process_time() - c0
    s = m.to_dict()
    bound = wall * workers
    core_s = worker_cpu + client_cpu
    print(
        f"{args.robot} {m.frame}: {args.resolution} m, {args.orientations} orientations: "
        f"{m.voxels} voxels, {m.poses} poses, {s['poses_reachable']} reachable "
        f"({100 * m.fraction_reachable:.2f}%)"
    )
    print(
        f"  map: {wall:.1f} s wall on {workers} worker processes (cluster start included), "
        f"{m.poses / wall:,.0f} poses/s; CPU {core_s:.1f} core-s (workers {worker_cpu:.1f}, "
        f"client {client_cpu:.1f}; wall x workers {bound:.1f})"
    )

    # 2. per-pose costs in this process, with the map's budget
    budget = {k: m.budget[k] for k in ("restarts", "max_iterations", "seed")}
    vr, kr = np.nonzero(m.reachable)
    solved_vox = m.index > 0
    vu, ku = np.nonzero(~m.reachable & solved_vox[:, None])
    pick = rng.choice(len(vr), min(args.sample, len(vr)), replace=False)
    t = time.perf_counter()
    r = reachable(robot, poses_of(m, vr[pick], kr[pick]), m.frame, **budget)
    per_reach = (time.perf_counter() - t) / len(pick)
    per_unreach = float("nan")
    if len(vu):
        pu = rng.choice(len(vu), min(args.sample // 2, len(vu)), replace=False)
        t = time.perf_counter()
        ru = reachable(robot, poses_of(m, vu[pu], ku[pu]), m.frame, **budget)
        per_unreach = (time.perf_counter() - t) / len(pu)
    out_vox = np.flatnonzero(~solved_vox)
    per_pre = float("nan")
    if len(out_vox):
        pv = rng.choice(out_vox, min(args.sample, len(out_vox)), replace=False)
        t = time.perf_counter()
        reachable(robot, m.centers[pv], m.frame, "x,y,z", **{**budget, "seed": budget["seed"] + 1})
        per_pre = (time.perf_counter() - t) / len(pv)
    print(
        f"  per pose (this process, one thread): reachable {1e6 * per_reach:.1f} us "
        f"({r.reachable.mean():.3f} re-solved), unreachable {1e6 * per_unreach:.1f} us "
        f"({0 if not len(vu) else ru.reachable.mean():.3f} re-solved); a voxel ruled out by "
        f"the position pre-pass {1e6 * per_pre:.1f} us ({len(out_vox)} voxels)"
    )

    # 3. RTB ik_LM on a uniform sample of the map's poses
    from bench_ik import check, rtb_solver, urdf_without_geometry

    rtb = {"note": ""}
    tool = robot.with_tool(m.frame)
    ets, note = rtb_solver(tool, urdf_without_geometry(tool))
    if ets is None:
        rtb["note"] = note
        print(f"  RTB ik_LM: skipped ({note})")
    else:
        n = min(args.rtb_n, m.poses)
        flat = rng.choice(m.poses, n, replace=False)
        v, k = np.divmod(flat, m.reachable.shape[1])
        T = poses_of(m, v, k)
        import pinocchio as pin

        times, ok_rtb = [], []
        for Tk in T:
            q0 = robot.random_configuration(rng)
            t = time.perf_counter()
            sol = ets.ik_LM(
                Tk, q0=q0[: ets.n], ilimit=50, slimit=m.budget["restarts"] + 1, tol=1e-14,
                joint_limits=True,
            )  # fmt: skip
            times.append(time.perf_counter() - t)
            q = np.zeros(robot.dof)
            q[: ets.n] = sol.q
            ok_rtb.append(check(tool, q, pin.SE3(Tk)))
        t = time.perf_counter()
        ours = reachable(robot, T, m.frame, **budget)
        ours_per = (time.perf_counter() - t) / n
        rtb_per = float(np.mean(times))
        rtb_core = rtb_per * m.poses
        ok_rtb = np.array(ok_rtb)
        truth = m.reachable[v, k]
        rtb.update(
            per_pose_us=1e6 * rtb_per, extrapolated_core_seconds=rtb_core,
            robojac_sample_per_pose_us=1e6 * ours_per, ratio_core_seconds=core_s / rtb_core,
            ratio_wall_x_workers=bound / rtb_core,
            ratio_same_sample=ours_per / rtb_per, rtb_success=float(ok_rtb.mean()),
            robojac_success=float(ours.reachable.mean()), map_success=float(truth.mean()),
            rtb_only=int((ok_rtb & ~truth).sum()), map_only=int((truth & ~ok_rtb).sum()),
        )  # fmt: skip
        print(
            f"  RTB ik_LM on {n} of the map's poses: {1e6 * rtb_per:.0f} us a pose "
            f"(robojac on the same poses, one thread: {1e6 * ours_per:.1f} us, "
            f"{ours_per / rtb_per:.3f}x); extrapolated to the map {rtb_core:.0f} core-s; "
            f"robojac's map {core_s:.1f} CPU core-s = {core_s / rtb_core:.3f}x RTB "
            f"(wall x workers: {bound / rtb_core:.3f}x)"
        )
        print(
            f"    reached: RTB {ok_rtb.mean():.3f}, the map {truth.mean():.3f} "
            f"(RTB only {rtb['rtb_only']}, map only {rtb['map_only']})"
        )

    # 4. false negatives: high-budget re-solve of unreachable poses in voxels that reach some
    fn = {}
    if len(vu):
        pf = rng.choice(len(vu), min(args.fn_n, len(vu)), replace=False)
        t = time.perf_counter()
        hi = reachable(
            robot, poses_of(m, vu[pf], ku[pf]), m.frame, restarts=args.fn_restarts,
            seed=budget["seed"] + 12345,
        )  # fmt: skip
        found = int(hi.reachable.sum())
        lo, up = wilson(found, len(pf))
        fn = {"sample": len(pf), "found": found, "rate": found / len(pf), "wilson95": [lo, up]}
        print(
            f"  false negatives: {found} of {len(pf)} poses marked unreachable (in voxels "
            f"reaching some pose) reached with {args.fn_restarts} restarts: "
            f"{100 * found / len(pf):.2f}% (95% {100 * lo:.2f}-{100 * up:.2f}%), "
            f"{time.perf_counter() - t:.1f} s"
        )
    # ... and the position pre-pass: voxels it ruled out, asked again for their position alone
    # with the high budget (a voxel wrongly ruled out would lose all K poses)
    if len(out_vox):
        pv = rng.choice(out_vox, min(args.fn_n, len(out_vox)), replace=False)
        hi = reachable(
            robot, m.centers[pv], m.frame, "x,y,z", restarts=args.fn_restarts,
            seed=budget["seed"] + 54321,
        )  # fmt: skip
        found = int(hi.reachable.sum())
        lo, up = wilson(found, len(pv))
        fn["prepass"] = {"sample": len(pv), "found": found, "wilson95": [lo, up]}
        print(
            f"  pre-pass: {found} of {len(pv)} voxels it ruled out reached (position alone) "
            f"with {args.fn_restarts} restarts (95% {100 * lo:.2f}-{100 * up:.2f}%)"
        )
    figures = {
        "robot": args.robot, "frame": m.frame, "resolution": args.resolution,
        "orientations": args.orientations, "voxels": m.voxels, "poses": m.poses,
        "fraction_reachable": m.fraction_reachable, "wall_seconds": wall,
        "workers": workers, "poses_per_second": m.poses / wall, "cpu_core_seconds": core_s,
        "worker_cpu_seconds": worker_cpu, "client_cpu_seconds": client_cpu,
        "per_reachable_pose_us": 1e6 * per_reach, "per_unreachable_pose_us": 1e6 * per_unreach,
        "per_prepass_voxel_us": 1e6 * per_pre, "rtb": rtb, "false_negatives": fn,
        "budget": m.budget,
    }  # fmt: skip
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
