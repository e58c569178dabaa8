"""Text for the parsers: the file (:func:`eigenwalk._files.read_text`) and its numbers."""

from __future__ import annotations

from .._files import read_text

__all__ = ["read_text", "parse_number", "is_number", "has_digit_separator"]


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
