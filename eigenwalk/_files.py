"""Reading a text file for the parsers: one place for the missing-file and encoding errors."""

from __future__ import annotations

import codecs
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
        given for a JSON file; naming the line of the first byte that is not).
    """
    if path.is_dir():
        raise ParseError(f"cannot read {what}: it is a folder, not a file", path)
    if not path.is_file():
        raise ParseError(f"cannot read {what}: no such file", path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ParseError(f"cannot read {what}: {error.strerror}", path) from None
    data = data.removeprefix(codecs.BOM_UTF8)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        # decoded whole, so that the error's offset is one into the file (a text
        # stream's decoder reports it within its chunk)
        raise ParseError(f"not a text {what} ({error.reason}, byte 0x{data[error.start]:02x})",
                         path, _newlines(data[:error.start]).count(b"\n") + 1) from None
    return _newlines(text)


def _newlines(text):
    """``text`` (str or bytes) with CRLF and lone CR line ends made LF, as Python's
    universal newlines read them."""
    crlf, cr, lf = ("\r\n", "\r", "\n") if isinstance(text, str) else (b"\r\n", b"\r", b"\n")
    return text.replace(crlf, lf).replace(cr, lf)
