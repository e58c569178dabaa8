"""Reading a text file for the parsers: one place for the missing-file and encoding errors."""

from __future__ import annotations

from pathlib import Path

from ..errors import ParseError

__all__ = ["read_text"]


def read_text(path: Path) -> str:
    """The contents of a UTF-8 text file, with universal newlines (CRLF reads as LF) and
    without a leading byte-order mark (which some editors write and which would otherwise
    join the first name or keyword).

    Parameters
    ----------
    path : pathlib.Path
        The file.

    Returns
    -------
    str
        Its text.

    Raises
    ------
    ParseError
        Naming the file when it does not exist or is not UTF-8 text.
    """
    if not path.is_file():
        raise ParseError("no such file", path)
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ParseError(f"not a text file ({exc.reason})", path) from None
