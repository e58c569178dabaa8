"""Worker threads for batch loops whose numpy calls release the GIL.

numpy releases the GIL inside its ufunc loops and matrix products, so blocks of a
batch evaluated on two threads overlap wherever Python is not dispatching the next call:
the forward kinematics of 10^4 states take 3.8-4.5 ms on the two cores of the
development machine against 4.6-5.9 ms on one (``benchmarks/render.py``), and a tracker
step of 10^4 particles 0.34-0.42 s against 0.46-0.49 s (``benchmarks/track.py``).

The results do not depend on the thread count: every particle's likelihood and every
state's kinematics are computed alone (the likelihood's chunks and the kinematics'
blocks change size with the thread count, which changed no bit of the results here:
OpenBLAS 0.3, batches of 4096 to 10^5 states and 1 to 1025 particles on 1 to 5 threads).

``EIGENWALK_NUM_THREADS`` sets how many threads a batch may use (1 turns threading off,
at most :data:`MOST_THREADS`); by default, the CPUs this process may run on (within its
control group's CPU quota, :func:`cgroup_cpu_quota`), at most :data:`MAX_THREADS`.

The workers are daemon threads of this module's own (not a ``concurrent.futures``
executor, which refuses work once the interpreter begins to shut down, as in an atexit
handler, and which queues a job before it starts the thread that may fail to start).
"""

from __future__ import annotations

import math
import os
import queue
import threading
from collections.abc import Callable, Sequence
from functools import lru_cache, partial
from pathlib import Path
from typing import Any

from .errors import InputError

__all__ = ["MAX_THREADS", "MOST_THREADS", "n_threads", "cgroup_cpu_quota", "run_all",
           "for_each"]

#: Most threads by default: beyond a few, the threads wait on each other for the GIL.
MAX_THREADS = 4

#: Most threads ``EIGENWALK_NUM_THREADS`` may ask for.
MOST_THREADS = 64


class _Job:
    """A job for a worker, and what became of it."""

    __slots__ = ("run", "done", "error")

    def __init__(self, run: Callable[[], None]) -> None:
        self.run = run
        self.done = threading.Event()
        self.error: BaseException | None = None


class _Workers:
    """Daemon threads that take jobs from one queue, started as more are needed."""

    def __init__(self) -> None:
        self.jobs: queue.SimpleQueue[_Job] = queue.SimpleQueue()
        self.size = 0
        self.lock = threading.Lock()

    def grow(self, size: int) -> int:
        """Start threads until there are ``size`` (fewer when the system refuses more);
        returns how many there are."""
        with self.lock:
            while self.size < size:
                try:
                    threading.Thread(target=self._work, name=f"eigenwalk-{self.size}",
                                     daemon=True).start()
                except RuntimeError:        # "can't start new thread"
                    break
                self.size += 1
            return self.size

    def _work(self) -> None:
        while True:
            job = self.jobs.get()
            try:
                job.run()
            except BaseException as exc:    # raised again by run_all, on the caller
                job.error = exc
            finally:
                job.done.set()


_workers = _Workers()


def _forget_workers() -> None:
    # A forked child inherits the queue but not the threads, and would wait for ever on
    # the jobs it queues (or on the lock, if a thread held it): it starts its own.
    global _workers
    _workers = _Workers()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_workers)


def n_threads() -> int:
    """Threads a batch may use: ``EIGENWALK_NUM_THREADS``, else the CPUs available to this
    process (its affinity mask, within its control group's CPU quota), at most
    :data:`MAX_THREADS`.

    A count set by hand is used as it is: more threads than CPUs only wait for each
    other (and for the GIL).

    Returns
    -------
    int
        At least 1.

    Raises
    ------
    InputError
        When ``EIGENWALK_NUM_THREADS`` is set but not a whole number from 1 to
        :data:`MOST_THREADS` (ASCII digits).
    """
    value = os.environ.get("EIGENWALK_NUM_THREADS", "").strip()
    if value:
        if not (value.isascii() and value.isdigit()) or not 1 <= int(value) <= MOST_THREADS:
            raise InputError(f"EIGENWALK_NUM_THREADS must be a whole number from 1 to "
                             f"{MOST_THREADS}, got {value!r}")
        return int(value)
    return max(1, min(_cpus_available(), MAX_THREADS))


@lru_cache(maxsize=1)
def _cpus_available() -> int:
    """The CPUs this process may run on, within its control group's CPU quota."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:      # not on Linux
        cpus = os.cpu_count() or 1
    quota = cgroup_cpu_quota()
    return cpus if quota is None else min(cpus, max(1, math.ceil(quota)))


def cgroup_cpu_quota(root: str | os.PathLike = "/sys/fs/cgroup") -> float | None:
    """The CPU quota of this process' control group, in CPUs, or None without one.

    A container started with a CPU limit (``docker run --cpus 2``) still sees every CPU
    of its host in its affinity mask; its threads beyond the quota are only throttled.
    Reads cgroup v2's ``cpu.max`` ("quota period", or "max") and else cgroup v1's
    ``cpu/cpu.cfs_quota_us`` and ``cpu/cpu.cfs_period_us`` (quota -1: none) under
    ``root``; a file that is missing or unreadable counts as no quota.
    """
    root = Path(root)
    try:
        quota, period = (root / "cpu.max").read_text().split()[:2]
    except (OSError, ValueError):
        try:
            quota = (root / "cpu" / "cpu.cfs_quota_us").read_text().strip()
            period = (root / "cpu" / "cpu.cfs_period_us").read_text().strip()
        except OSError:
            return None
    try:
        quota_us, period_us = float(quota), float(period)
    except ValueError:          # "max": no quota
        return None
    if not (quota_us > 0 and period_us > 0 and math.isfinite(quota_us / period_us)):
        return None
    return quota_us / period_us


def run_all(jobs: Sequence[Callable[[], None]]) -> None:
    """Run ``jobs`` at once: the first on this thread, the others on worker threads.

    Parameters
    ----------
    jobs : sequence of callables
        Each is called once, with no arguments. A job must not call ``run_all`` itself:
        its jobs would queue behind the workers that wait for them.

    Raises
    ------
    BaseException
        When any job raised: the exception of the first of them in the order of
        ``jobs``, once every job has finished (they may write into shared arrays).
    """
    if not jobs:
        return
    queued = [_Job(run) for run in jobs[1:]]
    if queued and _workers.grow(len(queued)) == 0:
        # the system starts no thread: the caller runs every job
        inline, queued = list(jobs), []
    else:
        # as many workers as jobs, or fewer when the system refuses more (they share
        # the queue)
        inline = [jobs[0]]
        for job in queued:
            _workers.jobs.put(job)
    errors: dict[int, BaseException] = {}
    for index, run in enumerate(inline):
        try:
            run()
        except BaseException as exc:
            errors[index] = exc
    for index, job in enumerate(queued, start=1):
        job.done.wait()
        if job.error is not None:
            errors[index] = job.error
    if errors:
        raise errors[min(errors)]


def for_each(items: Sequence[Any], function: Callable[[Any], None], threads: int) -> None:
    """Call ``function(item)`` for every item, the items dealt in turn to ``threads``
    threads (at most one per item; the first is this thread), through :func:`run_all`."""
    count = min(threads, len(items))
    run_all([partial(_each_of, items[first::count], function) for first in range(count)])


def _each_of(items: Sequence[Any], function: Callable[[Any], None]) -> None:
    for item in items:
        function(item)
