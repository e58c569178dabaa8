"""Reading ``.npz`` archives and ``.npy`` arrays safely: no pickle, a fixed set of arrays,
one error type."""

from __future__ import annotations

import zipfile
import zlib
from collections.abc import Collection
from pathlib import Path

import numpy as np

from ..errors import ParseError

__all__ = ["read_npz_arrays", "read_npy"]

# What a damaged archive raises from zipfile, zlib or numpy's header parser: a corrupted
# zip header can also claim a zip version or compression method that zipfile does not
# implement (NotImplementedError) or encryption (RuntimeError: password required).
_DAMAGED = (OSError, EOFError, zipfile.BadZipFile, zlib.error, NotImplementedError,
            RuntimeError)


def read_npz_arrays(path: Path, keys: Collection[str],
                    error: type[ParseError] = ParseError) -> dict[str, np.ndarray]:
    """All arrays of an ``.npz`` file, which must hold exactly ``keys``.

    Parameters
    ----------
    path : pathlib.Path
        The archive.
    keys : collection of str
        The array names the format has; a missing or an extra one is an error.
    error : ParseError subclass
        The exception raised (with the file named) when the file is absent, truncated,
        not an archive, holds other arrays, or holds an object array (pickle is never
        loaded). A ``header`` array, when among ``keys``, must be one string.

    Returns
    -------
    dict of str to ndarray
        Every array of ``keys``, read into memory.
    """
    if path.is_dir():
        raise error("is a folder, not an .npz file", path)
    if not path.is_file():
        raise error("no such file", path)
    # numpy reads a file that is neither .npy nor .npz as a pickle, which it then refuses
    # with advice to load it unsafely: such a file gets its own message instead.
    with open(path, "rb") as stream:
        magic = stream.read(6)
    if not (magic.startswith(b"PK") or magic == b"\x93NUMPY"):
        raise error("not an .npz archive (no ZIP signature at its start)", path)
    try:
        archive = np.load(path, allow_pickle=False)
    except (ValueError, *_DAMAGED) as exc:
        raise error(f"not a readable .npz file, possibly truncated or damaged ({exc})",
                    path) from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise error("holds a single .npy array, not an .npz archive", path)
    with archive:
        present = set(archive.files)
        missing = sorted(set(keys) - present)
        extra = sorted(present - set(keys))
        if missing:
            raise error(f"missing array(s) {missing}", path)
        if extra:
            raise error(f"unexpected array(s) {extra}", path)
        arrays = {}
        for key in keys:
            try:
                arrays[key] = archive[key]
            except ValueError as exc:
                if "allow_pickle" in str(exc) or "Object arrays" in str(exc):
                    raise error(f"array {key!r} holds Python objects (pickled data is never "
                                "loaded)", path) from None
                raise error(f"array {key!r} cannot be read, possibly truncated or damaged "
                            f"({exc})", path) from None
            except (KeyError, *_DAMAGED) as exc:
                raise error(f"array {key!r} cannot be read, possibly truncated or damaged "
                            f"({exc})", path) from None
            except MemoryError:
                # numpy allocates the shape a member's header claims before reading it
                raise error(f"array {key!r} claims a shape too large to hold in memory; "
                            "its header is damaged", path) from None
            if not isinstance(arrays[key], np.ndarray):
                # numpy hands back the raw bytes of a member that is not an .npy file
                raise error(f"member {key!r} is not an .npy array", path)
    if "header" in arrays and (arrays["header"].shape != ()
                               or arrays["header"].dtype.kind != "U"):
        raise error("array 'header' must be one JSON string", path)
    return arrays


def read_npy(path: Path, mmap_mode: str | None = None) -> np.ndarray:
    """The array of a ``.npy`` file, never unpickled.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    mmap_mode : {None, "r"}
        ``"r"`` maps the file instead of reading it (a video's frames).

    Returns
    -------
    ndarray

    Raises
    ------
    ParseError
        Naming the file when it is empty, is no ``.npy`` file, is truncated or damaged
        or holds Python objects; numpy raises an ``EOFError`` for an empty file and
        reads one of another kind as a pickle, which it then refuses.
    """
    try:
        with open(path, "rb") as stream:
            magic = stream.read(6)
    except OSError as error:
        raise ParseError(f"cannot read the .npy file: {error.strerror}", path) from None
    if not magic:
        raise ParseError("empty file, not a .npy array", path)
    if magic != b"\x93NUMPY":
        raise ParseError("not a .npy array (no NUMPY signature at its start)", path)
    try:
        return np.load(path, mmap_mode=mmap_mode, allow_pickle=False)
    except (ValueError, *_DAMAGED) as error:
        raise ParseError(f"not a readable .npy array without pickled objects, possibly "
                         f"truncated or damaged ({error})", path) from None
