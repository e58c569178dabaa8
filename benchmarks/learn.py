"""Timings of the learning stage.

Run ``python benchmarks/learn.py`` from the repository root. Prints

- the SNR curve of a 5000-frame, 19-angle sequence over 201 candidate periods (goal
  < 50 ms), best of several runs;
- ``learn_prior`` on all CMU training walks (goal < 3 s), reading excluded, when the
  CMU data is found (``EIGENWALK_CMU`` or ``../shared/data/mocap/cmu``);
- ``fill_missing`` on the same walks.

Timings depend on the machine and on what else runs on it; on a shared machine with
more busy threads than cores, a multi-threaded BLAS can be many times slower than a
single-threaded one, so ``--threads`` (default 1) sets OPENBLAS_NUM_THREADS,
OMP_NUM_THREADS and MKL_NUM_THREADS before numpy loads.
"""

from __future__ import annotations

import argparse
import os
import sys
import time


def best_of(function, repeat: int) -> float:
    """Shortest wall time of ``repeat`` calls, seconds."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", default="1",
                        help="BLAS threads (default 1; 'keep' leaves the environment alone)")
    parser.add_argument("--repeat", type=int, default=5,
                        help="runs per timing (best kept; default: 5)")
    args = parser.parse_args()
    if args.threads != "keep":
        for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ[name] = args.threads
    if "numpy" in sys.modules and args.threads != "keep":
        print("warning: numpy was loaded before the thread setting", file=sys.stderr)

    import numpy as np

    from eigenwalk import learn_prior
    from eigenwalk.datasets import CMU_TRAINING_SUBJECTS, find_cmu
    from eigenwalk.learn import fill_missing, snr_curve

    print(f"BLAS threads: {os.environ.get('OPENBLAS_NUM_THREADS', 'default')}; "
          f"cores: {os.cpu_count()}; load average: {os.getloadavg()[0]:.2f}")
    z = np.random.default_rng(0).standard_normal((5000, 19))
    periods = range(50, 251)
    snr_curve(z, periods)
    seconds = best_of(lambda: snr_curve(z, periods), args.repeat)
    print(f"snr_curve 5000 frames x 19 angles x 201 periods: {1e3 * seconds:.1f} ms "
          f"(goal < 50 ms)")
    holed = z.copy()
    holed[np.random.default_rng(1).random(z.shape) < 0.2] = np.nan
    seconds = best_of(lambda: snr_curve(holed, periods), args.repeat)
    print(f"  same with 20% missing: {1e3 * seconds:.1f} ms")

    folder = find_cmu()
    if folder is None:
        print("CMU data not found: learn_prior timing skipped")
        return 0
    from eigenwalk.errors import InputError
    from eigenwalk.io import read_cmu_walks

    start = time.perf_counter()
    try:
        seqs = read_cmu_walks(folder, CMU_TRAINING_SUBJECTS, columns=None, quiet=True)
    except InputError as error:     # EIGENWALK_CMU set to a folder without the walks
        print(f"CMU training walks not read from {folder} ({error}): learn_prior timing "
              "skipped")
        return 0
    print(f"read {len(seqs)} CMU training walks ({sum(s.n_frames for s in seqs)} frames): "
          f"{time.perf_counter() - start:.2f} s")
    repeat = max(1, args.repeat // 2)
    seconds = best_of(lambda: learn_prior(seqs, quiet=True), repeat)
    prior = learn_prior(seqs, quiet=True)
    report = prior.metadata["report"]
    print(f"learn_prior on all CMU training walks: {seconds:.2f} s (goal < 3 s); "
          f"alignment {report['alignment']['n_iter']} iterations, "
          f"FPCA {report['fpca']['n_iter']} iterations")
    seconds = best_of(lambda: fill_missing(seqs, quiet=True), repeat)
    print(f"fill_missing on the same walks: {seconds:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
