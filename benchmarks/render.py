"""Speed of the body's forward kinematics and of the walking-video renderer.

Prints

- the time of ``Body.limb_transforms`` (and ``Body.markers``) for ``--states`` random
  states at once (default 10^4; the goal of issue 4 is < 5 ms), wall-clock and CPU time
  (summed over threads), on :func:`eigenwalk._threads.n_threads` threads
  (``EIGENWALK_NUM_THREADS``; 2 on the 2-core development machine, where the best of 30
  took 3.8-4.5 ms wall for the transforms and 3.2-4.3 ms for the markers in eleven
  processes) and on one (4.6-5.9 ms and 4.2-4.5 ms there; the same code moves by 20% with
  the host's state);
  ``--fk-only`` skips the rendering;
- the frames per second of ``render_walk`` at ``--size`` (default 640x480; goal >= 30)
  for a CMU walk (subject 07, a training subject) over a background photograph when the
  shared data is there, else for a walk of the default body over a procedural
  background, with the default options (noise 2, blur 0.6, shading 0.4, 4x4 supersampled
  edges), and the person's height in pixels (the work per frame grows with it).

Timings are the best of ``--fk-repeats`` forward kinematics calls (default 30: a call
takes milliseconds, and the best of a few varied by 0.5 ms between processes here) and of
``max(1, --repeats // 3)`` renders (2 by default). They are noisy on a shared machine: on one
thread the CPU time (``time.process_time``, one BLAS thread) is less affected by other
processes than the wall-clock time; rerun when a figure matters.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/render.py
    python benchmarks/render.py --states 100000 --frames 120 --size 320x240
    python benchmarks/render.py --fk-only
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from eigenwalk._threads import n_threads
from eigenwalk.body import BODY_ANGLES, Body
from eigenwalk.cli.render import parse_size
from eigenwalk.datasets import find_cmu
from eigenwalk.motion import MotionSequence
from eigenwalk.render import (ROOT_ROTATION, ROOT_TRANSLATION, camera_for_walk, render_walk)

#: The shared data: where ``EIGENWALK_CMU`` (see :func:`eigenwalk.datasets.find_cmu`)
#: points when set, else ``shared/`` beside the checkout.
CMU = find_cmu() or Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap" / "cmu"
SHARED = CMU.parents[1]


def best(function, repeats: int) -> tuple[float, float]:
    """Best wall-clock and best CPU seconds of ``repeats`` calls."""
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        function()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu)


def synthetic_walk(n: int) -> MotionSequence:
    """A gait-like motion of the default body walking along +x (no data needed)."""
    t = np.arange(n) / 120.0
    phase = 2 * np.pi * t / 1.05
    angles = np.zeros((n, 19))
    for side, sign in (("l", 1.0), ("r", -1.0)):
        angles[:, BODY_ANGLES.index(f"{side}femur.rx")] = -0.35 * sign * np.sin(phase)
        angles[:, BODY_ANGLES.index(f"{side}tibia.rx")] = 0.5 + 0.4 * np.sin(phase + sign)
        angles[:, BODY_ANGLES.index(f"{side}humerus.rx")] = 0.3 * sign * np.sin(phase)
        angles[:, BODY_ANGLES.index(f"{side}radius.rx")] = 0.4
    root = np.column_stack([1.3 * t, np.full(n, 0.93), np.zeros(n), np.zeros(n),
                            np.full(n, np.pi / 2), np.zeros(n)])
    return MotionSequence(np.hstack([angles, root]),
                          BODY_ANGLES + ROOT_TRANSLATION + ROOT_ROTATION, fps=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--states", type=int, default=10_000, help="batch size of the FK")
    parser.add_argument("--frames", type=int, default=60, help="frames rendered")
    parser.add_argument("--size", default="640x480", help="WIDTHxHEIGHT in pixels")
    parser.add_argument("--repeats", type=int, default=7,
                        help="renders (a third of it) timed; the best is reported")
    parser.add_argument("--fk-repeats", type=int, default=30,
                        help="forward kinematics calls timed; the best is reported")
    parser.add_argument("--fk-only", action="store_true",
                        help="time the forward kinematics only (no rendering)")
    args = parser.parse_args()
    size = parse_size(args.size)

    subject = CMU / "07"
    amc, asf = subject / "07_01.amc", subject / "07.asf"
    photo = SHARED / "backgrounds" / "rocket.jpg"
    if amc.is_file() and asf.is_file():
        from eigenwalk.io import read_amc

        body, motion, what = Body.from_asf(asf), read_amc(amc), "CMU 07_01"
    else:
        body, motion, what = Body.default(), synthetic_walk(600), "synthetic walk"
    background = photo if photo.is_file() else None

    rng = np.random.default_rng(0)
    n = args.states
    angles = rng.uniform(-1, 1, (n, 19))
    translation = rng.normal(size=(n, 3))
    rotation = rng.uniform(-np.pi, np.pi, (n, 3))
    body.limb_transforms(angles, translation, rotation)          # warm up
    setting = os.environ.get("EIGENWALK_NUM_THREADS")
    for count in sorted({n_threads(), 1}, reverse=True):
        os.environ["EIGENWALK_NUM_THREADS"] = str(count)
        for name, function in (("limb_transforms", body.limb_transforms),
                               ("markers", body.markers)):
            wall, cpu = best(lambda: function(angles, translation, rotation), args.fk_repeats)
            print(f"FK {name:15s} {n} states, {count} thread(s): {1e3 * wall:7.2f} ms wall, "
                  f"{1e3 * cpu:7.2f} ms CPU (goal < 5 ms for 10^4)")
    if setting is None:
        del os.environ["EIGENWALK_NUM_THREADS"]
    else:
        os.environ["EIGENWALK_NUM_THREADS"] = setting
    if args.fk_only:
        return

    step = 2
    frames = min(args.frames, (motion.n_frames - 1) // step)
    translation = motion.select(list(ROOT_TRANSLATION)).angles[: frames * step: step]
    camera = camera_for_walk(translation, size=size)
    result = {}

    def render():
        result["r"] = render_walk(motion, body, camera, background=background, rng=0,
                                  frames=frames, step=step, quiet=True)

    wall, cpu = best(render, max(1, args.repeats // 3))
    truth = result["r"].truth
    height_px = np.ptp(truth.markers_2d[..., 1], axis=1).mean()
    print(f"render {what} over {background.name if background else 'procedural clutter'}: "
          f"{frames} frames {size[0]}x{size[1]}: {frames / wall:6.1f} frames/s wall, "
          f"{frames / cpu:6.1f} frames/s CPU (goal >= 30); person about {height_px:.0f} px "
          f"tall (markers), mean visibility {truth.visibility.mean():.2f}")


if __name__ == "__main__":
    main()
