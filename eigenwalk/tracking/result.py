"""TrackResult: what a tracker returns per frame, and its JSON file format."""

from __future__ import annotations

from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

import numpy as np

from .. import _json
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
        likelihood at t depends on.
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
            or ``log_weights``, an infinity in another series; non-finite states in a
            particle set, and a result of no frames, which :meth:`load` refuses.
        """
        if self.n_frames == 0:
            raise InputError(f"{path}: a result of no frames is not a track file (load "
                             f"would refuse it)")
        for key in _SERIES:
            _check_encodable(key, getattr(self, key), path)
        for kept in self.particle_sets.values():
            _check_encodable("log_weights", kept.log_weights, path)
            for key in ("particles", "x_prev"):
                if not np.isfinite(getattr(kept, key)).all():
                    raise InputError(f"{path}: the particle set of frame {kept.frame} holds "
                                     f"non-finite {key}, which load would refuse")
        Path(path).write_text(_json.dumps(self.to_dict()))

    @classmethod
    def load(cls, path: str | PathLike) -> TrackResult:
        """Read a file written by :meth:`save`.

        Raises
        ------
        ParseError
            For invalid JSON, another format version, missing or unknown fields, bad
            shapes, numbers beyond the range of a float, and values that :meth:`save`
            refuses. Files with the ``-Infinity`` and ``NaN`` tokens of earlier versions
            are read.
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
            raise ParseError("not an eigenwalk track file (kind != 'eigenwalk.TrackResult')"
                             + ("; it is a ground-truth file (eigenwalk evaluate takes the "
                                "track first, then the truth)" if truth else ""), path)
        _json.check_version(data, FORMAT_VERSION, path)
        _json.check_fields(data, _FIELDS, "track file", path, required=_SERIES)
        arrays = {}
        for key, ndim in _SERIES.items():
            values = _log_values(data[key]) if key in _LOG_FIELDS else data[key]
            arrays[key] = _json.number_array(values, f"field {key!r}", path, nulls=True)
            problem = _unencodable(key, arrays[key])
            if problem:
                raise ParseError(problem, path)
            if arrays[key].ndim != ndim:
                raise ParseError(f"field {key!r} has {arrays[key].ndim} dimensions, expected "
                                 f"{ndim}", path)
        n_frames = {key: value.shape[0] for key, value in arrays.items()}
        if len(set(n_frames.values())) != 1:
            raise ParseError(f"fields cover different numbers of frames: {n_frames}", path)
        names = data.get("state_names")
        if not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
            raise ParseError(f"field 'state_names' must be a list of strings, got {names!r}",
                             path)
        trailing = {"states": (len(names),), **_TRAILING}
        n_frames = arrays["states"].shape[0]
        for key, shape in trailing.items():
            if arrays[key].shape[1:] != shape and n_frames:
                raise ParseError(f"field {key!r} has shape {arrays[key].shape}, expected "
                                 f"(T, {', '.join(map(str, shape))})", path)
        model = data.get("model")
        if model not in ("cyclic", "random_walk"):
            raise ParseError(f"field 'model' must be 'cyclic' or 'random_walk', got "
                             f"{model!r}", path)
        n_particles = data.get("n_particles")
        if isinstance(n_particles, bool) or not isinstance(n_particles, int) \
                or n_particles < 1:
            raise ParseError(f"field 'n_particles' must be an integer >= 1, got "
                             f"{n_particles!r}", path)
        metadata = data.get("metadata", {})
        if not isinstance(metadata, dict):
            raise ParseError(f"field 'metadata' must be a JSON object, got "
                             f"{type(metadata).__name__}", path)
        entries = data.get("particle_sets", [])
        if not isinstance(entries, list):
            raise ParseError(f"field 'particle_sets' must be a list, got "
                             f"{type(entries).__name__}", path)
        sets = {}
        for entry in entries:
            frame = entry.get("frame") if isinstance(entry, dict) else None
            if isinstance(frame, bool) or not isinstance(frame, int) \
                    or not 0 <= frame < n_frames:
                raise ParseError(f"a particle set's 'frame' must be a frame number in [0, "
                                 f"{n_frames}), got {frame!r}", path)
            if frame in sets:
                raise ParseError(f"two particle sets for frame {frame}", path)
            _json.check_fields(entry, _SET_FIELDS, f"the particle set of frame {frame}", path,
                               required=_SET_FIELDS)
            what = f"the particle set of frame {frame}: field"
            numbers = {key: _json.number_array(_log_values(entry[key]) if key in _LOG_FIELDS
                                               else entry[key], f"{what} {key!r}", path)
                       for key in ("particles", "log_weights", "x_prev")}
            item = ParticleSet(frame, numbers["particles"], numbers["log_weights"],
                               numbers["x_prev"])
            _check_particle_set(item, len(names), n_particles, path)
            sets[frame] = item
        return cls(**arrays, state_names=tuple(names), model=model, n_particles=n_particles,
                   particle_sets=sets, metadata=metadata)


def _check_particle_set(item: ParticleSet, dim: int, n_particles: int, path: Path) -> None:
    """Refuse a particle set of the wrong shapes, with non-finite states or log-weights
    that are NaN, +inf or not normalised."""
    n = item.log_weights.shape[0] if item.log_weights.ndim == 1 else -1
    if not 1 <= n <= n_particles or item.particles.shape != (n, dim) \
            or item.x_prev.shape != item.particles.shape:
        raise ParseError(f"particle set of frame {item.frame}: particles "
                         f"{item.particles.shape}, log_weights {item.log_weights.shape} and "
                         f"x_prev {item.x_prev.shape} must be (n, {dim}), (n,) and (n, {dim}) "
                         f"with 1 <= n <= n_particles = {n_particles}", path)
    if not (np.isfinite(item.particles).all() and np.isfinite(item.x_prev).all()):
        raise ParseError(f"particle set of frame {item.frame}: the states must be finite",
                         path)
    lw = item.log_weights
    valid = bool((lw < np.inf).all() and lw.max() > -np.inf)     # no NaN, +inf, all -inf
    total = float(np.logaddexp.reduce(lw)) if valid else None
    if total is None or abs(total) > 1e-6:
        raise ParseError(f"particle set of frame {item.frame}: log_weights must be "
                         f"normalised (log-sum-exp 0, no NaN or +inf), got "
                         + ("NaN, +inf or only -inf" if total is None
                            else f"log-sum-exp {total}"), path)
