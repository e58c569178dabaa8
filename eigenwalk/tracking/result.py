"""TrackResult: what a tracker returns per frame, and its JSON file format."""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

import numpy as np

from .. import _json
from .._files import write_text_atomically
from ..errors import InputError, ParseError

__all__ = ["TrackResult", "ParticleSet", "FORMAT_VERSION"]

#: Version of the track.json layout written by :meth:`TrackResult.save`.
FORMAT_VERSION = 1


@dataclass(frozen=True, eq=False)
class ParticleSet:
    """A (possibly thinned) weighted particle cloud at one frame, after its update.

    Attributes
    ----------
    frame : int
        Frame index t.
    particles : ndarray, shape (n, d)
        States phi_t.
    log_weights : ndarray, shape (n,)
        Normalised log-weights (log-sum-exp 0) of the kept particles.
    x_prev : ndarray, shape (n, d)
        Each kept particle's state at t-1 (its ancestor before the transition), which the
        likelihood at t depends on. Frame 0, the initialisation, has no t-1: there it is
        the particles themselves.
    """

    frame: int
    particles: np.ndarray
    log_weights: np.ndarray
    x_prev: np.ndarray

    @property
    def weights(self) -> np.ndarray:
        """Normalised weights, shape (n,)."""
        return np.exp(self.log_weights)


_SERIES = {"states": 2, "angles": 2, "translation": 2, "rotation": 2, "markers": 3,
           "ess": 1, "log_likelihood": 1, "seconds": 1}
#: Every field of a track file and of one of its particle sets, as :meth:`to_dict`
#: writes them.
_FIELDS = ("format_version", "kind", "model", "n_particles", "state_names", "metadata",
           *_SERIES, "particle_sets")
_SET_FIELDS = ("frame", "particles", "log_weights", "x_prev")
#: Trailing shapes of the series that do not depend on the state's dimension.
_TRAILING = {"angles": (19,), "translation": (3,), "rotation": (3,), "markers": (15, 3)}


#: Fields whose JSON null is -inf, the log of a zero weight or likelihood; elsewhere null
#: is NaN.
_LOG_FIELDS = ("log_likelihood", "log_weights")


def _unencodable(key: str, values: np.ndarray) -> str | None:
    """Which non-finite value of field ``key`` a null would not bring back, and why, or
    None."""
    values = np.asarray(values, dtype=np.float64)
    kept = np.isneginf(values) if key in _LOG_FIELDS else np.isnan(values)
    lost = ~np.isfinite(values) & ~kept
    if not lost.any():
        return None
    return (f"field {key!r} holds {values[lost][0]}, which a track file cannot hold (JSON "
            f"has no such number; null there is {'-inf' if key in _LOG_FIELDS else 'NaN'})")


def _check_encodable(key: str, values: np.ndarray, path: Path) -> None:
    """Refuse the non-finite values that a null in field ``key`` would not bring back."""
    problem = _unencodable(key, values)
    if problem:
        raise InputError(f"{path}: {problem}")


def _log_values(values):
    """A log field's list as read from JSON, its nulls -inf (old files wrote -Infinity)."""
    if isinstance(values, list):
        return [-np.inf if v is None else v for v in values]
    return values


@dataclass(frozen=True, eq=False)
class TrackResult:
    """Per-frame output of a tracker.

    Attributes
    ----------
    states : ndarray, shape (T, d)
        Posterior mean state per frame (the phase as a circular mean).
    angles : ndarray, shape (T, 19)
        Joint angles of the mean state, radians, ``CMU_BODY_ANGLES`` order.
    translation, rotation : ndarray, shape (T, 3)
        Root translation (metres) and rotation (radians) of the mean state.
    markers : ndarray, shape (T, 15, 3)
        The 15 virtual markers of the mean state, metres.
    ess : ndarray, shape (T,)
        Effective sample size after each update (N at frame 0).
    log_likelihood : ndarray, shape (T,)
        The filter's log evidence increment per frame (0 at frame 0).
    seconds : ndarray, shape (T,)
        Wall time of each frame's step.
    state_names : tuple of str
        Column names of ``states``.
    model : str
        ``"cyclic"`` or ``"random_walk"``.
    n_particles : int
    particle_sets : dict of int to ParticleSet
        Thinned clouds at the frames asked for.
    metadata : dict
        Settings (JSON-ready).
    """

    states: np.ndarray
    angles: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    markers: np.ndarray
    ess: np.ndarray
    log_likelihood: np.ndarray
    seconds: np.ndarray
    state_names: tuple[str, ...]
    model: str
    n_particles: int
    particle_sets: dict[int, ParticleSet] = field(default_factory=dict)
    metadata: dict = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return int(self.states.shape[0])

    @property
    def frames_per_second(self) -> float:
        """Frames tracked per second of wall time (frame 0, the initialisation, left out)."""
        total = float(np.sum(self.seconds[1:]))
        return (self.n_frames - 1) / total if total > 0 else float("nan")

    def to_dict(self) -> dict:
        """JSON-ready dict of everything (arrays as nested lists)."""
        out = {"format_version": FORMAT_VERSION, "kind": "eigenwalk.TrackResult",
               "model": self.model, "n_particles": self.n_particles,
               "state_names": list(self.state_names), "metadata": self.metadata}
        for key in _SERIES:
            out[key] = np.asarray(getattr(self, key)).tolist()
        out["particle_sets"] = [
            {"frame": s.frame, "particles": s.particles.tolist(),
             "log_weights": s.log_weights.tolist(), "x_prev": s.x_prev.tolist()}
            for _, s in sorted(self.particle_sets.items())]
        return out

    def save(self, path: str | PathLike) -> None:
        """Write the result as strict JSON (see :meth:`load`).

        JSON has no NaN or infinities: they are written as null, which :meth:`load` reads
        as -inf in ``log_likelihood`` and in the particle sets' ``log_weights`` (a weight of
        0) and as NaN in the other series; non-finite numbers in ``metadata`` become null.

        Raises
        ------
        InputError
            For a value that null would not bring back: NaN or +inf in ``log_likelihood``
            or ``log_weights``, an infinity in another series; and for whatever
            :meth:`load` refuses (by the same rules): non-finite states in a particle set,
            a result of no frames, series of different lengths or trailing shapes,
            ``state_names`` not one per state column, a ``model`` other than ``"cyclic"``
            or ``"random_walk"``, a bad ``n_particles``, particle set or ``metadata``.
        """
        if self.n_frames == 0:
            raise InputError(f"{path}: a result of no frames is not a track file (load "
                             f"would refuse it)")
        for key in _SERIES:
            _check_encodable(key, getattr(self, key), path)
        for kept in self.particle_sets.values():
            _check_encodable("log_weights", kept.log_weights, path)
            # before _problem's check of the same, to name the array (particles, x_prev)
            for key in ("particles", "x_prev"):
                if not np.isfinite(getattr(kept, key)).all():
                    raise InputError(f"{path}: the particle set of frame {kept.frame} holds "
                                     f"non-finite {key}, which load would refuse")
        problem = _problem({key: np.asarray(getattr(self, key)) for key in _SERIES},
                           self.state_names, self.model, self.n_particles, self.metadata,
                           [kept for _, kept in sorted(self.particle_sets.items())])
        if problem:
            raise InputError(f"{path}: {problem}, which load would refuse")
        write_text_atomically(path, _json.dumps(self.to_dict()))

    @classmethod
    def load(cls, path: str | PathLike) -> TrackResult:
        """Read a file written by :meth:`save`.

        Raises
        ------
        ParseError
            For invalid JSON, another format version, missing or unknown fields, bad
            shapes, numbers beyond the range of a float, and values that :meth:`save`
            refuses; its ``truth_file`` is True for a ground-truth file given for the
            track (the commands add what they take). Files with the ``-Infinity`` and
            ``NaN`` tokens of earlier versions are read.
        """
        path = Path(path)
        # Earlier versions wrote -Infinity and NaN tokens (the only non-finite values a
        # null stands for, checked below), never a number beyond range.
        data = _json.read(path, "track file", constants=True)
        if not isinstance(data, dict) or data.get("kind") != "eigenwalk.TrackResult":
            from ..render import TRUTH_FORMAT

            # the likeliest slip: a ground-truth file given for the track (evaluate's
            # arguments swapped)
            truth = isinstance(data, dict) and data.get("format") == TRUTH_FORMAT
            error = ParseError("not an eigenwalk track file (kind != 'eigenwalk.TrackResult')"
                               + ("; it is a ground-truth file" if truth else ""), path)
            # each command adds what it takes (evaluate: the track first, then the truth)
            error.truth_file = truth
            raise error
        _json.check_version(data, FORMAT_VERSION, path)
        _json.check_fields(data, _FIELDS, "track file", path, required=_SERIES)
        arrays = {}
        for key in _SERIES:
            values = _log_values(data[key]) if key in _LOG_FIELDS else data[key]
            arrays[key] = _json.number_array(values, f"field {key!r}", path, nulls=True)
            problem = _unencodable(key, arrays[key])
            if problem:
                raise ParseError(problem, path)
        names = data.get("state_names")
        n_particles = data.get("n_particles")
        metadata = data.get("metadata", {})
        # the fields first: the particle sets are checked against them
        problem = _problem(arrays, names, data.get("model"), n_particles, metadata, [])
        if problem:
            raise ParseError(problem, path)
        n_frames = arrays["states"].shape[0]
        entries = data.get("particle_sets", [])
        if not isinstance(entries, list):
            raise ParseError(f"field 'particle_sets' must be a list, got "
                             f"{type(entries).__name__}", path)
        sets = []
        for entry in entries:
            # the frame names the set in the messages below
            frame = entry.get("frame") if isinstance(entry, dict) else None
            if not _is_count(frame):
                raise ParseError(_frame_problem(frame, n_frames), path)
            _json.check_fields(entry, _SET_FIELDS, f"the particle set of frame {frame}", path,
                               required=_SET_FIELDS)
            what = f"the particle set of frame {frame}: field"
            parsed = {key: _json.number_array(_log_values(entry[key]) if key in _LOG_FIELDS
                                              else entry[key], f"{what} {key!r}", path)
                      for key in ("particles", "log_weights", "x_prev")}
            sets.append(ParticleSet(frame, parsed["particles"], parsed["log_weights"],
                                    parsed["x_prev"]))
        problem = _sets_problem(sets, n_frames, len(names), n_particles)
        if problem:
            raise ParseError(problem, path)
        return cls(**arrays, state_names=tuple(names), model=data["model"],
                   n_particles=n_particles,
                   particle_sets={item.frame: item for item in sets}, metadata=metadata)


def _is_count(value) -> bool:
    """Whether ``value`` is an integer (a JSON one, or numpy's in memory), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def _frame_problem(frame, n_frames: int) -> str | None:
    """What is wrong with a particle set's frame number, or None."""
    if _is_count(frame) and 0 <= frame < n_frames:
        return None
    return f"a particle set's 'frame' must be a frame number in [0, {n_frames}), got {frame!r}"


def _problem(series: dict[str, np.ndarray], names, model, n_particles, metadata,
             sets: list[ParticleSet]) -> str | None:
    """What :meth:`TrackResult.load` refuses in a result's fields, as a message, or None.

    The one place of the rules that :meth:`TrackResult.save` applies before writing and
    ``load`` after reading (where the JSON's values have become these objects): the
    series' dimensions, one length T >= 1 and their trailing shapes, ``state_names`` (one
    string per state column), ``model``, ``n_particles``, ``metadata`` and each particle
    set (frame, shapes, finite states, normalised log-weights).
    """
    for key, ndim in _SERIES.items():
        if series[key].ndim != ndim:
            return f"field {key!r} has {series[key].ndim} dimensions, expected {ndim}"
    n_frames = {key: value.shape[0] for key, value in series.items()}
    if len(set(n_frames.values())) != 1:
        return f"fields cover different numbers of frames: {n_frames}"
    if not (isinstance(names, (list, tuple)) and all(isinstance(n, str) for n in names)):
        return f"field 'state_names' must be a list of strings, got {names!r}"
    n_frames = series["states"].shape[0]
    for key, shape in {"states": (len(names),), **_TRAILING}.items():
        if series[key].shape[1:] != shape and n_frames:
            return (f"field {key!r} has shape {series[key].shape}, expected "
                    f"(T, {', '.join(map(str, shape))})")
    if model not in ("cyclic", "random_walk"):
        return f"field 'model' must be 'cyclic' or 'random_walk', got {model!r}"
    if not _is_count(n_particles) or n_particles < 1:
        return f"field 'n_particles' must be an integer >= 1, got {n_particles!r}"
    if not isinstance(metadata, dict):
        return f"field 'metadata' must be a JSON object, got {type(metadata).__name__}"
    return _sets_problem(sets, n_frames, len(names), n_particles)


def _sets_problem(sets: list[ParticleSet], n_frames: int, dim: int,
                  n_particles: int) -> str | None:
    """What is wrong with particle sets of a result of ``n_frames`` frames, states of
    ``dim`` columns and ``n_particles`` particles, or None."""
    frames = set()
    for item in sets:
        problem = _frame_problem(item.frame, n_frames)
        if problem:
            return problem
        if item.frame in frames:
            return f"two particle sets for frame {item.frame}"
        frames.add(item.frame)
        problem = _particle_set_problem(item, dim, n_particles)
        if problem:
            return problem
    return None


def _particle_set_problem(item: ParticleSet, dim: int, n_particles: int) -> str | None:
    """What is wrong with a particle set, or None: the wrong shapes, non-finite states or
    log-weights that are NaN, +inf or not normalised."""
    n = item.log_weights.shape[0] if item.log_weights.ndim == 1 else -1
    if not 1 <= n <= n_particles or item.particles.shape != (n, dim) \
            or item.x_prev.shape != item.particles.shape:
        return (f"particle set of frame {item.frame}: particles {item.particles.shape}, "
                f"log_weights {item.log_weights.shape} and x_prev {item.x_prev.shape} must "
                f"be (n, {dim}), (n,) and (n, {dim}) with 1 <= n <= n_particles = "
                f"{n_particles}")
    if not (np.isfinite(item.particles).all() and np.isfinite(item.x_prev).all()):
        return f"particle set of frame {item.frame}: the states must be finite"
    lw = item.log_weights
    valid = bool((lw < np.inf).all() and lw.max() > -np.inf)     # no NaN, +inf, all -inf
    total = float(np.logaddexp.reduce(lw)) if valid else None
    if total is None or abs(total) > 1e-6:
        return (f"particle set of frame {item.frame}: log_weights must be normalised "
                f"(log-sum-exp 0, no NaN or +inf), got "
                + ("NaN, +inf or only -inf" if total is None else f"log-sum-exp {total}"))
    return None
