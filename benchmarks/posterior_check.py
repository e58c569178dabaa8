"""Posterior check of the cyclic tracker on the synthetic benchmark (a rendered CMU walk).

Protocol (that of benchmarks/track_accuracy.py, shortened):

1. learn the prior on the CMU training subjects, leaving out the walk's subject;
2. render ``--frames`` frames of ``--walk`` (default 35_05, an evaluation subject: this is
   a measurement, nothing is tuned on it) at 640x480 over coffee.png, camera at the side;
3. track with the cyclic tracker (``--particles``, default 1000) from frame 0's true pose
   plus noise, keeping the particle sets at K-1 and K (``--n-keep`` of them);
4. run ``eigenwalk check-posterior`` on frame K over the whole 13-D state (q = 5
   coefficients, phase, speed, translation, rotation), time it, and write check.json and
   check.png to ``--out``; the figures printed (and figures.json) include its verdict, the
   split R-hat and whether the walkers mixed, and the script exits with its status.

Timings are noisy on a shared machine. Usage::

    python benchmarks/posterior_check.py --out /tmp/posterior_check [--frame 10]
        [--frames 12] [--particles 1000] [--n-keep 500] [--steps 1500]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["main"]

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv=None) -> dict:
    """Run the protocol; returns the check's dictionary with the timings added."""
    from track_accuracy import (BACKGROUND, CMU, SAME_PERSON, TRAINING_SUBJECTS, noisy_pose,
                                read_walk, side_camera)

    from eigenwalk import _json
    from eigenwalk.body import Body
    from eigenwalk.cli import main as cli
    from eigenwalk.io import read_cmu_walks
    from eigenwalk.learn import learn_prior
    from eigenwalk.render import render_walk
    from eigenwalk.tracking import CyclicTracker

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--walk", default="35_05", help="CMU trial SS_TT to render")
    parser.add_argument("--frame", type=int, default=10, help="checked frame K")
    parser.add_argument("--frames", type=int, default=12, help="frames rendered and tracked")
    parser.add_argument("--step", type=int, default=4, help="mocap rows per video frame")
    parser.add_argument("--particles", type=int, default=1000, help="tracker particles N")
    parser.add_argument("--n-keep", type=int, default=500,
                        help="particles kept of the clouds at K-1 and K")
    parser.add_argument("--steps", type=int, default=1500, help="emcee steps")
    parser.add_argument("--ancestor", default="4", help="'best', 'mixture' or a count k")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the render and the tracker; seed + 1 draws the "
                             "initial pose's noise, as in track_accuracy.py")
    parser.add_argument("--out", required=True, help="output folder")
    args = parser.parse_args(argv)
    if not 1 <= args.frame < args.frames:
        parser.error(f"--frame {args.frame} must lie in 1..{args.frames - 1}: the check "
                     "compares the clouds at K-1 and K of the --frames tracked")
    subject = args.walk.split("_")[0]
    motion = read_walk(args.walk, args.frames, args.step)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    held_out = {subject} | SAME_PERSON.get(subject, set())
    began = time.perf_counter()
    prior = learn_prior(read_cmu_walks(CMU, subjects=[s for s in TRAINING_SUBJECTS
                                                      if s not in held_out], columns=None,
                                       quiet=True), quiet=True)
    prior.save(out / "prior.npz")
    learn_seconds = time.perf_counter() - began
    skeleton = CMU / subject / f"{subject}.asf"
    body = Body.from_asf(skeleton)
    rows = args.step * np.arange(args.frames)
    camera = side_camera(motion.select(["root.tx", "root.ty", "root.tz"]).angles[rows])
    camera.save(out / "camera.json")
    rendering = render_walk(motion, body, camera, background=BACKGROUND, rng=args.seed,
                            frames=args.frames, step=args.step, quiet=True)
    np.save(out / "video.npy", rendering.frames)
    tracker = CyclicTracker(prior, body, camera, n_particles=args.particles,
                            fps=rendering.fps, rng=args.seed,
                            keep_particles=(args.frame - 1, args.frame), n_keep=args.n_keep)
    began = time.perf_counter()
    result = tracker.track(rendering.frames,
                           tracker.initial_state(*noisy_pose(rendering.truth,
                                                             np.random.default_rng(args.seed + 1))),
                           quiet=True)
    track_seconds = time.perf_counter() - began
    # What 'eigenwalk track' records, so that the check rebuilds the same model.
    result.metadata.update({"seed": args.seed, "video": str(out / "video.npy"),
                            "prior": str(out / "prior.npz"), "camera": str(out / "camera.json"),
                            "skeleton": str(skeleton)})
    result.save(out / "track.json")
    began = time.perf_counter()
    status = cli(["check-posterior", str(out / "track.json"), "--frame", str(args.frame),
                  "--steps", str(args.steps), "--ancestor", args.ancestor,
                  "--out", str(out / "check.json"), "--plot", str(out / "check.png"),
                  "--quiet"])
    check_seconds = time.perf_counter() - began
    check = json.loads((out / "check.json").read_text())
    figures = {"walk": args.walk, "frame": args.frame, "particles": args.particles,
               "n_keep": args.n_keep, "steps": args.steps, "exit_status": status,
               "learn_seconds": learn_seconds, "track_seconds": track_seconds,
               "check_seconds": check_seconds, "agrees": check["agrees"],
               "disagreeing_dims": check["disagreeing_dims"], "pf_ess": check["pf_ess"],
               "chain_too_short": check["chain_too_short"], "max_rhat": check["info"].get("max_rhat"),
               "walkers_mixed": check["walkers_mixed"],
               "max_ks": max(check["ks"]), "max_abs_smd": max(abs(v) for v in check["smd"]),
               "ess_track": result.ess.tolist()}
    (out / "figures.json").write_text(_json.dumps(figures, indent=1))   # strict: no NaN
    print(json.dumps({k: v for k, v in figures.items() if k != "ess_track"}, indent=1))
    return figures


if __name__ == "__main__":
    # check-posterior's own status: 0 agrees, 1 disagrees or a degenerate cloud, 4 untrusted
    sys.exit(main()["exit_status"])
