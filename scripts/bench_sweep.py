#!/usr/bin/env python
"""Benchmark of ``robojac.sweep`` against the ways to get the same numbers, side by side in one
run, on one core.

For each robot (default ur5 and panda) and N configurations (default 20,000) sampled within
the limits, it times

  (a) a bare loop calling only ``pin.computeFrameJacobian`` (the floor of anything that asks
      Pinocchio once per configuration);
  (b) the same Jacobians stacked into an (N, 6, nv) array and ONE batched ``np.linalg.svd``;
  (c) the per-configuration path users write by hand: the Jacobian, then ``np.linalg.svd``;
  (d) Robotics Toolbox: ``ets.jacob0`` + ``np.linalg.svd`` per configuration, on the same URDF
      (skipped with a message when ``roboticstoolbox`` is not importable);
  (e) ``robojac.sweep(robot, samples=N, seed=...)`` -- sampling, Pinocchio q, Jacobians,
      positions, singular values, manipulability and condition numbers.

(a)-(d) get Pinocchio's q precomputed (their loops do nothing else); (e) does everything.
Each method runs ``--repeat`` times, interleaved, and the best time counts (the machine may be
shared). Then it prints the ratios (e)/(b), (c)/(e), (e)/(a) against the targets and where the
time of (e) goes, stage by stage.

Usage: .venv/bin/python scripts/bench_sweep.py [--n 20000] [--robots ur5,panda] [--repeat 5]
"""

from __future__ import annotations

import os

# one core: BLAS/LAPACK threads must be fixed before numpy is imported
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import io  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
import xml.etree.ElementTree as ET  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from robojac.model import load  # noqa: E402
from robojac.sweep import (  # noqa: E402
    _EPS,
    DEFAULT_ACCURACY,
    _fill_block,
    _metrics,
    _plan,
    _user_jacobians,
    pinocchio_configurations,
    sweep,
)

TARGETS = {"(e)/(b)": ("<=", 1.2), "(c)/(e)": (">=", 2.5)}


def rtb_chain(robot):
    """The robot's kinematic chain to its tool frame in Robotics Toolbox, built from the same
    URDF text (visuals and collisions dropped: RTB would look for the meshes), or a reason."""
    try:
        import roboticstoolbox as rtb
        from roboticstoolbox.models.URDF.URDFRobot import URDF_file
    except Exception as exc:  # ImportError, or a broken install
        return None, f"roboticstoolbox not importable ({type(exc).__name__}: {exc})"
    root = ET.fromstring(robot.urdf)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        elinks, name, _ = URDF_file(io.StringIO(ET.tostring(root, encoding="unicode")))
        r = rtb.Robot(elinks, name=name)
        ets = r.ets(end=robot.tool_frame)
    return ets, f"roboticstoolbox {rtb.__version__}"


def bench_robot(name: str, n: int, repeat: int, seed: int) -> dict:
    robot = load(name)
    model = robot.model
    data = model.createData()
    fid = robot.frame_id()
    ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    Q = robot.random_configurations(n, np.random.default_rng(seed))
    QP = pinocchio_configurations(robot, Q)
    cfj = pin.computeFrameJacobian
    ets, rtb_note = rtb_chain(robot)

    def a_bare():
        for q in QP:
            cfj(model, data, q, fid, ref)

    def b_stacked_svd():
        J = np.empty((n, 6, model.nv))
        for q, Ji in zip(QP, J):
            Ji[...] = cfj(model, data, q, fid, ref)
        return np.linalg.svd(J, compute_uv=False)

    def c_per_config():
        out = np.empty((n, 6))
        for i, q in enumerate(QP):
            J = cfj(model, data, q, fid, ref)
            out[i] = np.linalg.svd(J, compute_uv=False)
        return out

    def d_rtb():
        out = np.empty((n, min(6, ets.n)))
        for i, q in enumerate(Q[:, : ets.n]):
            out[i] = np.linalg.svd(ets.jacob0(q), compute_uv=False)
        return out

    def e_sweep():
        return sweep(robot, samples=n, seed=seed)

    methods = {
        "(a)": ("bare loop: pin.computeFrameJacobian only", a_bare),
        "(b)": ("stacked Jacobians + one batched np.linalg.svd", b_stacked_svd),
        "(c)": ("per configuration: Jacobian, then np.linalg.svd", c_per_config),
    }
    if ets is not None:
        methods["(d)"] = ("Robotics Toolbox ets.jacob0 + np.linalg.svd", d_rtb)
    methods["(e)"] = ("robojac.sweep (everything)", e_sweep)

    best = {k: float("inf") for k in methods}
    results = {}
    for _ in range(repeat):
        for key, (_, fn) in methods.items():
            t0 = time.perf_counter()
            results[key] = fn()
            best[key] = min(best[key], time.perf_counter() - t0)

    # the numbers agree (the benchmark compares equal work)
    s_e = results["(e)"].singular_values
    s_b = results["(b)"]
    agree = float(np.max(np.abs(s_e - s_b) / np.maximum(s_b, 1e-300)))
    return {
        "robot": robot,
        "methods": methods,
        "best": best,
        "agree": agree,
        "rtb_note": rtb_note,
        "stages": stages(robot, n, seed, repeat),
        "refined": float(results["(e)"].refined.mean()),
    }


def stages(robot, n: int, seed: int, repeat: int) -> dict[str, float]:
    """Where the time of (e) goes: its stages timed one by one (best of ``repeat``)."""
    model = robot.model
    data = model.createData()
    plan, _, _ = _plan(robot, None, "local_world_aligned", None)
    timings: dict[str, float] = {}

    def timed(label, fn):
        best = float("inf")
        out = None
        for _ in range(repeat):
            t0 = time.perf_counter()
            out = fn()
            best = min(best, time.perf_counter() - t0)
        timings[label] = best
        return out

    Q = timed(
        "sample configurations", lambda: robot.random_configurations(n, np.random.default_rng(seed))
    )
    QP = timed("Pinocchio q (vectorised)", lambda: pinocchio_configurations(robot, Q))
    J_pin = np.empty((n, 6, plan.nv))
    P = np.empty((n, 3))
    timed(
        "Jacobian loop (+ stack, positions)", lambda: _fill_block(model, data, plan, QP, J_pin, P)
    )
    if plan.direct:  # no mimic follower moves the frame: sweep uses Pinocchio's columns
        J = J_pin if plan.rows is None else J_pin[:, plan.rows, :]
    else:
        J = timed("user columns (mimic fold)", lambda: _user_jacobians(plan, J_pin))
    m, k = J.shape[1:]
    G = timed(
        "Gram matrices J J^T / J^T J",
        lambda: J @ J.transpose(0, 2, 1) if m <= k else J.transpose(0, 2, 1) @ J,
    )
    lam = timed("np.linalg.eigvalsh (batched)", lambda: np.linalg.eigvalsh(G))
    s = timed("sqrt, order", lambda: np.sqrt(np.maximum(lam[:, ::-1], 0.0)))
    # the test of batch_singular_values, with the module's own constants
    bad = timed(
        "refinement test",
        lambda: _EPS * s[:, 0] * s[:, 0] > DEFAULT_ACCURACY * s[:, -1] * s[:, -1],
    )
    timed("SVD of the ill-conditioned", lambda: np.linalg.svd(J[bad], compute_uv=False))
    timed("manipulability, condition", lambda: _metrics(s))
    return timings


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=20_000, help="configurations per robot")
    p.add_argument("--robots", default="ur5,panda", help="comma-separated robot names")
    p.add_argument("--repeat", type=int, default=5, help="runs per method (best counts)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()

    print(f"numpy {np.__version__}, pinocchio {pin.__version__}, one core, N = {args.n}, ")
    print(f"best of {args.repeat} interleaved runs\n")
    for name in args.robots.split(","):
        r = bench_robot(name.strip(), args.n, args.repeat, args.seed)
        robot, best = r["robot"], r["best"]
        print(
            f"== {robot.name}: dof {robot.dof}, nv {robot.nv}, frame {robot.tool_frame}, "
            f"{args.n} configurations"
        )
        for key, (label, _) in r["methods"].items():
            t = best[key]
            print(
                f"  {key} {label:50s} {t * 1e3:8.1f} ms  {t / args.n * 1e6:6.2f} us/config  "
                f"{t / best['(a)']:5.2f}x (a)"
            )
        if "(d)" not in r["methods"]:
            print(f"  (d) skipped: {r['rtb_note']}")
        else:
            print(f"      (d) used {r['rtb_note']}")
        ratios = {
            "(e)/(b)": best["(e)"] / best["(b)"],
            "(c)/(e)": best["(c)"] / best["(e)"],
            "(e)/(a)": best["(e)"] / best["(a)"],
        }
        if "(d)" in best:
            ratios["(d)/(e)"] = best["(d)"] / best["(e)"]
        for key, value in ratios.items():
            target = TARGETS.get(key)
            verdict = ""
            if target:
                op, bound = target
                ok = value <= bound if op == "<=" else value >= bound
                verdict = f"  target {op} {bound}: {'met' if ok else 'MISSED'}"
            print(f"  ratio {key} = {value:5.2f}{verdict}")
        print(
            f"  (e) vs (b) singular values: max relative difference {r['agree']:.1e}; "
            f"{100 * r['refined']:.1f}% of configurations refined by SVD"
        )
        total = sum(r["stages"].values())
        print(f"  where the time of (e) goes (stages timed separately, sum {total * 1e3:.1f} ms):")
        for label, t in r["stages"].items():
            print(f"    {label:40s} {t * 1e3:7.2f} ms  {100 * t / total:5.1f}%")
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
