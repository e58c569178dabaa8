"""Text for the parsers: the file (:func:`eigenwalk._files.read_text`) and its numbers."""

from __future__ import annotations

from .._files import read_text

__all__ = ["read_text", "parse_number", "is_number", "needs_parse_number"]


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
