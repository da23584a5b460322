"""The reach engine on real Dask clusters: a worker killed mid-run, a `dask scheduler` with
`dask worker` processes started here on 127.0.0.1, and a client killed with SIGKILL (no worker
process left behind; the run resumes from its persisted chunks to the identical map)."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

import robojac
from robojac.reach import reachability_map

pytestmark = pytest.mark.slow

BIN = Path(sys.executable).parent
KW = dict(resolution=0.3, orientations=12)  # planar_3r: 557 voxels, 6684 poses


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))


@pytest.fixture(scope="module")
def reference():
    return reachability_map(robojac.load("planar_3r"), **KW)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(predicate, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def test_a_worker_killed_mid_run_loses_nothing(reference):
    from distributed import Client, LocalCluster

    killed = []
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True,
            dashboard_address="127.0.0.1:0", scheduler_kwargs={"dashboard": False},
            host="127.0.0.1", env={"NUMBA_NUM_THREADS": "1"},
        ) as cluster,
        Client(cluster) as client,
    ):  # fmt: skip
        pids = sorted(client.run(os.getpid).values())

        def progress(done: int, total: int) -> None:
            if not killed and done < total // 2:
                os.kill(pids[0], signal.SIGKILL)  # the first chunk is in: kill a worker
                killed.append(pids[0])

        m = reachability_map(
            robojac.load("planar_3r"), **KW, client=client, chunk_poses=120, progress=progress
        )
        assert killed and _gone(killed[0])
    assert m.chunks > 20
    assert _same(m.reachable, reference.reachable)
    assert _same(m.q, reference.q)
    assert _same(m.manipulability, reference.manipulability)


def _gone(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


@pytest.fixture(scope="module")
def scheduler():
    """A `dask scheduler` and a `dask worker` with two processes, on 127.0.0.1."""
    from distributed import Client

    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    sched = subprocess.Popen(
        [BIN / "dask", "scheduler", "--host", "127.0.0.1", "--port", str(port),
         "--no-dashboard", "--dashboard-address", "127.0.0.1:0"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
    )  # fmt: skip
    worker = None
    try:
        worker = subprocess.Popen(
            [BIN / "dask", "worker", addr, "--nworkers", "2", "--nthreads", "1",
             "--host", "127.0.0.1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
        )  # fmt: skip

        def two_workers() -> bool:
            try:
                with Client(addr, timeout="2s") as c:
                    return len(c.scheduler_info()["workers"]) == 2
            except OSError:
                return False

        _wait(two_workers, 60, "the scheduler and two workers")
        yield addr
    finally:
        for p in (worker, sched):
            if p is not None:
                p.terminate()
        for p in (worker, sched):
            if p is not None:
                try:
                    p.wait(20)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()


def test_reach_on_a_dask_scheduler_started_here(scheduler, reference, tmp_path):
    out = tmp_path / "map"
    cmd = [BIN / "robojac", "reach", "planar_3r", "--resolution", "0.3", "--orientations",
           "12", "--scheduler", scheduler, "-o", out, "--json"]  # fmt: skip
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert '"workers": 2' in run.stdout
    with np.load(out / "reach.npz") as z:
        assert _same(z["reachable"], reference.reachable)
        assert _same(z["q"], reference.q)


def test_sweep_on_the_same_engine(scheduler):
    from robojac.sweep import sweep

    robot = robojac.load("ur5")
    here = sweep(robot, samples=9000, seed=3)
    there = sweep(robot, samples=9000, seed=3, scheduler=scheduler)
    local = sweep(robot, samples=9000, seed=3, workers=2)
    assert (here.workers, there.workers, local.workers) == (1, 2, 2)
    for other in (there, local):
        np.testing.assert_array_equal(other.q, here.q)
        np.testing.assert_array_equal(other.positions, here.positions)
        np.testing.assert_allclose(other.singular_values, here.singular_values, rtol=1e-14)
    run = subprocess.run(
        [BIN / "robojac", "sweep", "ur5", "--samples", "9000", "--scheduler", scheduler, "--json"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert '"workers": 2' in run.stdout


def test_unreachable_scheduler_is_a_clear_error(capsys):
    from robojac.cli import main

    port = _free_port()  # nobody listens there
    code = main(["sweep", "ur5", "--samples", "9000", "--scheduler", f"tcp://127.0.0.1:{port}"])
    assert code == 1
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_a_killed_client_leaves_no_worker_and_the_run_resumes(sig, reference, tmp_path):
    out = tmp_path / "map"
    cmd = [str(BIN / "robojac"), "reach", "planar_3r", "--resolution", "0.3", "--orientations",
           "12", "--workers", "2", "-o", str(out), "--no-progress",
           "--chunk-poses", "60"]  # fmt: skip
    # small chunks (whole blocks of 21 voxels: the same blocks as the reference's), so that
    # the run is still going when the test kills it
    env = {**os.environ}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    try:
        chunks = out / "chunks"
        _wait(lambda: len(list(chunks.glob("chunk_*.npz"))) >= 3, 120, "three finished chunks")
        children = psutil.Process(proc.pid).children(recursive=True)
        assert len(children) >= 2  # the local cluster's worker processes
        proc.send_signal(sig)
        code = proc.wait(30)
        assert code == (130 if sig == signal.SIGINT else -signal.SIGKILL)
        done_at_kill = len(list(chunks.glob("chunk_*.npz")))
        _wait(lambda: not any(_alive(c) for c in children), 30, "the workers to exit")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    again = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert again.returncode == 0, again.stderr
    got = re.search(r"resumed: (\d+) of (\d+) chunks already done", again.stderr)
    assert got, again.stderr
    n, total = int(got.group(1)), int(got.group(2))
    assert done_at_kill <= n < total
    with np.load(out / "reach.npz") as z:
        assert _same(z["reachable"], reference.reachable)
        assert _same(z["q"], reference.q)
        assert _same(z["manipulability"], reference.manipulability)


def _alive(p: psutil.Process) -> bool:
    try:
        return p.is_running() and p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False
