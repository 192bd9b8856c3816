"""Where sweep cases run: this process, spawned local processes, or a Dask cluster.

* :class:`LocalBackend` (default): ``jobs`` spawned worker processes; each
  loads the FMU once and reuses its instance for every task it runs
  (``fmi2Reset`` between runs, in :class:`harness.cosim.master.Master`).
* :class:`DaskBackend`: a ``dask.distributed`` client (or a scheduler
  address).  The FMU's bytes are scattered to every worker once per map;
  each worker process writes them to a temporary folder and keeps one
  instance per thread, as above.  When the map ends, every worker closes
  those instances and removes the folder and the instances' extraction
  folders (a task still running after Ctrl-C leaves them to the worker's
  exit).

A backend maps a *task* ``fn(payload, master)`` over payloads: ``fn`` is a
module-level function (picklable by name) that gets the worker's
:class:`~harness.cosim.master.Master`, or None with the load error in
:func:`load_error`, and returns a row (dict).  An interrupted map stops its
workers at once.
"""
from __future__ import annotations

import atexit
import contextlib
import hashlib
import os
import shutil
import sys
import tempfile
import threading
import uuid
from pathlib import Path
from typing import Callable, Iterable

_WORKER: dict = {}
_LOCK = threading.Lock()
#: Tasks running per scattered FMU (digest) in this worker process.
_BUSY: dict = {}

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


def _init_worker(fmu_path: str, designs: dict | None = None, design_hook=None) -> None:
    """Pool initializer: the parent's designs and design hook, Ctrl-C left to the parent, the FMU loaded."""
    import signal

    from harness.servo import drives

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the pool; no traceback per worker
    _exit_with_parent()
    drives.seed_designs(designs or {})
    drives.design_hook = design_hook
    worker_master(fmu_path)


def _parent_gone() -> bool:
    """True in a pool worker whose parent process has died (a SIGKILL of the command)."""
    import multiprocessing

    parent = multiprocessing.parent_process()
    return parent is not None and not parent.is_alive()


def _exit_with_parent() -> None:
    """Pool workers leave quietly when the parent dies: at once, instead of failing to send a row.

    Without this, a SIGKILL of the command leaves its workers running their
    case and then printing a BrokenPipeError traceback each.  A daemon thread
    waits on the parent's sentinel and ends the process with ``os._exit``.
    """
    import multiprocessing
    from multiprocessing.connection import wait

    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch():
        wait([parent.sentinel])
        os._exit(0)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


#: Warning filter handed to multiprocessing's resource tracker (see :func:`_quiet_resource_tracker`).
TRACKER_WARNINGS = "ignore:resource_tracker:UserWarning"


def _quiet_resource_tracker() -> None:
    """Start-up flag for the resource tracker: no "leaked semaphore objects" line after a SIGKILL.

    The pool's queues hold POSIX semaphores, which multiprocessing's resource
    tracker (a process of its own) registers.  When the command is killed, the
    tracker unlinks them itself, then warns that it found them: the semaphores
    are gone (tests/harness/campaigns/test_interrupt.py checks /dev/shm), and the
    line only alarms.  The tracker takes its warning filters from this process's
    ``sys.warnoptions`` when it starts (``multiprocessing.util._args_from_interpreter_flags``),
    so this filter must be in place before the first pool.
    """
    if TRACKER_WARNINGS not in sys.warnoptions:
        sys.warnoptions.append(TRACKER_WARNINGS)


@contextlib.contextmanager
def sigint_ignored():
    """Ctrl-C ignored inside the block (in the main thread; elsewhere signals cannot be set and nothing changes)."""
    import signal

    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _picklable_design_hook():
    """This process's :data:`harness.servo.drives.design_hook` if it can go to a spawned worker, else None."""
    import pickle

    from harness.servo import drives

    try:
        pickle.dumps(drives.design_hook)
    except Exception:  # noqa: BLE001 - a lambda or closure stays in this process
        return None
    return drives.design_hook


def _run_task(args) -> dict:
    fn, payload, fmu_path = args
    row = fn(payload, worker_master(fmu_path))
    if _parent_gone():  # nobody to send the row to: leave before the pipe's BrokenPipeError
        os._exit(0)
    return row


def _fmu_file(fmu_bytes: bytes, digest: str) -> str:
    """This worker process's copy of a scattered FMU, written once into a temporary folder; marks it in use.

    :func:`_release_fmu` removes the folder after the map (and, as a last
    resort, so does the exit of the worker process).
    """
    with _LOCK:
        path = _WORKER.get(("file", digest))
        if path is None:
            folder = tempfile.mkdtemp(prefix="campaign-fmu-")
            atexit.register(shutil.rmtree, folder, True)
            path = str(Path(folder) / f"{digest}.fmu")
            Path(path).write_bytes(fmu_bytes)
            _WORKER[("file", digest)] = path
        _BUSY[digest] = _BUSY.get(digest, 0) + 1
    return path


def _release_fmu(digest: str) -> bool:
    """Worker side, after a map: close this process's instances of a scattered FMU and remove its folders.

    The instances' extraction folders go with them (``Master.close``).  Does
    nothing while a task still uses the FMU (a cancelled map's running task;
    the worker's exit removes those) and returns whether it released.
    """
    with _LOCK:
        path = _WORKER.get(("file", digest))
        if path is None or _BUSY.get(digest, 0):
            return False
        for key in [k for k in _WORKER if isinstance(k, tuple) and k[0] == path]:
            _WORKER.pop(key).close()
        del _WORKER[("file", digest)]
    shutil.rmtree(Path(path).parent, ignore_errors=True)
    return True


def _dask_task(fn, payload, fmu_bytes: bytes, digest: str, designs: dict) -> dict:
    """Dask task: materialise the scattered FMU once per worker process, then run ``fn``."""
    from harness.servo.drives import seed_designs

    seed_designs(designs)
    path = _fmu_file(fmu_bytes, digest)
    try:
        return fn(payload, worker_master(path))
    finally:
        with _LOCK:
            _BUSY[digest] -= 1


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

        _quiet_resource_tracker()
        pool = multiprocessing.get_context("spawn").Pool(self.jobs, initializer=_init_worker,
                                                         initargs=(str(fmu), designs, _picklable_design_hook()))
        try:
            yield from pool.imap_unordered(_run_task, args)
            pool.close()
        except BaseException:
            with sigint_ignored():  # a second Ctrl-C must not break the pool's shutdown (it hung in a lock)
                pool.terminate()  # an interrupted campaign stops its workers at once; finished rows are on disk
            raise
        finally:
            with sigint_ignored():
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
        # One scatter of a list: each item is one object (a dict would be split into one key per entry).
        # No broadcast: the workers fetch the data with their first task; broadcast's replication step
        # once hung the map for good.  hash=False: keys of this map only, so the release of the last
        # map's copy never races this one.
        shipped, seeded = self.client.scatter([data, designs or {}], hash=False)
        run = uuid.uuid4().hex[:8]  # task keys of this map only: never an earlier map's result
        futures = [self.client.submit(_dask_task, fn, p, shipped, digest, seeded, pure=False,
                                      key=f"task-{digest}-{run}-{i}") for i, p in enumerate(payloads)]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        except BaseException:
            self.client.cancel(futures)
            raise
        finally:
            self._release(digest)

    def _release(self, digest: str) -> None:
        """Remove every worker's copy of the FMU and its extracted instances (:func:`_release_fmu`)."""
        try:
            self.client.run(_release_fmu, digest)
        except Exception:  # noqa: BLE001 - a lost worker or cluster: its process exit removes them
            pass

    def close(self) -> None:
        """Close the client if this backend opened it (from an address)."""
        if self._own:
            self.client.close()
