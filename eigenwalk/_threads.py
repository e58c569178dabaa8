"""Worker threads for batch loops whose numpy calls release the GIL.

numpy releases the GIL inside its ufunc loops and matrix products, so blocks of a
batch evaluated on two threads overlap wherever Python is not dispatching the next call:
the forward kinematics of 10^4 states take 3.6-4.1 ms on the two cores of the
development machine against 4.5-5.0 ms on one (``benchmarks/render.py``), and a tracker
step of 10^4 particles 0.35-0.42 s against 0.46-0.49 s (``benchmarks/track.py``). The
likelihood's chunks are the same on any number of threads; the blocks of the forward
kinematics are wider on several, which changed no bit of the results here (OpenBLAS 0.3,
batches of 4096 to 10^5 states on 1 to 4 threads).

``EIGENWALK_NUM_THREADS`` sets how many threads a batch may use (1 turns threading off);
by default, the CPUs this process may run on, at most :data:`MAX_THREADS`.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor

from .errors import InputError

__all__ = ["MAX_THREADS", "n_threads", "run_all"]

#: Most threads by default: beyond a few, the threads wait on each other for the GIL.
MAX_THREADS = 4

_lock = threading.Lock()
_pool: tuple[int, ThreadPoolExecutor] | None = None     # (workers, executor)


def _forget_pool() -> None:
    # A forked child inherits the executor but not its threads, and would wait for ever
    # on work submitted to it (and the lock, if a thread held it): it makes its own.
    global _lock, _pool
    _lock, _pool = threading.Lock(), None


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool)


def n_threads() -> int:
    """Threads a batch may use: ``EIGENWALK_NUM_THREADS``, else the CPUs available to this
    process, at most :data:`MAX_THREADS`.

    A count set by hand is used as it is: more threads than CPUs only wait for each
    other (and for the GIL).

    Raises
    ------
    InputError
        When ``EIGENWALK_NUM_THREADS`` is set but not a whole number >= 1 (ASCII digits).
    """
    value = os.environ.get("EIGENWALK_NUM_THREADS", "").strip()
    if value:
        if not (value.isascii() and value.isdigit()) or int(value) < 1:
            raise InputError(f"EIGENWALK_NUM_THREADS must be a whole number >= 1, got "
                             f"{value!r}")
        return int(value)
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:      # not on Linux
        cpus = os.cpu_count() or 1
    return max(1, min(cpus, MAX_THREADS))


def _submit(jobs: Sequence[Callable[[], None]]) -> list[Future]:
    """Futures of as many of ``jobs`` as the pool (grown to their number when needed)
    takes, in order: all of them, unless the interpreter is shutting down (as in an
    atexit handler), when the pool takes no more work and the caller runs the rest."""
    global _pool
    # Submitted under the lock: a pool replaced by a larger one is shut down, and no
    # other caller may still be about to submit to it.
    with _lock:
        if _pool is None or _pool[0] < len(jobs):
            if _pool is not None:
                _pool[1].shutdown(wait=False)
            _pool = (len(jobs), ThreadPoolExecutor(max_workers=len(jobs),
                                                   thread_name_prefix="eigenwalk"))
        futures: list[Future] = []
        for job in jobs:
            try:
                futures.append(_pool[1].submit(job))
            except RuntimeError:
                break
        return futures


def run_all(jobs: Sequence[Callable[[], None]]) -> None:
    """Run ``jobs`` at once: the first on this thread, the others on worker threads.

    Returns when all have finished. When any raised, the exception of the first of them
    in the order of ``jobs`` is raised then (after every job has finished, since they
    may write into shared arrays).
    """
    futures = _submit(jobs[1:]) if len(jobs) > 1 else []
    errors: dict[int, BaseException] = {}
    for index in [0, *range(1 + len(futures), len(jobs))][:len(jobs)]:
        try:
            jobs[index]()
        except BaseException as exc:
            errors[index] = exc
    for index, future in enumerate(futures, start=1):
        exc = future.exception()
        if exc is not None:
            errors[index] = exc
    if errors:
        raise errors[min(errors)]
