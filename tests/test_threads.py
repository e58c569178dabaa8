"""The worker threads of batch loops: their setting, errors and forked processes."""

from __future__ import annotations

import multiprocessing
import subprocess
import sys
import threading

import numpy as np
import pytest

from eigenwalk import _threads
from eigenwalk.body import Body
from eigenwalk.errors import InputError


@pytest.mark.parametrize("value", ["0", "-1", "two", "1.5", "\u00b2", "\uff13", "65"])
def test_a_bad_thread_count_is_refused_by_name(value, monkeypatch):
    monkeypatch.setenv("EIGENWALK_NUM_THREADS", value)
    with pytest.raises(InputError, match="EIGENWALK_NUM_THREADS"):
        _threads.n_threads()


def test_the_thread_count_follows_the_setting(monkeypatch):
    monkeypatch.setenv("EIGENWALK_NUM_THREADS", "3")
    assert _threads.n_threads() == 3
    monkeypatch.delenv("EIGENWALK_NUM_THREADS")
    assert 1 <= _threads.n_threads() <= _threads.MAX_THREADS


@pytest.mark.parametrize("files, quota", [
    ({"cpu.max": "200000 100000\n"}, 2.0),                  # cgroup v2, docker --cpus 2
    ({"cpu.max": "150000 100000\n"}, 1.5),
    ({"cpu.max": "max 100000\n"}, None),                    # v2 without a limit
    ({"cpu/cpu.cfs_quota_us": "300000\n", "cpu/cpu.cfs_period_us": "100000\n"}, 3.0),
    ({"cpu/cpu.cfs_quota_us": "-1\n", "cpu/cpu.cfs_period_us": "100000\n"}, None),
    ({"cpu.max": "garbage"}, None),
    ({}, None),                                              # no cgroup files at all
])
def test_the_cgroup_cpu_quota_is_read_from_v2_or_v1_files(tmp_path, files, quota):
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    assert _threads.cgroup_cpu_quota(tmp_path) == quota


def test_the_default_thread_count_keeps_within_the_cpu_quota(monkeypatch):
    monkeypatch.delenv("EIGENWALK_NUM_THREADS", raising=False)
    monkeypatch.setattr(_threads.os, "sched_getaffinity", lambda pid: set(range(16)))
    for quota, expected in ((None, _threads.MAX_THREADS), (1.5, 2), (0.5, 1), (3.0, 3)):
        monkeypatch.setattr(_threads, "cgroup_cpu_quota", lambda quota=quota: quota)
        _threads._cpus_available.cache_clear()
        assert _threads.n_threads() == expected
    _threads._cpus_available.cache_clear()


def test_every_job_runs_once_on_distinct_threads_and_errors_come_back():
    ran, names, gate = [], set(), threading.Barrier(3, timeout=10)

    def job(k):
        def run():
            gate.wait()         # all three at once: they cannot share a thread
            names.add(threading.get_ident())
            ran.append(k)
        return run

    _threads.run_all([job(k) for k in range(3)])
    assert sorted(ran) == [0, 1, 2] and len(names) == 3

    finished = []

    def slow():
        threading.Event().wait(0.2)
        finished.append(True)

    def fails():
        raise ValueError("from a worker")

    # the error of a worker is raised after every job has finished
    with pytest.raises(ValueError, match="from a worker"):
        _threads.run_all([lambda: None, fails, slow])
    assert finished == [True]


def _markers_in_child(queue):
    body = Body.default()
    queue.put(body.markers(np.full((5000, 19), 0.1), np.zeros(3), np.zeros(3))[-1, 0])


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(),
                    reason="no fork on this platform")
def test_a_forked_process_gets_threads_of_its_own(monkeypatch):
    # A child inherits the parent's executor but not its threads: work submitted to it
    # would never run.
    monkeypatch.setenv("EIGENWALK_NUM_THREADS", "2")
    body = Body.default()
    expected = body.markers(np.full((5000, 19), 0.1), np.zeros(3), np.zeros(3))[-1, 0]
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_markers_in_child, args=(queue,))
    child.start()
    child.join(timeout=60)
    assert child.exitcode == 0, "the forked child hung or failed"
    np.testing.assert_array_equal(queue.get(timeout=5), expected)


def test_callers_on_two_threads_while_the_workers_grow():
    errors, stop = [], threading.Event()

    def small():
        while not stop.is_set():
            try:
                _threads.run_all([lambda: None] * 2)
            except Exception as exc:     # noqa: BLE001 -- any error fails the test
                errors.append(exc)
                return

    def grow():
        for k in range(3, 40):
            _threads.run_all([lambda: None] * k)
        stop.set()

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-5)
    try:
        threads = [threading.Thread(target=small), threading.Thread(target=grow)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(timeout=60)
    finally:
        stop.set()
        sys.setswitchinterval(interval)
    assert not errors


@pytest.mark.parametrize("started", [0, 1])
def test_jobs_run_once_when_the_system_starts_too_few_threads(started, monkeypatch):
    # Near the system's thread limit a worker may fail to start: every job must still
    # run exactly once, and all of them before run_all returns.
    monkeypatch.setattr(_threads, "_workers", _threads._Workers())
    start = threading.Thread.start
    count = [0]

    def refuse(self):
        if self.name.startswith("eigenwalk-"):
            if count[0] >= started:
                raise RuntimeError("can't start new thread")
            count[0] += 1
        start(self)

    monkeypatch.setattr(threading.Thread, "start", refuse)
    ran = []

    def job(k, pause):
        def run():
            threading.Event().wait(pause)
            ran.append(k)
        return run

    _threads.run_all([job(0, 0.0), job(1, 0.2), job(2, 0.0), job(3, 0.0)])
    assert sorted(ran) == [0, 1, 2, 3]
    threading.Event().wait(0.3)
    assert sorted(ran) == [0, 1, 2, 3]
    assert _threads._workers.size == started


def test_batches_still_run_in_an_atexit_handler():
    # Once the interpreter shuts down the pool takes no work: the caller does it all.
    script = (
        "import atexit, os, numpy as np\n"
        "os.environ['EIGENWALK_NUM_THREADS'] = '2'\n"
        "from eigenwalk.body import Body\n"
        "body = Body.default()\n"
        "def at_exit():\n"
        "    out = body.limb_transforms(np.full((6000, 19), 0.2), np.zeros(3), np.zeros(3))\n"
        "    single = body.limb_transforms(np.full(19, 0.2), np.zeros(3), np.zeros(3))\n"
        "    print('same', bool(np.allclose(out, single, atol=1e-12, rtol=0)))\n"
        "atexit.register(at_exit)\n"
        "body.limb_transforms(np.zeros((6000, 19)), np.zeros(3), np.zeros(3))\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert "same True" in done.stdout, done.stderr


def test_one_body_on_several_caller_threads_at_once():
    # Each thread keeps its own workspace: callers on two threads, with different batch
    # sizes and inputs, must each get what a lone call gives.
    body = Body.default()
    rng = np.random.default_rng(7)
    inputs = [(rng.uniform(-1, 1, (n, 19)), rng.normal(size=(n, 3)),
               rng.uniform(-3, 3, (n, 3))) for n in (6000, 4500, 300)]
    expected = [(body.limb_transforms(*x), body.markers(*x)) for x in inputs]
    failures = []

    def caller(k):
        for _ in range(15):
            got = (body.limb_transforms(*inputs[k]), body.markers(*inputs[k]))
            if not all(np.array_equal(g, e) for g, e in zip(got, expected[k])):
                failures.append(k)
                return

    threads = [threading.Thread(target=caller, args=(k,)) for k in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120)
    assert not failures


def test_a_body_that_has_run_pickles_and_copies():
    import copy
    import pickle

    body = Body.default()
    x = (np.full((5000, 19), 0.3), np.zeros(3), np.zeros(3))
    want = body.limb_transforms(*x)
    for twin in (pickle.loads(pickle.dumps(body)), copy.deepcopy(body)):
        np.testing.assert_array_equal(twin.limb_transforms(*x), want)
