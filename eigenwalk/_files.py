"""Reading a text file for the parsers: one place for the missing-file and encoding errors."""

from __future__ import annotations

from pathlib import Path

from .errors import ParseError

__all__ = ["read_text"]


def read_text(path: Path, what: str = "file") -> str:
    """The contents of a UTF-8 text file, with universal newlines (CRLF reads as LF) and
    without a leading byte-order mark (which some editors write and which would otherwise
    join the first name or keyword).

    Parameters
    ----------
    path : pathlib.Path
        The file.
    what : str
        What the file is, for the messages ("camera file", "truth file", ...).

    Returns
    -------
    str
        Its text.

    Raises
    ------
    ParseError
        Naming the file when it does not exist, cannot be read or is not UTF-8 text (a PNG
        given for a JSON file).
    """
    if path.is_dir():
        raise ParseError(f"cannot read {what}: it is a folder, not a file", path)
    if not path.is_file():
        raise ParseError(f"cannot read {what}: no such file", path)
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as error:
        raise ParseError(f"not a text {what} ({error.reason})", path) from None
    except OSError as error:
        raise ParseError(f"cannot read {what}: {error.strerror}", path) from None
