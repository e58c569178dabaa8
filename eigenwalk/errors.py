"""Exceptions raised by eigenwalk.

Every error eigenwalk raises on bad input derives from :class:`EigenwalkError`, so a
caller can catch the library's own failures apart from programming errors. The input
errors also derive from :class:`ValueError` so that code written against plain
``ValueError`` keeps working.
"""

from __future__ import annotations

from os import PathLike

__all__ = ["EigenwalkError", "InputError", "ParseError", "PriorFormatError"]


class EigenwalkError(Exception):
    """Base class of every error raised by eigenwalk."""


class InputError(EigenwalkError, ValueError):
    """An argument or a data value is outside what the function accepts."""


class ParseError(InputError):
    """A file could not be read; the message names the file and, when known, the line.

    Parameters
    ----------
    message : str
        What is wrong.
    path : str or path-like, optional
        The file being read.
    line : int, optional
        1-based line number where the problem was found.
    """

    def __init__(self, message: str, path: str | PathLike | None = None,
                 line: int | None = None) -> None:
        self.path = None if path is None else str(path)
        self.line = line
        where = ""
        if self.path is not None:
            where = self.path if line is None else f"{self.path}:{line}"
            where += ": "
        super().__init__(where + message)


class PriorFormatError(ParseError):
    """A saved prior file is truncated, edited, of an unknown version or not finite."""
