"""Reading a text file for the parsers: one place for the missing-file and encoding errors."""

from __future__ import annotations

from pathlib import Path

from ..errors import ParseError

__all__ = ["read_text", "parse_number", "is_number", "has_digit_separator"]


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


def parse_number(token: str) -> float:
    """``float(token)``, except that digit separators are refused.

    Python (and numpy, which converts text as Python does) reads ``"18_5852"`` as 185852;
    in a motion file an underscore inside a number is damage, not a separator.

    Raises
    ------
    ValueError
        When ``token`` is not a number or holds an underscore.
    """
    if "_" in token:
        raise ValueError(f"{token!r} holds an underscore")
    return float(token)


def is_number(token: str) -> bool:
    """Whether :func:`parse_number` reads ``token``."""
    try:
        parse_number(token)
    except ValueError:
        return False
    return True


def has_digit_separator(tokens: list[str]) -> bool:
    """Whether any of ``tokens`` holds an underscore (one pass in C over all of them), so
    that a reader's fast conversion with numpy can be skipped for :func:`parse_number`."""
    return "_" in "".join(tokens)
