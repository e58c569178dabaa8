"""Data sets: a synthetic walking generator that needs no files, and the CMU folder finder.

:func:`synthetic_walks` draws walking sequences in the CMU column convention (the 19
:data:`~eigenwalk.io.CMU_BODY_ANGLES` in radians plus the root's position in metres and
rotation in radians) so that the whole pipeline runs, and can be tested against known
ground truth, when no motion capture is at hand. :func:`find_cmu` locates the real data.

The mean gait is a sum of four harmonics per angle. Its coefficients were measured once
from the CMU *training* subjects (02, 05, 06, 07, 08, 10, 16, 38, 39; a least-squares
harmonic fit per trial, phases referred to the left hip's flexion, left and mirrored
right sides averaged) and are embedded below, rounded; the evaluation subjects were not
used.
"""

from __future__ import annotations

import inspect
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._numbers import frame_rate, real, whole
from ._random import as_generator
from .errors import InputError
from .io.cmu import CMU_BODY_ANGLES, CMU_ROOT_COLUMNS
from .motion import MotionSequence

__all__ = ["synthetic_walks", "synthetic_walk_truth", "WalkTruth", "find_cmu",
           "GAIT_TEMPLATE", "CMU_TRAINING_SUBJECTS", "CMU_EVALUATION_SUBJECTS",
           "SYNTHETIC_PERIOD_SECONDS", "SYNTHETIC_LENGTH_SECONDS",
           "SYNTHETIC_OCCLUSION_SECONDS"]

#: CMU walking subjects a prior may be fitted and tuned on. {07, 38} and {08, 39} may be
#: the same people, so they stay on the same side (../shared/data/mocap/README.md).
CMU_TRAINING_SUBJECTS = ("02", "05", "06", "07", "08", "10", "16", "38", "39")
#: Held-out CMU walking subjects: for measuring only, never for fitting or tuning.
CMU_EVALUATION_SUBJECTS = ("32", "35", "43", "49", "55")
#: Default ranges of :func:`synthetic_walks`, in seconds, so that walks at any frame rate
#: are the same cycles sampled at that rate: the subjects' gait periods (100 to 140
#: frames at 120 fps), the trials' lengths (300 to 500 frames) and the occlusion runs
#: (10 to 60 frames).
SYNTHETIC_PERIOD_SECONDS = (100 / 120, 140 / 120)
SYNTHETIC_LENGTH_SECONDS = (300 / 120, 500 / 120)
SYNTHETIC_OCCLUSION_SECONDS = (10 / 120, 60 / 120)

#: Left-side (and neck) gait template: angle -> (mean, ((amplitude, phase), ...)) for
#: harmonics k = 1..4, radians, the curve being
#: ``mean + sum_k amplitude_k * cos(2 pi (k phi + phase_k))`` at gait phase ``phi`` in
#: cycles (phi = 0 near the left hip's greatest flexion). The right side is the left one
#: half a cycle later, with the sign of ``ry`` and ``rz`` mirrored.
GAIT_TEMPLATE: dict[str, tuple[float, tuple[tuple[float, float], ...]]] = {
    "upperneck.rx": (0.283, ((0.005, -0.033), (0.012, +0.412), (0.002, +0.352), (0.006, -0.285))),
    "upperneck.ry": (-0.038, ((0.011, -0.092), (0.001, +0.208), (0.009, -0.343), (0.001, -0.201))),
    "upperneck.rz": (0.074, ((0.024, +0.272), (0.002, -0.345), (0.009, +0.153), (0.001, +0.310))),
    "lhumerus.rx": (-0.678, ((0.378, -0.016), (0.056, +0.290), (0.007, -0.024), (0.022, -0.032))),
    "lhumerus.ry": (0.108, ((0.282, +0.446), (0.064, -0.342), (0.040, -0.129), (0.009, +0.414))),
    "lhumerus.rz": (1.289, ((0.289, -0.067), (0.135, +0.379), (0.035, -0.433), (0.025, -0.046))),
    "lradius.rx": (0.535, ((0.294, -0.053), (0.053, -0.052), (0.019, -0.423), (0.007, +0.426))),
    "lfemur.rx": (-0.347, ((0.458, +0.001), (0.091, -0.088), (0.043, -0.199), (0.011, -0.010))),
    "lfemur.ry": (0.013, ((0.025, -0.308), (0.022, +0.392), (0.017, +0.182), (0.004, +0.459))),
    "lfemur.rz": (-0.386, ((0.116, -0.367), (0.022, -0.115), (0.036, -0.492), (0.009, +0.148))),
    "ltibia.rx": (0.618, ((0.277, -0.294), (0.326, -0.469), (0.101, +0.280), (0.042, -0.442))),
}

# Root template (same form): pelvis pitch (rx) twice per cycle, roll (rz) once per cycle,
# the vertical bob of the pelvis (ty, metres, around the subject's height) twice.
_ROOT_TEMPLATE = {
    "root.rx": (0.08, ((0.0, 0.0), (0.04, 0.10))),
    "root.rz": (0.0, ((0.10, 0.25), (0.0, 0.0))),
    "root.ty": (0.0, ((0.0, 0.0), (0.025, 0.40))),
}

_MIRROR_SIGN = {"rx": 1.0, "ry": -1.0, "rz": -1.0}


def _template_curves() -> tuple[np.ndarray, np.ndarray]:
    """Means (19,) and complex harmonic coefficients (4, 19) in CMU_BODY_ANGLES order."""
    means = np.empty(len(CMU_BODY_ANGLES))
    harmonics = np.zeros((4, len(CMU_BODY_ANGLES)), dtype=complex)
    k = np.arange(1, 5)
    for j, name in enumerate(CMU_BODY_ANGLES):
        bone, dof = name.split(".")
        sign, shift = 1.0, 0.0
        if bone.startswith("r"):
            name = f"l{bone[1:]}.{dof}"
            sign, shift = _MIRROR_SIGN[dof], 0.5
        mean, terms = GAIT_TEMPLATE[name]
        amplitude, phase = np.array(terms).T
        means[j] = sign * mean
        harmonics[:, j] = sign * amplitude * np.exp(2j * np.pi * (phase + k * shift))
    return means, harmonics


def _curve(phase: np.ndarray, mean: np.ndarray, harmonics: np.ndarray) -> np.ndarray:
    """``mean + Re sum_k h_k exp(2 pi i k phase)``: (T,) phases, (m,), (K, m) -> (T, m)."""
    k = np.arange(1, harmonics.shape[0] + 1)
    waves = np.exp(2j * np.pi * phase[:, None] * k[None, :])
    return mean + (waves @ harmonics).real


@dataclass(frozen=True)
class WalkTruth:
    """The ground truth behind one synthetic sequence.

    Attributes
    ----------
    subject, trial : str
        As on the sequence.
    period : float
        Gait period in frames (not rounded).
    phase0 : float
        Gait phase at frame 0, in cycles in [0, 1); phase at frame t is
        ``phase0 + t / period``.
    stride_length : float
        Horizontal root travel per cycle, metres.
    heading : float
        Walking direction (root.ry), radians; travel is along (sin, 0, cos) in (x, y, z).
    clean : ndarray, shape (T, m)
        The sequence before noise and occlusions, same columns.
    """

    subject: str
    trial: str
    period: float
    phase0: float
    stride_length: float
    heading: float
    clean: np.ndarray


def _check_range(value, name: str, low: float, high: float | None = None,
                 integer: bool = False, default_at: float | None = None
                 ) -> tuple[float, float]:
    """``value`` (a number or a (low, high) pair) as a pair of floats; ``default_at`` is
    the frame rate when ``value`` is the default converted from seconds, which an error
    then names, since the caller gave no such value."""
    try:
        pair = (value, value) if np.isscalar(value) else tuple(value)
    except TypeError:           # None, or another object that is no number or pair
        pair = ()
    numbers = [real(v) for v in pair]
    if len(pair) != 2 or not all(math.isfinite(v) for v in numbers) or numbers[0] > numbers[1]:
        raise InputError(f"{name} must be a number or a (low, high) pair, got {value!r}")
    if numbers[0] < low or (high is not None and numbers[1] > high):
        allowed = f">= {low}" if high is None else f"in [{low}, {high}]"
        given = (f"the default {name} is {value!r} frames at fps {default_at:g}; give "
                 f"{name} in frames or a higher fps" if default_at is not None
                 else f"got {value!r}")
        raise InputError(f"{name} must be {allowed}, {given}")
    if integer and any(whole(v) is None for v in pair):
        raise InputError(f"{name} must be whole numbers, got {value!r}")
    return float(pair[0]), float(pair[1])


def _generate(n_subjects: int, n_trials: int, rng, n_frames, period, stride_length,
              amplitude_std: float, offset_std: float, noise_std: float,
              missing_fraction: float, occlusion_run, include_root: bool,
              fps: float) -> tuple[list[MotionSequence], list[WalkTruth]]:
    for name, value in (("n_subjects", n_subjects), ("n_trials", n_trials)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise InputError(f"{name} must be a positive integer, got {value!r}")
    rate = frame_rate(fps)
    defaulted = {name: rate if value is None else None for name, value in (
        ("n_frames", n_frames), ("period", period), ("occlusion_run", occlusion_run))}
    if n_frames is None:
        n_frames = tuple(round(seconds * rate) for seconds in SYNTHETIC_LENGTH_SECONDS)
    if period is None:
        period = tuple(seconds * rate for seconds in SYNTHETIC_PERIOD_SECONDS)
    if occlusion_run is None:
        occlusion_run = tuple(max(1, round(seconds * rate))
                              for seconds in SYNTHETIC_OCCLUSION_SECONDS)
    frames_lo, frames_hi = _check_range(n_frames, "n_frames", 2, integer=True,
                                        default_at=defaulted["n_frames"])
    period_lo, period_hi = _check_range(period, "period", 2.0, default_at=defaulted["period"])
    stride_lo, stride_hi = _check_range(stride_length, "stride_length", 0.0)
    run_lo, run_hi = _check_range(occlusion_run, "occlusion_run", 1, integer=True,
                                  default_at=defaulted["occlusion_run"])
    for name, value, high in (("amplitude_std", amplitude_std, None),
                              ("offset_std", offset_std, None),
                              ("noise_std", noise_std, None),
                              ("missing_fraction", missing_fraction, 0.5)):
        number = real(value)
        if not (np.isfinite(number) and number >= 0 and (high is None or number <= high)):
            allowed = ">= 0" if high is None else f"in [0, {high}]"
            raise InputError(f"{name} must be a number {allowed}, got {value!r}")

    rng = as_generator(rng)
    # Three independent streams: changing noise_std or missing_fraction leaves the clean
    # curves of the same seed unchanged, so a noisy set has a clean twin as ground truth.
    structure, noise_rng, occlusion_rng = (np.random.default_rng(s)
                                           for s in rng.integers(0, 2**63, size=3))
    means, harmonics = _template_curves()
    bones = sorted({n.split(".")[0] for n in CMU_BODY_ANGLES})
    groups = [np.array([j for j, n in enumerate(CMU_BODY_ANGLES) if n.startswith(b + ".")])
              for b in bones]
    root_names = CMU_ROOT_COLUMNS if include_root else ()
    names = root_names + CMU_BODY_ANGLES
    n_root = len(root_names)

    sequences, truths = [], []
    for s in range(n_subjects):
        subject = f"s{s + 1:02d}"
        subject_period = structure.uniform(period_lo, period_hi)
        subject_stride = structure.uniform(stride_lo, stride_hi)
        scale = np.exp(amplitude_std * structure.standard_normal(len(CMU_BODY_ANGLES)))
        offset = offset_std * structure.standard_normal(len(CMU_BODY_ANGLES))
        height = structure.uniform(0.88, 1.02)
        for r in range(n_trials):
            trial = f"{r + 1:02d}"
            length = int(structure.integers(int(frames_lo), int(frames_hi) + 1))
            trial_period = subject_period * (1.0 + 0.02 * structure.standard_normal())
            trial_period = float(np.clip(trial_period, period_lo * 0.9, period_hi * 1.1))
            phase0 = float(structure.uniform())
            heading = float(structure.uniform(-np.pi, np.pi))
            phase = phase0 + np.arange(length) / trial_period
            body = _curve(phase, means + offset, harmonics * scale)
            columns = [body]
            if include_root:
                root = np.empty((length, 6))
                travel = subject_stride * (phase - phase0)
                start = structure.uniform(-2.0, 2.0, size=2)
                root[:, 0] = start[0] + travel * np.sin(heading)
                root[:, 2] = start[1] + travel * np.cos(heading)
                for j, key in ((1, "root.ty"), (3, "root.rx"), (5, "root.rz")):
                    mean, terms = _ROOT_TEMPLATE[key]
                    amp, ph = np.array(terms).T
                    coef = amp * np.exp(2j * np.pi * ph)
                    root[:, j] = _curve(phase, np.array([mean]), coef[:, None])[:, 0]
                root[:, 1] += height
                root[:, 4] = heading
                columns.insert(0, root)
            clean = np.hstack(columns)
            noisy = clean.copy()
            if noise_std > 0:
                noise = noise_rng.standard_normal(clean.shape) * noise_std
                if include_root:
                    # Positions are measured to millimetres: a fifth of the angular noise.
                    noise[:, :3] *= 0.2
                noisy += noise
            if missing_fraction > 0:
                _occlude(noisy[:, n_root:], groups, missing_fraction, int(run_lo),
                         int(run_hi), occlusion_rng)
            sequences.append(MotionSequence(noisy, names, fps=fps, subject=subject,
                                            trial=trial, label="walk"))
            clean.setflags(write=False)
            truths.append(WalkTruth(subject, trial, trial_period, phase0 % 1.0,
                                    subject_stride, heading, clean))
    return sequences, truths


def _occlude(block: np.ndarray, groups: list[np.ndarray], fraction: float, run_lo: int,
             run_hi: int, rng: np.random.Generator) -> None:
    """Write NaN runs over whole bones (all dof at once, as when a marker is hidden)."""
    n_frames, m = block.shape
    target = fraction * n_frames * m
    missing = np.zeros(block.shape, dtype=bool)
    while missing.sum() < target:
        group = groups[rng.integers(len(groups))]
        run = int(rng.integers(run_lo, run_hi + 1))
        start = int(rng.integers(0, max(n_frames - run, 0) + 1))
        missing[start:start + run, group] = True
    block[missing] = np.nan


def synthetic_walks(n_subjects: int = 5, n_trials: int = 4,
                    rng: np.random.Generator | int | None = None, *,
                    n_frames: int | tuple[int, int] | None = None,
                    period: float | tuple[float, float] | None = None,
                    stride_length: float | tuple[float, float] = (1.2, 1.5),
                    amplitude_std: float = 0.1, offset_std: float = 0.05,
                    noise_std: float = 0.01, missing_fraction: float = 0.05,
                    occlusion_run: int | tuple[int, int] | None = None,
                    include_root: bool = True, fps: float = 120.0) -> list[MotionSequence]:
    """Generate walking sequences that look like CMU walks, with known ground truth.

    Each subject has its own period, stride length, per-angle amplitude scale and
    per-angle posture offset; each trial its own length, start phase, heading, start
    position and a period within about 2 % of the subject's. Angles follow
    :data:`GAIT_TEMPLATE` (hips, knees, shoulders, elbows and neck, left and right half a
    cycle apart); the root walks in a straight line at ``stride_length`` per cycle with
    a vertical bob and pelvis roll and pitch.

    Parameters
    ----------
    n_subjects, n_trials : int
        Number of subjects and trials per subject (sequences: ``n_subjects * n_trials``).
    rng : numpy.random.Generator, int or None
        Random source.
    n_frames : int or (int, int), optional
        Trial length in frames, or the inclusive range to draw it from; default
        :data:`SYNTHETIC_LENGTH_SECONDS` (2.5 s to 4.2 s) at ``fps``: 300-500 frames at
        120 fps.
    period : float or (float, float), optional
        Range of the subjects' gait periods, frames; default :data:`SYNTHETIC_PERIOD_SECONDS`
        (0.83 s to 1.17 s) at ``fps``: 100-140 frames at 120 fps, 25-35 at 30.
    stride_length : float or (float, float)
        Range of horizontal root travel per gait cycle, metres.
    amplitude_std : float
        Standard deviation of the log of each subject's per-angle amplitude factor.
    offset_std : float
        Standard deviation of each subject's per-angle constant offset, radians.
    noise_std : float
        Sensor noise standard deviation, radians (root positions get a fifth, metres).
    missing_fraction : float
        Fraction of body-angle entries written as missing (NaN), in [0, 0.5]; reached
        (to within one run) by runs of ``occlusion_run`` frames over all dof of a bone.
        The root is never occluded.
    occlusion_run : int or (int, int), optional
        Length range of the occlusion runs, frames; default
        :data:`SYNTHETIC_OCCLUSION_SECONDS` (0.08 s to 0.5 s) at ``fps``: 10-60 frames at
        120 fps.
    include_root : bool
        Prefix the columns with :data:`~eigenwalk.io.CMU_ROOT_COLUMNS`.
    fps : float
        Frame rate of the walks, stored on them and used to turn the default ranges in
        seconds (:data:`SYNTHETIC_PERIOD_SECONDS`, :data:`SYNTHETIC_LENGTH_SECONDS`,
        :data:`SYNTHETIC_OCCLUSION_SECONDS`) into frames.

    Returns
    -------
    list of MotionSequence
        Columns ``CMU_ROOT_COLUMNS + CMU_BODY_ANGLES`` (or just the body angles),
        subjects ``"s01"``..., trials ``"01"``..., label ``"walk"``. The noise and the
        occlusions use their own random streams: the same seed with ``noise_std=0`` and
        ``missing_fraction=0`` gives the clean curves (also in
        :func:`synthetic_walk_truth`).

    Examples
    --------
    >>> walks = synthetic_walks(2, 3, rng=0)
    >>> len(walks), walks[0].names[6], walks[0].fps
    (6, 'upperneck.rx', 120.0)
    """
    return _generate(n_subjects, n_trials, rng, n_frames, period, stride_length,
                     amplitude_std, offset_std, noise_std, missing_fraction, occlusion_run,
                     include_root, fps)[0]


def synthetic_walk_truth(n_subjects: int = 5, n_trials: int = 4,
                         rng: np.random.Generator | int | None = None,
                         **options) -> list[WalkTruth]:
    """The ground truth of :func:`synthetic_walks` called with the same arguments.

    Parameters
    ----------
    n_subjects, n_trials, rng, **options
        Exactly as given to :func:`synthetic_walks` (an int seed, or a Generator in the
        same state).

    Returns
    -------
    list of WalkTruth
        One per sequence, in the same order: period (frames), start phase, stride length,
        heading and the clean (noise- and occlusion-free) values.
    """
    defaults = {name: p.default for name, p in
                inspect.signature(synthetic_walks).parameters.items()
                if p.kind is inspect.Parameter.KEYWORD_ONLY}
    unknown = sorted(set(options) - set(defaults))
    if unknown:
        raise TypeError(f"unknown option(s) {unknown}; allowed: {sorted(defaults)}")
    settings = {**defaults, **options}
    return _generate(n_subjects, n_trials, rng, settings["n_frames"], settings["period"],
                     settings["stride_length"], settings["amplitude_std"],
                     settings["offset_std"], settings["noise_std"],
                     settings["missing_fraction"], settings["occlusion_run"],
                     settings["include_root"], settings["fps"])[1]


def find_cmu() -> Path | None:
    """The CMU ASF/AMC folder when one is configured or present, else None.

    Looks, in order, at the environment variable ``EIGENWALK_CMU``, then
    ``../shared/data/mocap/cmu`` relative to the current directory, then the same path
    relative to the checkout this package was installed from (editable installs).

    Returns
    -------
    pathlib.Path or None
        The resolved folder.

    Raises
    ------
    InputError
        When ``EIGENWALK_CMU`` is set but is not a folder (a typo should not silently
        fall back to another data set).
    """
    configured = os.environ.get("EIGENWALK_CMU")
    if configured:
        path = Path(configured).expanduser()
        if not path.is_dir():
            raise InputError(f"EIGENWALK_CMU={configured!r} is not a folder")
        return path.resolve()
    checkout = Path(__file__).resolve().parents[1]
    for base in (Path.cwd().resolve(), checkout):
        candidate = base.parent / "shared" / "data" / "mocap" / "cmu"
        if candidate.is_dir():
            return candidate.resolve()
    return None
