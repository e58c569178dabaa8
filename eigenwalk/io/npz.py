"""A MotionSequence as an ``.npz`` archive: ``angles``, ``names`` and a JSON ``header``.

The arrays are plain (float64 ``angles`` (T, m), unicode ``names`` (m,)); the header is
one string holding ``format``, ``format_version``, ``fps``, ``subject``, ``trial``,
``label`` and ``units``. Loading never unpickles (``allow_pickle=False``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .. import _json
from .._files import savez_atomically
from ..errors import InputError, ParseError
from ..motion import MotionSequence
from ._npz import ARCHIVES, read_npz_arrays
from .table import MOTION_UNITS, check_writable, check_units

__all__ = ["save_npz", "load_npz", "NPZ_FORMAT_VERSION"]

#: Version of the archive layout written by :func:`save_npz`.
NPZ_FORMAT_VERSION = 1
_FORMAT = "eigenwalk.MotionSequence"
_KEYS = ARCHIVES["motion"][0]
#: The entries of the JSON header, as :func:`save_npz` writes them.
_HEADER_FIELDS = ("format", "format_version", "fps", "subject", "trial", "label", "units")


def save_npz(path: str | os.PathLike, seq: MotionSequence) -> Path:
    """Write ``seq`` to ``path`` (the name is used as given).

    Parameters
    ----------
    path : str or path-like
        Target ``.npz`` file; overwritten if present.
    seq : MotionSequence
        The sequence, of one frame or more (radians; metres for ``.tx``/``.ty``/``.tz``
        columns; NaN = missing).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    path = check_writable(path, seq, "save_npz")
    header = {"format": _FORMAT, "format_version": NPZ_FORMAT_VERSION, "fps": seq.fps,
              "subject": seq.subject, "trial": seq.trial, "label": seq.label,
              "units": MOTION_UNITS}
    arrays = dict(angles=seq.angles, names=np.array(seq.names, dtype=str),
                  header=np.array(_json.dumps(header)))
    savez_atomically(path, arrays)
    return path


def load_npz(path: str | os.PathLike) -> MotionSequence:
    """Read a sequence written by :func:`save_npz`.

    Parameters
    ----------
    path : str or path-like
        An ``.npz`` file written by :func:`save_npz`.

    Returns
    -------
    MotionSequence
        With ``source`` set to ``path``.

    Raises
    ------
    ParseError
        Naming the file: missing, truncated or not an archive, other arrays than
        ``angles``/``names``/``header`` or one of them twice, an object (pickle) array, a
        bad header, an unknown version, a header whose units are not radians, mismatched
        shapes or dtypes, no frames, or infinite values.
    """
    path = Path(path)
    arrays = read_npz_arrays(path, _KEYS)
    try:
        header = _json.loads(str(arrays["header"][()]))
    except json.JSONDecodeError as exc:
        raise ParseError(f"the header is not valid JSON ({exc.msg})", path) from None
    if not isinstance(header, dict) or header.get("format") != _FORMAT:
        raise ParseError(f"not an {_FORMAT} archive (header format "
                         f"{header.get('format') if isinstance(header, dict) else header!r})",
                         path)
    _json.check_version(header, NPZ_FORMAT_VERSION, path)
    _json.check_fields(header, _HEADER_FIELDS, "the header", path)
    check_units(header.get("units"), path)
    angles, names = arrays["angles"], arrays["names"]
    if angles.dtype.kind != "f" or angles.ndim != 2:
        raise ParseError(f"'angles' must be a 2-d float array, got {angles.dtype} "
                         f"{angles.shape}", path)
    if len(angles) == 0:
        raise ParseError(f"'angles' holds no frames (shape {angles.shape})", path)
    if names.dtype.kind != "U" or names.shape != (angles.shape[1],):
        raise ParseError(f"'names' must be {angles.shape[1]} strings, got {names.dtype} "
                         f"{names.shape}", path)
    try:
        return MotionSequence(angles, [str(n) for n in names], fps=header.get("fps"),
                              subject=header.get("subject"), trial=header.get("trial"),
                              label=header.get("label"), source=str(path))
    except (InputError, TypeError) as exc:
        raise ParseError(str(exc), path) from None
