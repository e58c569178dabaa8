"""Per-step time of eigenwalk's SIR filter against the bootstrap filter of ``particles``.

Both filters run the same model (the univariate growth model of
:class:`eigenwalk.filters.UnivariateGrowthModel`), on the same simulated observations, with
the same N (10^4 and 10^5 by default), systematic resampling and adaptive resampling when
ESS < N/2. Printed per N: each library's time per step, the time its model alone takes
(the same draws and densities without any filtering), their difference (the filter's
overhead), and the ratios eigenwalk / particles of both; the goal of issue 3 is an
overhead ratio of at most 0.5. The two log-evidence estimates are printed too, as a check
that both ran the same model (they agree to within Monte Carlo error).

Usage::

    python benchmarks/filters.py                     # N = 10^4 and 10^5, 100 steps
    python benchmarks/filters.py --n 10000 --steps 50 --repeats 5
    python benchmarks/filters.py --particles-python /path/to/env/bin/python
    python benchmarks/filters.py --no-particles      # eigenwalk only

``particles`` pins numpy < 2, which eigenwalk's own environment (opencv-python-headless 5
needs numpy 2) refuses, so it never becomes a dependency: it runs in a virtual environment
of its own, in a subprocess: ``--particles-python`` names an interpreter that imports
``particles`` (refused when it cannot), or else the script creates that environment on
first use at ``--venv`` (default ``$EIGENWALK_CACHE/particles-venv``, with
``EIGENWALK_CACHE`` defaulting to ``$XDG_CACHE_HOME/eigenwalk`` or ``~/.cache/eigenwalk``)
by running ``python -m venv`` and ``pip install "numpy<2" particles`` (this needs the
package index once; later runs reuse the environment). An existing virtual environment
there gets the two packages installed; a non-empty folder that is not one is refused,
never cleared. Observations travel to the subprocess as JSON on
its stdin; its timings come back as JSON on stdout.

Timings are process CPU time (``time.process_time``, which other processes on a shared
machine disturb far less than wall-clock time), the best of ``--repeats`` runs of
``--steps`` steps each, taken over ``--rounds`` alternating rounds of eigenwalk and
particles so that both see the same machine load. They remain noisy on a loaded machine:
rerun when the ratio matters.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import venv
from pathlib import Path

import numpy as np

from eigenwalk.filters import ParticleFilter, UnivariateGrowthModel

__all__ = ["main", "simulate_from_x0", "time_eigenwalk", "time_particles",
           "ensure_particles_python"]

#: Run inside the particles environment: reads the job on stdin, prints timings as JSON.
_PARTICLES_TIMING = r"""
import json, sys, time
import numpy as np
import particles
from particles import distributions as dists
from particles import state_space_models as ssm

job = json.load(sys.stdin)


class Growth(ssm.StateSpaceModel):
    default_params = {"sigma_v": job["sigma_v"], "sigma_w": job["sigma_w"],
                      "sigma_0": job["sigma_0"]}

    def PX0(self):
        return dists.Normal(loc=0.0, scale=self.sigma_0)

    def PX(self, t, xp):
        drift = 0.5 * xp + 25.0 * xp / (1.0 + xp * xp) + 8.0 * np.cos(1.2 * t)
        return dists.Normal(loc=drift, scale=self.sigma_v)

    def PY(self, t, xp, x):
        return dists.Normal(loc=x * x / 20.0, scale=self.sigma_w)


def model_only(model, n):
    # the model's own cost per step: the draws and densities the filter asks for
    x = model.PX0().rvs(size=n)
    model.PY(0, None, x).logpdf(data[0])
    for t in range(1, len(data)):
        x = model.PX(t, x).rvs(size=n)
        model.PY(t, None, x).logpdf(data[t])


data = np.array(job["zs"])
out = {"numpy": np.__version__, "results": []}
# warm-up, untimed: numba compiles particles' resampling on first use
particles.SMC(fk=ssm.Bootstrap(ssm=Growth(), data=data[:5]), N=100, ESSrmin=1.0).run()
for n in job["n"]:
    best, best_model, log_evidence = float("inf"), float("inf"), None
    for r in range(job["repeats"]):
        np.random.seed(job["seed"] + r)
        fk = ssm.Bootstrap(ssm=Growth(), data=data)
        alg = particles.SMC(fk=fk, N=n, resampling="systematic", ESSrmin=0.5)
        start = time.process_time()
        alg.run()
        best = min(best, time.process_time() - start)
        log_evidence = float(alg.logLt)
        start = time.process_time()
        model_only(Growth(), n)
        best_model = min(best_model, time.process_time() - start)
    out["results"].append({"n": n, "seconds_per_step": best / len(data),
                           "model_seconds_per_step": best_model / len(data),
                           "log_evidence": log_evidence})
json.dump(out, sys.stdout)
"""


def _cache_dir() -> Path:
    root = os.environ.get("EIGENWALK_CACHE")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "eigenwalk"


def _can_import_particles(python: str) -> bool:
    probe = subprocess.run([python, "-c", "import particles"], capture_output=True)
    return probe.returncode == 0


def ensure_particles_python(venv_dir: Path) -> str:
    """Return the interpreter of a virtual environment with ``particles``, creating it once.

    An existing virtual environment without ``particles`` gets it installed (with
    ``numpy<2``); nothing in it is removed. A folder that is neither absent, empty nor a
    virtual environment is refused, so that no file of the user's is written over.

    Parameters
    ----------
    venv_dir : Path
        Where the environment lives (created when absent or empty).

    Returns
    -------
    str
        Path of its ``python``.

    Raises
    ------
    SystemExit
        For a non-empty folder that is not a virtual environment.
    """
    python = venv_dir / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    if python.exists() and _can_import_particles(str(python)):
        return str(python)
    if (venv_dir / "pyvenv.cfg").is_file() and python.exists():
        print(f"installing particles into the virtual environment {venv_dir} ...",
              file=sys.stderr)
    elif venv_dir.exists() and (not venv_dir.is_dir() or any(venv_dir.iterdir())):
        raise SystemExit(f"{venv_dir} is not a virtual environment (no pyvenv.cfg and "
                         f"{python.relative_to(venv_dir)}) and not empty: give --venv a new "
                         "folder, or --particles-python an interpreter that imports particles")
    else:
        print(f"creating a virtual environment for particles at {venv_dir} ...",
              file=sys.stderr)
        venv.create(venv_dir, with_pip=True)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "numpy<2", "particles"],
                   check=True)
    return str(python)


def simulate_from_x0(model: UnivariateGrowthModel, n_steps: int, seed: int) -> np.ndarray:
    """Observations z_0..z_{T-1} of x_0..x_{T-1} (particles' convention: X_0 is observed).

    Returns
    -------
    ndarray, shape (T, 1)
    """
    rng = np.random.default_rng(seed)
    x = model.initial(1, rng)
    zs = np.empty((n_steps, 1))
    for t in range(n_steps):
        if t:
            x = model.transition(x, rng, t=t)
        zs[t] = x[0] ** 2 / 20.0 + model.sigma_w * rng.standard_normal()
    return zs


def _model_only(model: UnivariateGrowthModel, zs: np.ndarray, n: int, seed: int) -> None:
    """The model's own work per run: the draws and densities the filter asks for."""
    rng = np.random.default_rng(seed)
    x = model.initial(n, rng)
    model.log_likelihood(x, zs[0])
    for t in range(1, len(zs)):
        x = model.transition(x, rng, t=t)
        model.log_likelihood(x, zs[t])


def time_eigenwalk(model: UnivariateGrowthModel, zs: np.ndarray, n: int, repeats: int,
                   seed: int) -> tuple[float, float, float]:
    """Best seconds per step of ParticleFilter and of the model alone, and the log evidence.

    The first observation conditions the initial cloud directly (an ``update`` before any
    ``predict``), as particles' ``Bootstrap`` does with ``data[0]`` and X_0. The timed run
    includes the filter's construction (its initial draw), as particles' run and both
    model-only runs include X_0's.
    """
    best, best_model, log_evidence = float("inf"), float("inf"), float("nan")
    for r in range(repeats):
        start = time.process_time()
        pf = ParticleFilter(model, n, resample="systematic", ess_threshold=0.5, rng=seed + r)
        pf.update(zs[0])
        for z in zs[1:]:
            pf.predict()
            pf.update(z)
        best = min(best, time.process_time() - start)
        log_evidence = pf.log_evidence
        start = time.process_time()
        _model_only(model, zs, n, seed + r)
        best_model = min(best_model, time.process_time() - start)
    return best / len(zs), best_model / len(zs), log_evidence


def time_particles(python: str, model: UnivariateGrowthModel, zs: np.ndarray,
                   ns: list[int], repeats: int, seed: int) -> dict:
    """Run the particles timing in the interpreter ``python``; returns its JSON answer."""
    job = {"zs": zs[:, 0].tolist(), "n": ns, "repeats": repeats, "seed": seed,
           "sigma_v": model.sigma_v, "sigma_w": model.sigma_w, "sigma_0": model.sigma_0}
    done = subprocess.run([python, "-c", _PARTICLES_TIMING], input=json.dumps(job),
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"the particles timing failed:\n{done.stderr}")
    return json.loads(done.stdout)


def _positive(text: str) -> int:
    """An argparse type: a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=_positive, nargs="+", default=[10_000, 100_000],
                        help="numbers of particles (default: 10000 100000)")
    parser.add_argument("--steps", type=_positive, default=100,
                        help="observations per run (default: 100)")
    parser.add_argument("--repeats", type=_positive, default=5,
                        help="runs per N; the fastest is reported (default: 5)")
    parser.add_argument("--rounds", type=_positive, default=3,
                        help="alternating rounds of eigenwalk and particles; the fastest "
                             "of each is reported (default: 3)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    parser.add_argument("--particles-python", default=None,
                        help="interpreter that can import particles (default: the one in "
                             "--venv, created or completed when missing)")
    parser.add_argument("--venv", type=Path, default=None,
                        help="virtual environment for particles (default: "
                             f"{_cache_dir() / 'particles-venv'})")
    parser.add_argument("--no-particles", action="store_true",
                        help="time eigenwalk only")
    args = parser.parse_args(argv)

    model = UnivariateGrowthModel()
    zs = simulate_from_x0(model, args.steps, args.seed)
    python = None
    if not args.no_particles:
        python = args.particles_python
        if python is not None and not _can_import_particles(python):
            parser.error(f"--particles-python {python}: cannot import particles")
        if python is None:
            python = ensure_particles_python(args.venv or _cache_dir() / "particles-venv")
    time_eigenwalk(model, zs[:5], 100, 1, args.seed)  # warm-up, untimed, as for particles

    ours: dict[int, tuple[float, float, float]] = {}
    theirs: dict[int, dict] = {}
    numpy_theirs = None
    for _ in range(args.rounds):
        for n in args.n:
            got = time_eigenwalk(model, zs, n, args.repeats, args.seed)
            ours[n] = got if n not in ours else (min(ours[n][0], got[0]),
                                                 min(ours[n][1], got[1]), got[2])
        if python is None:
            continue
        answer = time_particles(python, model, zs, args.n, args.repeats, args.seed)
        numpy_theirs = answer["numpy"]
        for r in answer["results"]:
            if r["n"] in theirs:
                old = theirs[r["n"]]
                r["seconds_per_step"] = min(r["seconds_per_step"], old["seconds_per_step"])
                r["model_seconds_per_step"] = min(r["model_seconds_per_step"],
                                                  old["model_seconds_per_step"])
            theirs[r["n"]] = r

    print(f"growth model, {args.steps} steps, systematic resampling at ESS < N/2, "
          f"best of {args.repeats} x {args.rounds}; eigenwalk on numpy {np.__version__}"
          + (f", particles on numpy {numpy_theirs}" if numpy_theirs else ""))
    print("CPU time per step in microseconds; overhead = filter minus the model's own draws "
          "and densities; ratios are eigenwalk / particles")
    header = (f"{'N':>7} | {'eigenwalk':>9} {'model':>7} {'overhead':>8} | {'particles':>9} "
              f"{'model':>7} {'overhead':>8} | {'ratio':>5} {'ovh ratio':>9} | "
              f"{'logZ ew':>8} {'logZ pt':>8}")
    print(header)
    for n in args.n:
        step, model_step, log_z = ours[n]
        row = f"{n:>7} | {step * 1e6:>9.1f} {model_step * 1e6:>7.1f} " \
              f"{(step - model_step) * 1e6:>8.1f} | "
        if n in theirs:
            other = theirs[n]
            o_step, o_model = other["seconds_per_step"], other["model_seconds_per_step"]
            row += (f"{o_step * 1e6:>9.1f} {o_model * 1e6:>7.1f} "
                    f"{(o_step - o_model) * 1e6:>8.1f} | {step / o_step:>5.2f} "
                    f"{(step - model_step) / (o_step - o_model):>9.2f} | "
                    f"{log_z:>8.2f} {other['log_evidence']:>8.2f}")
        else:
            row += f"{'-':>9} {'-':>7} {'-':>8} | {'-':>5} {'-':>9} | {log_z:>8.2f} {'-':>8}"
        print(row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
