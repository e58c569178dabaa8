"""Text for the parsers: the file (:func:`eigenwalk._files.read_text`), its lines and its
numbers."""

from __future__ import annotations

from pathlib import Path

from .._files import read_text
from .._warnings import warn

__all__ = ["read_lines", "warn_if_unended", "parse_number", "is_number",
           "needs_parse_number"]


def read_lines(path: Path, warn_unended: bool = True) -> list[str]:
    """The lines of a motion or skeleton file (AMC, BVH, CSV, ASF), split at newlines
    only.

    :meth:`str.splitlines` also breaks at form feeds and Unicode separators, which would
    split a line in two and shift the line numbers of the messages.

    A last line with text and no line end is read, with a ``UserWarning`` naming the file
    and the line: the CMU files, cgspeed's BVH and :func:`~eigenwalk.io.write_csv` all
    end with a newline, so such a file may have been cut short, and a number cut inside
    (``-11.395`` cut to ``-11.``) reads as another value. It is no error, since a file
    written by hand may lack the final newline.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    warn_unended : bool
        Whether to warn about a last line without a line end; False for a format in which
        a file cut short is an error anyway (an ASF skeleton ends with its hierarchy,
        which must name every bone).

    Returns
    -------
    list of str
        Its lines; the last is empty when the file ends with a newline.

    Raises
    ------
    ParseError
        As :func:`eigenwalk._files.read_text`.
    """
    lines = read_text(path).split("\n")
    if warn_unended:
        warn_if_unended(path, lines)
    return lines


def warn_if_unended(path: Path, lines: list[str]) -> None:
    """The warning of :func:`read_lines` about a last line without a line end, for a
    reader that decides after reading whether its file should have one (a CSV file
    with eigenwalk's header line, which :func:`~eigenwalk.io.write_csv` ends with a
    newline, where one written by hand often has none); attributed to the line that
    called into eigenwalk (a reader called directly or through
    :func:`~eigenwalk.io.read_cmu_walks`)."""
    if lines[-1].strip():
        warn(f"{path}:{len(lines)}: the last line has no line end: the file may "
             f"have been cut short, and its last value may be incomplete")


def parse_number(token: str) -> float:
    """``float(token)``, except that digit separators and digits of other scripts are
    refused.

    Python (and numpy, which converts text as Python does) reads ``"18_5852"`` as 185852,
    and ``"\u0661\u0662"`` (Arabic-Indic digits) or ``"\uff11"`` (a fullwidth one) as 12
    and 1. No motion-capture program writes either, so in a motion file an underscore
    inside a number or a character outside ASCII is damage, not a number.

    Raises
    ------
    ValueError
        When ``token`` is not a number, holds an underscore or a non-ASCII character.
    """
    if "_" in token:
        raise ValueError(f"{token!r} holds an underscore")
    if not token.isascii():
        raise ValueError(f"{token!r} holds a character outside ASCII")
    return float(token)


def is_number(token: str) -> bool:
    """Whether :func:`parse_number` reads ``token``."""
    try:
        parse_number(token)
    except ValueError:
        return False
    return True


def needs_parse_number(tokens: list[str]) -> bool:
    """Whether any of ``tokens`` holds what numpy's conversion reads and
    :func:`parse_number` refuses, an underscore or a non-ASCII character (one pass in C
    over all of them), so that a reader's fast conversion with numpy is skipped for
    :func:`parse_number`."""
    joined = "".join(tokens)
    return "_" in joined or not joined.isascii()
