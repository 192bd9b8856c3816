"""Where sweep cases run: this process, spawned local processes, or a Dask cluster.

* :class:`LocalBackend` (default): ``jobs`` spawned worker processes; each
  loads the FMU once and reuses its instance for every task it runs
  (``fmi2Reset`` between runs, in :class:`harness.cosim.master.Master`).
* :class:`DaskBackend`: a ``dask.distributed`` client (or a scheduler
  address).  The FMU's bytes are scattered to every worker once; each worker
  process writes them to a temporary folder (removed at exit) and keeps one
  instance, as above.

A backend maps a *task* ``fn(payload, master)`` over payloads: ``fn`` is a
module-level function (picklable by name) that gets the worker's
:class:`~harness.cosim.master.Master`, or None with the load error in
:func:`load_error`, and returns a row (dict).  An interrupted map stops its
workers at once.
"""
from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import tempfile
import threading
from pathlib import Path
from typing import Callable, Iterable

_WORKER: dict = {}
_LOCK = threading.Lock()

#: A task: ``fn(payload, master) -> row``; ``master`` is None when this worker could not load the FMU.
Task = Callable[[object, object], dict]


def worker_master(fmu_path: str):
    """This thread's Master for ``fmu_path``, created on first use and reused (reset) afterwards.

    Keyed by thread as well as path, so a Dask worker with several threads
    gives each thread its own FMU instance.  Returns None if the FMU does not
    load; :func:`load_error` then says why.
    """
    key = (fmu_path, threading.get_ident())
    m = _WORKER.get(key)
    if m is None:
        from harness.cosim.master import Master

        try:
            m = Master(fmu_path, instance_name=f"worker-{os.getpid()}-{len(_WORKER)}")
        except Exception as exc:  # noqa: BLE001 - reported per task by the task itself
            _WORKER["load_error"] = f"cannot load FMU: {type(exc).__name__}: {exc}"
            return None
        _WORKER[key] = m
        atexit.register(m.close)
    return m


def load_error() -> str:
    """Why :func:`worker_master` returned None in this process ("" if it did not)."""
    return _WORKER.get("load_error", "")


def _init_worker(fmu_path: str, designs: dict | None = None) -> None:
    from harness.servo.drives import seed_designs

    seed_designs(designs or {})
    worker_master(fmu_path)


def _run_task(args) -> dict:
    fn, payload, fmu_path = args
    return fn(payload, worker_master(fmu_path))


def _fmu_file(fmu_bytes: bytes, digest: str) -> str:
    """This worker process's copy of a scattered FMU, written once into a folder removed at exit."""
    with _LOCK:
        path = _WORKER.get(("file", digest))
        if path is None:
            folder = tempfile.mkdtemp(prefix="campaign-fmu-")
            atexit.register(shutil.rmtree, folder, True)
            path = str(Path(folder) / f"{digest}.fmu")
            Path(path).write_bytes(fmu_bytes)
            _WORKER[("file", digest)] = path
    return path


def _dask_task(fn, payload, fmu_bytes: bytes, digest: str, designs: dict) -> dict:
    """Dask task: materialise the scattered FMU once per worker process, then run ``fn``."""
    from harness.servo.drives import seed_designs

    seed_designs(designs)
    return fn(payload, worker_master(_fmu_file(fmu_bytes, digest)))


class LocalBackend:
    """``jobs`` spawned processes (1: this process), one reused FMU instance per process."""

    def __init__(self, jobs: int = 1):
        if jobs < 1:
            raise ValueError("jobs must be >= 1")
        self.jobs = jobs
        self.name = f"local x{jobs}"

    def map(self, fn: Task, payloads: list, fmu: Path, designs: dict | None = None) -> Iterable[dict]:
        """Rows of ``fn`` over ``payloads``, in completion order; ``designs`` seed the workers' gain designs."""
        args = [(fn, p, str(fmu)) for p in payloads]
        if self.jobs == 1:
            for a in args:
                yield _run_task(a)
            return
        import multiprocessing

        pool = multiprocessing.get_context("spawn").Pool(self.jobs, initializer=_init_worker,
                                                         initargs=(str(fmu), designs))
        try:
            yield from pool.imap_unordered(_run_task, args)
            pool.close()
        except BaseException:
            pool.terminate()  # an interrupted campaign stops its workers at once; finished rows are on disk
            raise
        finally:
            pool.join()

    def close(self) -> None:
        """Nothing to release (the pool lives only inside :meth:`map`)."""


class DaskBackend:
    """A ``dask.distributed`` client or scheduler address; the FMU's bytes are scattered to the workers."""

    def __init__(self, client_or_address):
        from dask.distributed import Client

        if isinstance(client_or_address, str):
            self.client = Client(client_or_address)
            self._own = True
        else:
            self.client = client_or_address
            self._own = False
        self.name = f"dask {self.client.scheduler.address}"

    def map(self, fn: Task, payloads: list, fmu: Path, designs: dict | None = None) -> Iterable[dict]:
        """Rows of ``fn`` over ``payloads``, in completion order."""
        from dask.distributed import as_completed

        data = Path(fmu).read_bytes()
        digest = hashlib.sha256(data).hexdigest()[:16]
        shipped = self.client.scatter(data, broadcast=True)
        seeded = self.client.scatter(designs or {}, broadcast=True)
        futures = [self.client.submit(_dask_task, fn, p, shipped, digest, seeded, pure=False,
                                      key=f"task-{digest}-{i}") for i, p in enumerate(payloads)]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        except BaseException:
            self.client.cancel(futures)
            raise

    def close(self) -> None:
        if self._own:
            self.client.close()
