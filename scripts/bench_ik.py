#!/usr/bin/env python
"""Benchmark robojac's inverse kinematics against its peers, side by side in one run.

For each robot (default ``ur5``, ``panda`` and six more arms of example-robot-data: kinova,
xarm7, z1, talos_arm, ur10 and tiago_no_hand's arm, see ``ROBOTS``): N random reachable
targets (joint positions sampled uniformly within the limits, target = their forward
kinematics) and N random starts within the limits. Every answer, whoever computed it, is
judged the same way: a separate Pinocchio forward-kinematics pass of the returned joint
positions, success when the position error <= 1e-6 m, the orientation error <= 1e-6 rad and the
joints are within their limits.

Solvers:

* robojac single — ``robojac.solve_ik(method="lm")`` target by target, with the compiled loop
  (``kinematics="numba"``) and with the Python loop over Pinocchio (the same method);
* robojac batched — one ``robojac.solve_ik_batch`` call for all N targets: compiled (numba,
  targets spread over threads; timed ``--repeats`` times, spread over the single-solve pass,
  median reported, since one call of tens of milliseconds is at the mercy of a momentary
  change of load on a shared machine; each call followed by the same call on one thread, a
  control that tells when a core was missing), and the Pinocchio loop (single solves one after
  another);
* Robotics Toolbox ``ik_LM`` (C++) on the same URDF, with its defaults (``tol=1e-6`` on
  ``E = 0.5 e^T e``: it claims success at errors near 1e-3) and with ``tol=1e-14`` (the same
  accuracy as the 1e-6 criterion), started from the same q0;
* ikpy ``inverse_kinematics`` (``orientation_mode="all"``) on the same URDF, on the first
  ``--ikpy-n`` targets (it takes milliseconds per solve).

Peers missing from the environment are skipped with a message
(``pip install "robojac[bench]"`` installs them). The fastest robojac single solve and RTB's are
interleaved target by target so that a change of machine load hits both alike (the slower
robojac loop runs in a pass of its own). numba's import and the first
call of the compiled kernel in the process (loading, or on a new machine compiling, its machine
code) are timed apart and printed; they are not in the table.

Usage::

    .venv/bin/python scripts/bench_ik.py            # N = 1000, every robot of ROBOTS
    .venv/bin/python scripts/bench_ik.py --n 200 --robots ur5
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

import robojac
from robojac.ik import solve_ik, solve_ik_batch

# the two of the README's table, then more arms of example-robot-data (tiago_no_hand: the arm of
# a mobile manipulator, its torso's prismatic joint in the tool's chain)
ROBOTS = ("ur5", "panda", "kinova", "xarm7", "z1", "talos_arm", "ur10", "tiago_no_hand")
POSITION_TOL = 1e-6  # [m]
# the batch's one-thread control: with two cores free the same call on one thread takes
# 1.3-1.5x as long on this project's 2-core machine (the kernel, ~55 % of a UR5 batch, runs
# 1.65-1.8x faster on two threads; the check and the conversions are serial); below this, a core
# was missing for part of the run and the batched row is not what the code does on two cores
_CORE_MISSING = 1.25
_CONTROL_N = 500  # targets below which the batch is too short for the control to tell


def control_ratio(control: Runs, batched: Runs) -> tuple[float, bool]:
    """(the one-thread control's time over the threaded call's, whether that says a core was
    missing)."""
    ratio = control.total / batched.total
    return ratio, ratio < _CORE_MISSING and len(batched.success) >= _CONTROL_N


ORIENTATION_TOL = 1e-6  # [rad]


@dataclass
class Runs:
    """Per-solve records of one solver on one robot."""

    name: str
    times: list[float] = field(default_factory=list)  # [s] per solve
    iterations: list[int] = field(default_factory=list)
    success: list[bool] = field(default_factory=list)  # independent check
    claimed: list[bool] = field(default_factory=list)  # the solver's own verdict
    total: float | None = None  # [s] for a batched call (the median of its repeats)
    totals: list[float] = field(default_factory=list)  # [s] every repeat of a batched call
    answers: np.ndarray | None = None  # a batched call's q: every repeat must return the same
    note: str = ""


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95% Wilson score interval of a success rate k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def check(robot: robojac.Robot, q: np.ndarray, target: pin.SE3) -> bool:
    """The one success criterion: a fresh Pinocchio FK of q, tolerances and joint limits."""
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.dof,) or not np.all(np.isfinite(q)):
        return False
    robot.invalidate()
    T = robot.transform_frame_to_world(q)
    pe = np.linalg.norm(T.translation - target.translation)
    oe = np.linalg.norm(pin.log3(T.rotation @ target.rotation.T))
    return bool(pe <= POSITION_TOL and oe <= ORIENTATION_TOL and robot.within_limits(q))


def urdf_without_geometry(robot: robojac.Robot) -> str:
    """The robot's URDF without visuals/collisions (peers need not resolve meshes) and without
    transmissions (RTB refuses talos_arm's, which name joints outside the arm)."""
    root = ET.fromstring(robot.urdf)
    for el in root.findall("transmission"):
        root.remove(el)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix=f"bench_ik_{robot.name}_")
    with os.fdopen(fd, "wb") as fh:
        fh.write(ET.tostring(root))
    return path


def chain_to_tool(robot: robojac.Robot) -> list[str]:
    """Link, joint, link, ... names from the root link to the tool frame."""
    root = ET.fromstring(robot.urdf)
    parent_of = {j.find("child").get("link"): j for j in root.findall("joint")}
    path: list[str] = []
    link = robot.tool_frame
    while link in parent_of:
        joint = parent_of[link]
        path = [joint.get("name"), link, *path]
        link = joint.find("parent").get("link")
    return [link, *path]


def rtb_solver(robot: robojac.Robot, urdf: str):
    """-> (ets, n) for Robotics Toolbox, or (None, reason)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import roboticstoolbox as rtb

            model = rtb.Robot.URDF(urdf)
            ets = model.ets(end=robot.tool_frame)
    except ImportError:
        return None, "roboticstoolbox-python is not installed (pip install 'robojac[bench]')"
    except Exception as exc:  # an RTB model we cannot build is a skipped column, not a crash
        return None, f"Robotics Toolbox could not load the URDF: {exc}"
    q = robot.random_configuration(0)
    qn = np.zeros(robot.dof)
    qn[: ets.n] = q[: ets.n]
    diff = np.abs(ets.fkine(qn[: ets.n]).A - robot.transform_frame_to_world(qn).homogeneous).max()
    if diff > 1e-9:
        return None, f"Robotics Toolbox's forward kinematics differs from Pinocchio's by {diff:g}"
    return ets, ""


def ikpy_solver(robot: robojac.Robot, urdf: str):
    """-> (chain, mask) for ikpy, or (None, reason)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            from ikpy.chain import Chain

            path = chain_to_tool(robot)
            chain = Chain.from_urdf_file(urdf, base_elements=path)
            mask = [link.joint_type != "fixed" for link in chain.links]
            chain = Chain.from_urdf_file(urdf, base_elements=path, active_links_mask=mask)
    except ImportError:
        return None, "ikpy is not installed (pip install 'robojac[bench]')"
    except Exception as exc:
        return None, f"ikpy could not load the URDF: {exc}"
    return (chain, np.array(mask)), ""


def bench_robot(
    name: str, n: int, seed: int, ikpy_n: int, repeats: int
) -> tuple[list[Runs], dict[str, float]]:
    robot = robojac.load(name)
    rng = np.random.default_rng(seed)
    # the solvers' restarts get a stream of their own: with the targets' seed their first
    # random start could be a target's own joint positions
    solver_seed = seed + 1_000_003
    goals = robot.random_configurations(n, rng)
    starts = robot.random_configurations(n, rng)
    targets = [robot.transform_frame_to_world(q) for q in goals]
    urdf = urdf_without_geometry(robot)
    try:
        ets, rtb_note = rtb_solver(robot, urdf)
        ik, ikpy_note = ikpy_solver(robot, urdf)
    finally:
        os.unlink(urdf)

    first_calls = {}  # numba is a dependency: the compiled rows always run
    singles = [
        (Runs("robojac single (lm, numba)"), "numba"),
        (Runs("robojac single (lm, pinocchio loop)"), "pinocchio"),
    ]
    rtb_default = Runs("RTB ik_LM (defaults)", note=rtb_note)
    rtb_tight = Runs("RTB ik_LM (tol=1e-14)", note=rtb_note)
    # a target out of reach: its warm-up solve restarts and polishes (every compiled function)
    far = pin.SE3(np.eye(3), np.array([10.0, 0.0, 0.0]))
    for _, kin in singles:  # warm-up (caches, imports, the kernel's machine code)
        t0 = time.perf_counter()
        solve_ik(robot, targets[0], q0=starts[0], kinematics=kin, seed=solver_seed)
        solve_ik(robot, far, q0=starts[0], kinematics=kin, restarts=4, seed=solver_seed)
        first_calls[f"single ({kin})"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    solve_ik_batch(
        robot, [*targets[:4], far], q0=starts[:5], kinematics="numba", restarts=4,
        seed=solver_seed,
    )  # fmt: skip
    first_calls["batched (numba)"] = time.perf_counter() - t0

    def solve_one(runs: Runs, kin: str, k: int) -> None:
        t0 = time.perf_counter()
        res = solve_ik(robot, targets[k], q0=starts[k], kinematics=kin, seed=solver_seed)
        runs.times.append(time.perf_counter() - t0)
        runs.iterations.append(res.iterations)
        runs.claimed.append(res.success)
        runs.success.append(check(robot, res.q, targets[k]))

    def batch(kin: str, runs: Runs, last: bool = True, threads: int | None = None) -> None:
        """One timed batched call (on ``threads`` of numba's threads: None, all of them); its
        answers are checked on the ``last`` repeat only (the same seed gives the same answers
        every time, asserted)."""
        if threads is not None:
            kernel = robojac.ik.kernel._numba_module()
            all_threads = kernel.numba.get_num_threads()
            kernel.numba.set_num_threads(threads)
        try:
            t0 = time.perf_counter()
            res = solve_ik_batch(robot, targets, q0=starts, kinematics=kin, seed=solver_seed)
            runs.totals.append(time.perf_counter() - t0)
        finally:
            if threads is not None:
                kernel.numba.set_num_threads(all_threads)
        runs.total = float(np.median(runs.totals))
        if runs.answers is None:
            runs.answers = res.q
        elif not np.array_equal(res.q, runs.answers):
            raise AssertionError(f"{runs.name}: repeated calls returned different joint positions")
        if last:
            runs.iterations = [int(i) for i in res.iterations]
            runs.claimed = [bool(s) for s in res.success]
            runs.success = [check(robot, res.q[k], targets[k]) for k in range(n)]

    # the fastest robojac single and RTB interleaved target by target; the other single row in
    # a pass of its own (a third solver in between would thrash the caches of both). The
    # compiled batch (all N targets in one call, a few tens of ms) runs after each of
    # ``repeats`` slices of that pass, so that a change of machine load hits it as it hits the
    # single solves; its row gives the median of the repeats.
    (first, first_kin), (second, second_kin) = singles
    fast_batch = Runs("robojac batched (numba kinematics)")
    # the same call on one thread, as a control: when it beats the threaded call, a core was
    # not there for the threads (a shared machine's other tenants)
    one_thread = Runs("robojac batched (numba, 1 thread)")
    slices = {min(n, (r + 1) * n // repeats) for r in range(repeats)}
    for k in range(n):
        T, q0 = targets[k], starts[k]
        solve_one(first, first_kin, k)
        if k + 1 in slices:
            batch("numba", fast_batch, last=k + 1 == n)  # n is the last slice
            batch("numba", one_thread, last=k + 1 == n, threads=1)
        if ets is None:
            continue
        for runs, kwargs in ((rtb_default, {}), (rtb_tight, {"tol": 1e-14})):
            Tep = T.homogeneous
            t0 = time.perf_counter()
            sol = ets.ik_LM(Tep, q0=q0[: ets.n], **kwargs)
            runs.times.append(time.perf_counter() - t0)
            q = np.zeros(robot.dof)  # the Panda's finger (not in RTB's chain) stays at 0
            q[: ets.n] = sol.q
            runs.iterations.append(int(sol.iterations))
            runs.claimed.append(bool(sol.success))
            runs.success.append(check(robot, q, T))

    for k in range(n):
        solve_one(second, second_kin, k)
    out = [runs for runs, _ in singles]
    out += [fast_batch, one_thread]
    batched = Runs("robojac batched (pinocchio loop)")  # one call: it takes seconds
    batch("pinocchio", batched)
    out.append(batched)
    out += [rtb_default, rtb_tight]

    ikpy_runs = Runs(f"ikpy (first {min(ikpy_n, n)} targets)", note=ikpy_note)
    if ik is not None:
        chain, mask = ik
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for k in range(min(ikpy_n, n)):
                T = targets[k]
                full0 = np.zeros(len(mask))
                full0[mask] = starts[k][: int(mask.sum())]
                t0 = time.perf_counter()
                sol = chain.inverse_kinematics(
                    T.translation, T.rotation, orientation_mode="all", initial_position=full0
                )
                ikpy_runs.times.append(time.perf_counter() - t0)
                q = np.zeros(robot.dof)
                q[: int(mask.sum())] = sol[mask]
                ikpy_runs.success.append(check(robot, q, T))
    out.append(ikpy_runs)
    return out, first_calls


def summarise(name: str, runs: list[Runs], first_calls: dict[str, float]) -> None:
    print(f"\n## {name}\n")
    header = (
        f"{'solver':38} {'success':>8} {'95% Wilson':>17} {'claimed':>8} "
        f"{'median':>9} {'p95':>9} {'mean':>9} {'per it.':>8} {'vs RTB':>7}"
    )
    print(header)
    print(
        f"{'':38} {'':>8} {'':>17} {'':>8} {'[us]':>9} {'[us]':>9} {'[us]':>9} {'[us]':>8} {'':>7}"
    )
    print("-" * len(header))
    ref = next((r for r in runs if r.name.startswith("RTB ik_LM (tol") and r.times), None)
    ref_median = float(np.median(ref.times)) if ref else None
    for r in runs:
        if not r.success:
            print(f"{r.name:38} skipped: {r.note or 'no targets'}")
            continue
        k, m = sum(r.success), len(r.success)
        lo, hi = wilson(k, m)
        claimed = f"{100 * np.mean(r.claimed):.1f}%" if r.claimed else "-"
        if r.total is not None:  # batched: one call, time per target
            median = mean = r.total / m
            per_it = r.total / max(sum(r.iterations), 1)
            mtxt, ptxt = f"{'-':>9}", f"{'-':>9}"
        else:
            median = float(np.median(r.times))
            mean = float(np.mean(r.times))
            p95 = float(np.percentile(r.times, 95))
            its = np.array(r.iterations) if r.iterations else None
            per_it = (
                float(np.median(np.array(r.times)[its > 0] / its[its > 0]))
                if its is not None and (its > 0).any()
                else float("nan")
            )
            mtxt, ptxt = f"{1e6 * median:9.1f}", f"{1e6 * p95:9.1f}"
        ratio = f"{median / ref_median:7.2f}" if ref_median else f"{'-':>7}"
        it_txt = f"{1e6 * per_it:8.2f}" if math.isfinite(per_it) else f"{'-':>8}"
        print(
            f"{r.name:38} {100 * k / m:7.2f}% [{100 * lo:6.2f}, {100 * hi:6.2f}]% {claimed:>8} "
            f"{mtxt} {ptxt} {1e6 * mean:9.1f} {it_txt} {ratio}"
        )
    singles = [r for r in runs if r.name.startswith("robojac single") and r.times]
    batches = [r for r in runs if r.name.startswith("robojac batched") and r.total]
    if singles and batches:
        single, batched = singles[0], batches[0]  # the fastest kinds: numba when installed
        per_target = batched.total / len(batched.success)
        spread = np.array(batched.totals) / len(batched.success)
        print(
            f"\n{batched.name[8:]} per target vs {single.name[8:]}: "
            f"{np.median(single.times) / per_target:.1f}x below the single median, "
            f"{np.mean(single.times) / per_target:.1f}x below the single mean"
            + (f", {ref_median / per_target:.2f}x below the RTB median" if ref_median else "")
            + f"\n(batched: median of {len(spread)} calls spread over the single-solve pass, "
            f"{1e6 * spread.min():.1f}-{1e6 * spread.max():.1f} us per target; the ratio "
            f"over those calls {np.median(single.times) / spread.max():.1f}x-"
            f"{np.median(single.times) / spread.min():.1f}x)"
        )
        control = next((r for r in batches if r.name.endswith("1 thread)")), None)
        if control is not None and control is not batched:
            ratio, missing = control_ratio(control, batched)
            print(
                f"one thread: {1e6 * control.total / len(control.success):.1f} us per target, "
                f"{ratio:.2f}x the threaded call's time"
                + (f" (below {_CORE_MISSING}x: the threads lacked a core for part of the run)"
                   if missing else "")
            )  # fmt: skip
    if first_calls:
        print(
            "first call in this process (not in the table; loading the kernel's cached "
            "machine code, or compiling it on a new machine): "
            + ", ".join(f"{k} {v:.2f} s" for k, v in first_calls.items())
        )
    print(
        "\nsuccess: independent Pinocchio FK, position <= 1e-6 m, orientation <= 1e-6 rad, "
        "within limits; claimed: the solver's own verdict;\nmedian/p95: wall time per solve "
        "(batched: mean = total / N, the median total of the repeated calls);\nper it.: "
        "median time per iteration (batched: total / iterations);\n"
        "vs RTB: median (batched: mean) time / RTB ik_LM (tol=1e-14) median, same run."
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=1000, help="targets per robot (1000)")
    parser.add_argument(
        "--robots", default=",".join(ROBOTS), help=f"comma-separated ({','.join(ROBOTS)})"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of targets and starts (0)")
    parser.add_argument("--ikpy-n", type=int, default=200, help="targets given to ikpy (200)")
    parser.add_argument(
        "--repeats",
        type=int,
        default=9,
        help="timed calls of the compiled batch, spread over the single-solve pass (9: a call "
        "takes ~10 ms, and the machine's load changes within seconds)",
    )
    args = parser.parse_args(argv)
    if args.n < 1:
        parser.error("--n must be at least 1")
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    t0 = time.perf_counter()
    kernel = robojac.ik.kernel._numba_module()
    numba_version = (
        f"{kernel.numba.__version__} (import {time.perf_counter() - t0:.2f} s)"
        if kernel is not None
        else "not installed"
    )
    print(
        f"bench_ik: N = {args.n} targets per robot, seed {args.seed}, "
        f"python {sys.version.split()[0]}, pinocchio {pin.__version__}, "
        f"numpy {np.__version__}, numba {numba_version}, {os.cpu_count()} CPUs"
    )
    rows = []
    for name in [s.strip() for s in args.robots.split(",") if s.strip()]:
        runs, first_calls = bench_robot(name, args.n, args.seed, args.ikpy_n, args.repeats)
        summarise(name, runs, first_calls)
        rows.append((name, runs))
    overview(rows)
    return 0


def overview(rows: list[tuple[str, list[Runs]]]) -> None:
    """One line per robot: success and time of robojac (compiled single, batched) and RTB
    ``ik_LM`` (tol=1e-14), the three ratios, and the batch's one-thread control, all from this
    run."""
    print("\n## all robots (this run; a shared machine: compare ratios, not absolute times)\n")
    head = (
        f"{'robot':14} {'robojac single':>22} {'batched':>9} {'RTB ik_LM (1e-14)':>24} "
        f"{'single/RTB':>10} {'batch/RTB':>9} {'single/batch':>12} {'1 thread':>9}"
    )
    print(head)
    print(f"{'':14} {'success, median [us]':>22} {'[us]':>9} {'success, median [us]':>24}")
    print("-" * len(head))
    for name, runs in rows:
        single = next(r for r in runs if r.name.startswith("robojac single (lm, numba)"))
        batched = next(r for r in runs if r.name.startswith("robojac batched (numba kinematics)"))
        rtb = next(r for r in runs if r.name.startswith("RTB ik_LM (tol"))
        s_med = float(np.median(single.times))
        b_per = batched.total / len(batched.success)
        s_txt = f"{100 * np.mean(single.success):6.1f}% {1e6 * s_med:9.1f}"
        if rtb.times:
            r_med = float(np.median(rtb.times))
            r_txt = f"{100 * np.mean(rtb.success):6.1f}% {1e6 * r_med:9.1f}"
            ratios = f"{s_med / r_med:10.2f} {b_per / r_med:9.3f}"
        else:
            r_txt, ratios = f"{'skipped':>24}", f"{'-':>10} {'-':>9}"
        b_txt = f"{1e6 * b_per:9.1f}"
        control = next((r for r in runs if r.name.endswith("1 thread)")), None)
        c_txt = "-"
        if control is not None and control.total:
            ratio, missing = control_ratio(control, batched)
            c_txt = f"{ratio:.2f}x" + ("*" if missing else "")
        line = f"{name:14} {s_txt:>22} {b_txt} {r_txt:>24} {ratios} {s_med / b_per:11.1f}x"
        print(f"{line} {c_txt:>9}")
    print(
        "1 thread: the batch's one-thread control, its time over the threaded call's; "
        f"* below {_CORE_MISSING}x (N >= {_CONTROL_N}): a core was missing for part of the run"
    )
    for name, runs in rows:
        rtb = next(r for r in runs if r.name.startswith("RTB ik_LM (tol"))
        if not rtb.times:
            print(f"{name}: RTB skipped: {rtb.note}")


if __name__ == "__main__":
    sys.exit(main())
