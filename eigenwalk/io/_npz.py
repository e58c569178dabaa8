"""Reading ``.npz`` archives and ``.npy`` arrays safely: no pickle, a fixed set of arrays,
one error type."""

from __future__ import annotations

import os
import zipfile
import zlib
from collections.abc import Collection
from pathlib import Path

import numpy as np

from ..errors import ParseError

__all__ = ["read_npz_arrays", "read_npy", "archive_kind", "ARCHIVES"]

#: The archives eigenwalk writes, by name: the arrays each holds (exactly that set) and
#: what the messages call it, so that one given where another is expected is named (a
#: prior read as motion said only "missing array(s) ['angles']").
ARCHIVES = {
    "prior": (("mean", "components", "singular_values", "coef_std", "scores", "names",
               "header"), "an eigenwalk prior"),
    "motion": (("angles", "names", "header"), "an eigenwalk motion sequence"),
    "video": (("frames",), "a video (an .npz of frames)"),
}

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
        not an archive, holds other arrays or one array twice (two members of one
        name), or holds an object array (pickle is never loaded). A ``header`` array,
        when among ``keys``, must be one string.

    Returns
    -------
    dict of str to ndarray
        Every array of ``keys``, read into memory.
    """
    archive = _load(path, ".npz", error)
    with archive:
        members = archive.zip.namelist()
        repeated = sorted({name for name in members if members.count(name) > 1})
        if repeated:
            # zipfile (and so numpy) reads the last of a repeated name and drops the
            # others without a word: which one is the array is not known
            raise error(f"the archive holds member(s) {repeated} more than once: only the "
                        "last would be read, and which one is meant is not known", path)
        present = set(archive.files)
        missing = sorted(set(keys) - present)
        extra = sorted(present - set(keys))
        found, wanted = _archive_of(present), _archive_of(keys)
        if found is not None and wanted is not None and found != wanted:
            raise error(f"the file is {ARCHIVES[found][1]}, not {ARCHIVES[wanted][1]}", path)
        if missing:
            raise error(f"missing array(s) {missing}; it holds {sorted(present)}", path)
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


def _archive_of(names: Collection[str]) -> str | None:
    """The name in :data:`ARCHIVES` of the archive holding exactly the arrays ``names``."""
    return next((kind for kind, (arrays, _) in ARCHIVES.items()
                 if set(arrays) == set(names)), None)


def archive_kind(path: str | os.PathLike) -> str | None:
    """Which of :data:`ARCHIVES` the file ``path`` is, by the arrays it holds (its index
    only is read); None for any other file, a missing one or one that is no archive."""
    try:
        with zipfile.ZipFile(path) as archive:
            return _archive_of([name.removesuffix(".npy") for name in archive.namelist()])
    except (OSError, zipfile.BadZipFile):
        return None


def read_npy(path: Path, mmap_mode: str | None = None,
             error: type[ParseError] = ParseError) -> np.ndarray:
    """The array of a ``.npy`` file, never unpickled.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    mmap_mode : {None, "r"}
        ``"r"`` maps the file instead of reading it (a video's frames).
    error : ParseError subclass
        The exception raised.

    Returns
    -------
    ndarray

    Raises
    ------
    ParseError
        (``error``) naming the file when it is absent, a folder or unreadable, empty, no
        ``.npy`` file, truncated or damaged, claims a shape too large for memory or holds
        Python objects; numpy raises an ``EOFError`` for an empty file and reads one of
        another kind as a pickle, which it then refuses.
    """
    return _load(path, ".npy", error, mmap_mode=mmap_mode)


#: Per suffix: what the file holds (for the messages), the start its first bytes must
#: have, and what it is called.
_KINDS = {".npz": ("an", ".npz archive", b"PK", "ZIP"),
          ".npy": ("a", ".npy array", b"\x93NUMPY", "NUMPY")}


def _load(path: Path, suffix: str, error: type[ParseError], **options):
    """``np.load`` of an ``.npy`` or ``.npz`` file (``suffix``) without pickle, every
    failure an ``error`` naming the file.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    suffix : {".npz", ".npy"}
        What it must be (:data:`_KINDS`).
    error : ParseError subclass
        The exception raised.
    **options
        Passed to ``np.load`` (``mmap_mode``).
    """
    article, label, start, signature = _KINDS[suffix]
    kind, what = f"{article} {label}", f"the {suffix} file"
    # worded as eigenwalk._files.read_text words them for the text formats
    if path.is_dir():
        raise error(f"cannot read {what}: it is a folder, not a file", path)
    if not path.is_file():
        raise error(f"cannot read {what}: no such file", path)
    try:
        with open(path, "rb") as stream:
            magic = stream.read(6)
    except OSError as exc:
        raise error(f"cannot read {what}: {exc.strerror}", path) from None
    # numpy raises a bare EOFError for an empty file and reads one that is neither .npy
    # nor .npz as a pickle, which it then refuses with advice to load it unsafely
    if not magic:
        raise error(f"empty file, not {kind}", path)
    if suffix == ".npz" and magic.startswith(_KINDS[".npy"][2]):
        # refused before np.load, which would read the whole array to no use
        raise error("holds a single .npy array, not an .npz archive", path)
    if not magic.startswith(start):
        raise error(f"not {kind} (no {signature} signature at its start)", path)
    try:
        return np.load(path, allow_pickle=False, **options)
    except (ValueError, *_DAMAGED) as exc:
        raise error(f"not a readable {label} without pickled objects, possibly truncated "
                    f"or damaged ({exc})", path) from None
    except MemoryError:
        # numpy allocates the shape a header claims before reading the data
        raise error("claims a shape too large to hold in memory; its header is damaged",
                    path) from None
