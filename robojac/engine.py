"""The one engine for long work: a list of independent tasks run on Dask, with results handed
back as they complete, a progress bar, and the robot shipped to workers as its source.

``robojac reach`` and ``robojac sweep --workers`` both run here. Three ways to run:

* in this process (``workers=1`` and no scheduler or client): no Dask at all;
* a ``dask.distributed.LocalCluster`` of ``workers`` processes (one thread each), started
  and stopped by :class:`Engine`. Its worker processes die with this one, even on SIGKILL:
  ``distributed`` gives each child a pipe from its parent and the child exits as soon as the
  pipe closes;
* an existing cluster: ``scheduler="tcp://HOST:PORT"`` (``dask scheduler`` and ``dask worker``
  elsewhere), or a ``distributed.Client`` passed in.

Faults: a task whose worker dies is run again elsewhere by the scheduler (its
``allowed-failures``); since a task's answer depends only on its arguments, the results are the
same. A task that keeps killing workers surfaces as :class:`EngineError`.
"""

from __future__ import annotations

import hashlib
import logging
import os
import secrets
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from robojac.exceptions import InvalidArgument, RobojacError
from robojac.model import Robot

# a worker process runs one task at a time: the compiled IK must not spawn a thread per core
# in each of them (on 2 cores, 2 workers x 2 numba threads made a 1-target call 15x slower)
_WORKER_ENV = {
    "NUMBA_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}


def _result(fut: Any, i: int) -> Any:
    try:
        return fut.result()
    except RobojacError:
        raise
    except Exception as exc:
        from distributed import KilledWorker

        if isinstance(exc, KilledWorker):
            raise EngineError(
                f"task {i} killed every worker that ran it ({exc}); the chunks done so far are kept"
            ) from None
        raise


class EngineError(RobojacError):
    """The cluster could not run the work (unreachable scheduler, workers that keep dying)."""


def robot_spec(robot: Robot) -> dict:
    """How a worker rebuilds ``robot``: its name when it was loaded by name, else its URDF text
    (xacro already expanded), with what :func:`robojac.load` needs besides."""
    source = robot.source
    by_name = source != "<string>" and not any(c in source for c in "/\\<")
    spec = {
        "source": source if by_name else robot.urdf,
        "floating_base": robot.floating_base,
        "package_dirs": [str(p) for p in robot.package_dirs],
        "tool": robot.tool_frame,
        "nq": robot.nq,
        "nv": robot.nv,
    }
    if robot.loops is not None:  # a closed chain: its loops travel with it, as text
        if getattr(robot, "mjcf", None) is not None:
            spec["source"] = robot.mjcf  # the MJCF's equality loops (its URDF has none)
        else:
            spec["loops"] = _loops_text(robot)
    spec["key"] = hashlib.sha256(repr(sorted(spec.items())).encode()).hexdigest()[:16]
    return spec


def _loops_text(robot: Robot) -> tuple[str, str]:
    """(path, text) of a closed-chain URDF's loops file: the worker rebuilds the loops from
    the text (its file system may not have the file)."""
    path = robot.loops.source
    try:
        return path, Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise EngineError(
            f"robot {robot.name!r}: cannot read its loops file {path} to send to the workers: "
            f"{exc.strerror or exc}"
        ) from None


_ROBOTS: dict[str, Robot] = {}


def worker_robot(spec: dict) -> Robot:
    """The robot of ``spec``, loaded once per process."""
    robot = _ROBOTS.get(spec["key"])
    if robot is None:
        from robojac.model import load

        robot = load(
            spec["source"],
            floating_base=spec["floating_base"],
            package_dirs=spec["package_dirs"],
            tool=spec["tool"],
        )
        if "loops" in spec:
            from robojac.loops_file import build_loops, parse_sidecar

            path, text = spec["loops"]
            robot.loops = build_loops(robot, parse_sidecar(Path(path), text), path)
        if (robot.nq, robot.nv) != (spec["nq"], spec["nv"]):
            raise EngineError(
                f"worker: reloading {robot.name!r} gave nq={robot.nq}, nv={robot.nv}, "
                f"expected {spec['nq']}, {spec['nv']}"
            )
        _ROBOTS[spec["key"]] = robot
    return robot


def default_workers() -> int:
    """One worker process per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return max(1, os.cpu_count() or 1)


def progress_bar(progress: Any, total: int, label: str, unit: str = "it"):
    """A tqdm bar on stderr (rate and time left), or None.

    ``progress``: True, False, None (a bar when stderr is a terminal and ``total`` is large
    enough to be worth one: > 1), or a callable ``(done, total)``, wrapped so that it is called
    the way a bar is updated.
    """
    if callable(progress) and not isinstance(progress, bool):
        return _Callback(progress, total)
    if progress is None:
        try:
            progress = sys.stderr.isatty() and total > 1
        except (AttributeError, ValueError):
            progress = False
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=label, unit=unit, unit_scale=True, file=sys.stderr, leave=True)


class _Callback:
    def __init__(self, fn: Callable[[int, int], None], total: int) -> None:
        self.fn, self.total, self.n = fn, total, 0

    def update(self, k: int) -> None:
        self.n += k
        self.fn(self.n, self.total)

    def close(self) -> None:
        pass


class Engine:
    """Where tasks run; use it as a context manager (it stops the cluster it started).

    Args:
        workers: worker processes of a local cluster (1: this process, no Dask); default one
            per core.
        scheduler: address of an existing Dask scheduler (``tcp://HOST:PORT``).
        client: an existing ``distributed.Client`` (left open).

    Raises:
        InvalidArgument: both ``scheduler`` and ``client``, or ``workers`` < 1.
        EngineError: the scheduler cannot be reached.
    """

    def __init__(
        self, workers: int | None = None, scheduler: str | None = None, client: Any = None
    ) -> None:
        if scheduler is not None and client is not None:
            raise InvalidArgument("give a scheduler address or a client, not both")
        if workers is not None and (int(workers) != workers or workers < 1):
            raise InvalidArgument(f"workers must be a positive integer, got {workers!r}")
        self.client = client
        self._own_client = None
        self._cluster = None
        self.scheduler = scheduler
        self.requested = default_workers() if workers is None else int(workers)
        self.local = client is None and scheduler is None and self.requested == 1

    def __enter__(self) -> Engine:
        if self.local or self.client is not None:
            return self
        logging.getLogger("distributed").setLevel(logging.ERROR)
        from distributed import Client, LocalCluster

        if self.scheduler is not None:
            try:
                self._own_client = Client(self.scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise EngineError(
                    f"cannot reach the Dask scheduler at {self.scheduler}: {exc}"
                ) from None
        else:
            self._cluster = LocalCluster(
                n_workers=self.requested,
                threads_per_worker=1,
                processes=True,
                # no dashboard; the scheduler's HTTP server (health, metrics) on a free port
                # of 127.0.0.1 rather than its default 8787
                dashboard_address="127.0.0.1:0",
                scheduler_kwargs={"dashboard": False},
                scheduler_port=0,
                host="127.0.0.1",
                silence_logs=logging.ERROR,
                env=dict(_WORKER_ENV),
            )
            self._own_client = Client(self._cluster)
        self.client = self._own_client
        return self

    def __exit__(self, *exc: object) -> None:
        if self._own_client is not None:
            self._own_client.close()
            self._own_client = None
            self.client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    @property
    def workers(self) -> int:
        """Processes the work runs on (those the scheduler knows now)."""
        if self.local:
            return 1
        if self.client is None:
            return self.requested
        return max(1, len(self.client.scheduler_info(n_workers=-1).get("workers", {})))

    def run(
        self,
        fn: Callable[..., Any],
        args: Sequence[Any],
        tasks: Iterable[tuple[int, Any]],
        on_result: Callable[[int, Any], None],
        *,
        label: str = "robojac",
    ) -> None:
        """Run ``fn(*args, task)`` for every ``(i, task)`` and call ``on_result(i, result)`` in
        this process as each finishes (in any order).

        ``fn`` must be importable by the workers (a module-level function of robojac); ``args``
        travel with every task (keep them small: the robot as :func:`robot_spec`).
        """
        tasks = list(tasks)
        if self.local:
            for i, task in tasks:
                on_result(i, fn(*args, task))
            return
        from distributed import as_completed

        client = self.client
        token = f"{label}-{secrets.token_hex(4)}"
        futures = {}
        for i, task in tasks:
            fut = client.submit(fn, *args, task, key=f"{token}-{i}", pure=False, retries=0)
            futures[fut.key] = (i, fut)
        # Ctrl-C: Python raises KeyboardInterrupt wherever the main thread is, and one raised
        # inside a finaliser (a Future's __del__) is printed and dropped, so the run went on
        # (seen once in a full test run). The handler only takes note; the loop raises.
        interrupted: list[int] = []
        old = None
        if threading.current_thread() is threading.main_thread():
            old = signal.signal(signal.SIGINT, lambda signum, frame: interrupted.append(signum))
        try:
            pending = as_completed([f for _, f in futures.values()])
            while not pending.is_empty():
                if interrupted:
                    raise KeyboardInterrupt
                batch = pending.next_batch(block=False)
                if not batch:
                    time.sleep(0.05)
                    continue
                for fut in batch:
                    i, _ = futures.pop(fut.key)
                    on_result(i, _result(fut, i))
                    fut.release()
        finally:
            if old is not None:
                signal.signal(signal.SIGINT, old)
            if futures:
                client.cancel([f for _, f in futures.values()], force=True)
