"""Benchmark of one tracker step: N = 10^4 particles, 10 limbs, 64 samples, 640x480.

Measures, in one run:

* the wall time of ``tracker.step(frame)`` (predict + likelihood + update) and the
  frames/s it gives, and its CPU time (``time.process_time``, summed over the threads; the
  step deals its likelihood chunks and forward kinematics out to
  :func:`eigenwalk._threads.n_threads` threads, ``EIGENWALK_NUM_THREADS``, 2 on the
  development machine);
* the "gather floor": two ``cv2.remap`` calls (bilinear) over the same number of points
  (N x L x n_s for I_t and again for I_{t-1}) on as many OpenCV threads as the step
  uses, and the ratio step / floor; the floor and the ratio on one thread are printed
  beside them;
* the peak memory of a step (tracemalloc, which sees numpy's allocations) and the
  process's peak resident size;
* how many distinct states at t-1 the timed steps had (after resampling, copies of few
  ancestors: the model then computes their side of the likelihood once each, see
  :mod:`eigenwalk.tracking.model`), and the CPU time of the likelihood alone when every
  particle has its own state at t-1 (the direct path, the worst case);
* optionally a cProfile of one step (``--profile``), run on one thread: cProfile sees
  only the thread that starts it.

The tracker timed is the random-walk baseline (default body, the camera 6 m away, the
state at zero angles), so that no learned prior is needed: its step runs the same
likelihood and filter as the cyclic tracker's, whose transition adds the prior's spline
evaluation.

Goals of the issue: >= 15 frames/s, ratio <= 2, peak < 1 GiB. Timings are noisy on a
shared machine: run it alone when the figures matter.

Usage::

    python benchmarks/track.py [--particles 10000] [--repeat 3] [--chunk C] [--profile]

``--chunk`` overrides ``LikelihoodParams.chunk`` (particles per vectorised block; the
default is the tracker's own setting).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import resource
import time
import tracemalloc
from pathlib import Path
from unittest import mock

import numpy as np

from eigenwalk._threads import n_threads
from eigenwalk.body import Body, Camera
from eigenwalk.datasets import find_cmu
from eigenwalk.tracking import RandomWalkTracker
from eigenwalk.tracking.likelihood import LikelihoodParams

__all__ = ["main"]

#: The shared backgrounds: beside the CMU data ``EIGENWALK_CMU`` points to (see
#: :func:`eigenwalk.datasets.find_cmu`) when set, else in ``shared/`` beside the checkout.
BACKGROUNDS = (find_cmu() or Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap"
               / "cmu").parents[1] / "backgrounds"


def _frame(rng: np.random.Generator) -> np.ndarray:
    import cv2

    path = BACKGROUNDS / "coffee.png"
    if path.is_file():
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        return cv2.resize(image, (640, 480), interpolation=cv2.INTER_AREA)
    return rng.integers(0, 256, size=(480, 640), dtype=np.uint8)


def gather_floor(n_points: int, frame: np.ndarray, rng: np.random.Generator,
                 repeat: int, threads: int = 1) -> float:
    """Best wall time of two bilinear ``cv2.remap`` calls over ``n_points`` points each,
    on ``threads`` of OpenCV's threads."""
    import cv2

    before = cv2.getNumThreads()
    cv2.setNumThreads(threads)
    try:
        return _best_remaps(n_points, frame, rng, repeat)
    finally:
        cv2.setNumThreads(before)


def _best_remaps(n_points: int, frame: np.ndarray, rng: np.random.Generator,
                 repeat: int) -> float:
    import cv2

    width = 1000
    rows = -(-n_points // width)
    map_x = rng.uniform(0, frame.shape[1] - 1, (rows, width)).astype(np.float32)
    map_y = rng.uniform(0, frame.shape[0] - 1, (rows, width)).astype(np.float32)
    source = frame.astype(np.float32)
    best = np.inf
    for _ in range(repeat):
        began = time.perf_counter()
        cv2.remap(source, map_x, map_y, cv2.INTER_LINEAR)
        cv2.remap(source, map_x, map_y, cv2.INTER_LINEAR)
        best = min(best, time.perf_counter() - began)
    return best


def main(argv=None) -> dict:
    """Run the benchmark, print and return the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--particles", type=int, default=10_000, help="particles N")
    parser.add_argument("--samples", type=int, default=64,
                        help="surface samples per limb n_s")
    parser.add_argument("--repeat", type=int, default=3,
                        help="timed steps (and floor measurements); the fastest is reported")
    parser.add_argument("--chunk", type=int, default=None,
                        help="particles per likelihood chunk (None: LikelihoodParams')")
    parser.add_argument("--profile", action="store_true",
                        help="also print a cProfile of one step, run on one thread (12 "
                             "functions of most own time)")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    body = Body.default()
    camera = Camera.look_at(eye=(0.0, 1.0, 6.0), target=(0.0, 0.9, 0.0), size=(640, 480))
    frame = _frame(rng)
    params = None if args.chunk is None else LikelihoodParams(chunk=args.chunk)
    tracker = RandomWalkTracker(body, camera, n_particles=args.particles,
                                n_samples=args.samples, likelihood=params, rng=1)
    init = tracker.initial_state(np.zeros(19), [0.0, 0.9, 0.0], [0.0, np.pi / 2, 0.0])
    tracker.start(init, frame)
    tracker.step(frame)  # warm-up
    step_times, cpu_times = [], []
    for _ in range(args.repeat):
        began, began_cpu = time.perf_counter(), time.process_time()
        tracker.step(frame)
        step_times.append(time.perf_counter() - began)
        cpu_times.append(time.process_time() - began_cpu)
    step = min(step_times)
    step_cpu = min(cpu_times)
    distinct = np.unique(tracker.model.last_x_prev, axis=0).shape[0]
    # The particles at t stand in for n distinct states at t-1.
    model = tracker.model
    transforms = model.limb_transforms(tracker.filter.particles)
    direct_cpu = np.inf
    for _ in range(args.repeat):
        began_cpu = time.process_time()
        tracker.likelihood(transforms, transforms, frame, frame)
        direct_cpu = min(direct_cpu, time.process_time() - began_cpu)
    n_points = args.particles * body.n_limbs * args.samples
    threads = n_threads()
    floor = gather_floor(n_points, frame, rng, args.repeat, threads=threads)
    floor_one = gather_floor(n_points, frame, rng, args.repeat, threads=1)
    tracemalloc.start()
    tracker.step(frame)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    figures = {"particles": args.particles, "limbs": body.n_limbs, "samples": args.samples,
               "chunk": tracker.likelihood.params.chunk, "threads": threads,
               "image": [640, 480], "step_seconds": step, "frames_per_second": 1.0 / step,
               "step_cpu_seconds": step_cpu, "cpu_frames_per_second": 1.0 / step_cpu,
               "distinct_previous_states": distinct,
               "likelihood_all_distinct_cpu_seconds": direct_cpu,
               "gather_floor_seconds": floor, "ratio_to_floor": step / floor,
               "gather_floor_one_thread_seconds": floor_one,
               "ratio_to_one_thread_floor": step / floor_one,
               "peak_traced_MiB": peak / 2 ** 20,
               "max_rss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    print(json.dumps(figures, indent=2))
    if args.profile:
        # cProfile sees the thread that enables it only: the profiled step runs the
        # likelihood's chunks on this one thread (the environment is read per batch)
        profile = cProfile.Profile()
        with mock.patch.dict(os.environ, EIGENWALK_NUM_THREADS="1"):
            profile.enable()
            try:
                tracker.step(frame)
            finally:
                profile.disable()
        text = io.StringIO()
        pstats.Stats(profile, stream=text).sort_stats("tottime").print_stats(12)
        print(text.getvalue())
    return figures


if __name__ == "__main__":
    main()
