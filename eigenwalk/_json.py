"""JSON for the readers and writers: one failure mode when parsing, strict values (no NaN)
when writing."""

from __future__ import annotations

import difflib
import json
import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ._files import read_text
from ._names import meant
from ._numbers import all_numbers
from .errors import ParseError

__all__ = ["loads", "read", "nulls", "dumps", "check_version", "check_fields",
           "number_array"]


def _no_constant(name: str) -> Any:
    # Python's json.dump writes NaN for float('nan') unless told allow_nan=False
    raise ValueError(f"{name} is not JSON" + (" (write null for an unknown value, where the "
                                              "format takes one)" if name == "NaN" else ""))


class _Unplaced(json.JSONDecodeError):
    """A refused value whose place in the text the parser does not tell: no line."""

    def __init__(self, msg: str, doc: str) -> None:
        super().__init__(msg, doc, 0)
        self.lineno = None
        self.args = (msg,)


class _Huge(float):
    """A number beyond the range of a float, read as inf but told apart from the
    ``Infinity`` token so that the error can say where it is."""

    def __new__(cls, text: str) -> "_Huge":
        value = super().__new__(cls, text)
        value.text = text
        return value


def _unique(pairs: list[tuple[str, Any]]) -> dict:
    """A JSON object's dict, refusing a key that appears twice: Python's parser keeps the
    last value without a word, and a reader would then read another file than the one
    someone edited."""
    out = dict(pairs)
    if len(out) < len(pairs):
        keys = [key for key, _ in pairs]
        repeated = next(key for index, key in enumerate(keys) if key in keys[:index])
        raise ValueError(f"key {repeated!r} appears twice in one object")
    return out


def _find_huge(value: Any, where: str) -> tuple[str, _Huge] | None:
    """The place (``a.b[2]``) and value of the first :class:`_Huge` in ``value``."""
    if isinstance(value, _Huge):
        return where, value
    items = (value.items() if isinstance(value, dict)
             else enumerate(value) if isinstance(value, list) else ())
    for key, item in items:
        found = _find_huge(item, f"{where}[{key}]" if isinstance(key, int)
                           else f"{where}.{key}" if where else key)
        if found:
            return found
    return None


def loads(text: str, constants: bool = False, overflow: bool = False) -> Any:
    """``json.loads``, raising only ``json.JSONDecodeError`` for text it cannot parse.

    A value nested thousands of levels deep makes the standard parser raise
    ``RecursionError``; it becomes a ``JSONDecodeError`` without a line, so that a reader's
    handler for malformed JSON also covers it. A key that appears twice in an object is
    refused (the standard parser keeps the last value).

    Parameters
    ----------
    text : str
        The JSON text.
    constants : bool
        Whether the non-standard ``NaN``, ``Infinity`` and ``-Infinity`` tokens that
        Python's parser accepts are read (as floats); refused by default, since no
        eigenwalk writer writes them (a reader of older files that did opts in).
    overflow : bool
        Whether a number beyond the range of a float is read as Python's parser reads it
        (``1e400`` as an infinity, ``1`` and 400 zeros as an int); refused otherwise,
        naming where it is (``a.b[2]``), by default.

    Raises
    ------
    json.JSONDecodeError
        Its ``lineno`` is None for a repeated key, a number beyond range and too deep a
        nesting, which the parser does not place.
    """
    huge = False

    def parse_float(number: str) -> float:
        """A float, or a _Huge beyond float range (found by _find_huge afterwards)."""
        nonlocal huge
        value = float(number)
        if math.isinf(value):
            huge = True
            return _Huge(number)
        return value

    def parse_int(number: str) -> int | float:
        # float() of an integer's text is inf beyond float range, and is taken first:
        # int() of thousands of digits raises an error of its own
        if math.isinf(float(number)):
            return parse_float(number)
        return int(number)

    options = dict(object_pairs_hook=_unique)
    if not constants:
        options["parse_constant"] = _no_constant
    if not overflow:
        options.update(parse_float=parse_float, parse_int=parse_int)
    try:
        value = json.loads(text, **options)
        found = _find_huge(value, "") if huge else None
    except RecursionError:
        # the parser does not say where: no line (position 0 would read "line 1")
        raise _Unplaced("values nested too deeply", text) from None
    except ValueError as exc:
        if isinstance(exc, json.JSONDecodeError):
            raise
        raise _Unplaced(str(exc), text) from None
    if found:
        where, number = found
        # an integer of thousands of digits would fill the message
        shown = (number.text if len(number.text) <= 24
                 else f"{number.text[:12]}... ({len(number.text)} characters)")
        raise _Unplaced(f"the number {shown}"
                        + (f" at {where}" if where else "")
                        + " is beyond the range of a float", text)
    return value


def nulls(value: Any) -> Any:
    """A value for strict JSON: NaN and infinities, which it has no words for, become None
    (null), also inside lists, tuples, dicts and numpy arrays; numpy scalars become Python
    numbers."""
    if isinstance(value, (np.ndarray, np.generic)):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [nulls(v) for v in value]
    if isinstance(value, dict):
        return {k: nulls(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any, **kwargs: Any) -> str:
    """Strict JSON text of ``value`` (as :func:`nulls` makes it), which any JSON parser
    reads: no ``NaN``, ``Infinity`` or ``-Infinity`` tokens.

    Parameters
    ----------
    value
        JSON-ready data; numpy scalars and arrays are taken.
    **kwargs
        Passed to ``json.dumps`` (``indent``).

    Raises
    ------
    TypeError
        For a value JSON cannot hold (as ``json.dumps``).
    """
    return json.dumps(nulls(value), allow_nan=False, **kwargs)


def number_array(value: Any, what: str, path: Path | str | None, *,
                 nulls: bool = False) -> np.ndarray:
    """A JSON number or nested lists of numbers, as read from a file, as a float64 array.

    Text and booleans, which numpy would parse or take as 1, are refused, as is null
    unless ``nulls`` (then it is NaN, an unknown value). The caller checks the shape.

    Parameters
    ----------
    value
        The parsed JSON value.
    what : str
        Names the value in errors, e.g. ``"field 'K'"``.
    path
        The file, for the error.
    nulls : bool
        Whether null stands for an unknown value.

    Raises
    ------
    ParseError
        Naming ``what``: for values that are not numbers, a number too large for a float
        and rows of unequal lengths.
    """
    if not all_numbers(value, nulls=nulls):
        raise ParseError(f"{what} must be numbers" + (" (or null for an unknown value)"
                                                      if nulls else ""), path)
    try:
        return np.array(value, dtype=np.float64)
    except OverflowError:       # an integer beyond float range
        raise ParseError(f"{what} holds a number too large for a float", path) from None
    except ValueError:          # ragged lists
        raise ParseError(f"{what} has rows of unequal lengths", path) from None


def check_version(header: dict, supported: int, path: Path | str | None,
                  error: type[ParseError] = ParseError, line: int | None = None,
                  optional: bool = False) -> None:
    """Refuse a file whose ``format_version`` is not the integer ``supported``.

    ``true`` and ``1.0`` equal 1 in Python, but no writer wrote them: a file that holds
    them was made or edited by something else.

    Parameters
    ----------
    header : dict
        The file's JSON object (or its header).
    supported : int
        The version this eigenwalk reads.
    path, line
        Where the header is, for the error.
    error : type
        ParseError or a subclass of it, raised.
    optional : bool
        Whether a missing field means ``supported``.

    Raises
    ------
    ParseError
        (``error``) naming the file and the field.
    """
    version = header.get("format_version", supported if optional else None)
    if isinstance(version, bool) or not isinstance(version, int) or version != supported:
        raise error(f"unsupported format_version {version!r}: this eigenwalk reads the "
                    f"integer {supported}", path, line)


def check_fields(data: dict, known: Iterable[str] | None, what: str, path: Path | str | None,
                 holds: str | None = None, error: type[ParseError] = ParseError,
                 required: Iterable[str] = (), near_misses_only: bool = False,
                 line: int | None = None) -> None:
    """Refuse keys of ``data`` outside ``known``, and a missing ``required`` one: a
    misspelt field read as nothing would change the reading without a word.

    Unknown fields are told first: a misspelt one is also a missing one, and its near
    miss says which.

    Parameters
    ----------
    data : dict
        A JSON object of a file.
    known : iterable of str or None
        The fields its format has; None takes any field (an object other fields may
        share, such as a pose among a truth file's series).
    what : str
        Names the object in the error, e.g. ``"track file"``.
    path
        The file, for the error.
    holds : str, optional
        What the error says the object holds (default: its fields).
    error : type
        ParseError or a subclass of it, raised.
    required : iterable of str
        The fields it must have.
    near_misses_only : bool
        Refuse only the unknown fields that are a near miss of a known one (a typo: a
        letter more, less or other, two neighbours swapped, another case:
        :func:`eigenwalk._names.meant`), and read past the others: for a format that other
        programs write too, with fields of their own.
    line : int, optional
        The line of the file that holds the object, for the error (a CSV's metadata line).

    Raises
    ------
    ParseError
        (``error``) naming the unknown keys, and the field each one is a near miss of, or
        the missing ones.
    """
    if known is not None:
        known = list(known)
        unknown = [key for key in data if key not in known]
        if near_misses_only:
            unknown = [key for key in unknown if meant(key, known)]
        if unknown:
            lower = {key.lower(): key for key in known}
            near = {key: difflib.get_close_matches(key.lower(), lower, n=1)
                    for key in unknown}
            hints = [repr(lower[match[0]]) + ("" if len(unknown) == 1 else f" for {key!r}")
                     for key, match in near.items() if match]
            raise error(f"{what} has unknown field(s) {', '.join(map(repr, unknown))}: "
                        + (holds or f"it holds {', '.join(known)}")
                        + (f"; did you mean {', '.join(hints)}?" if hints else ""), path,
                        line)
    missing = [key for key in required if key not in data]
    if missing:
        raise error(f"{what} is missing field(s) {', '.join(map(repr, missing))}", path,
                    line)


def read(path: Path, what: str = "file", constants: bool = False,
         overflow: bool = False) -> Any:
    """The JSON value of a UTF-8 text file, with every failure a ParseError naming it.

    Parameters
    ----------
    path, what
        As :func:`eigenwalk._files.read_text`.
    constants, overflow
        As :func:`loads`.

    Raises
    ------
    ParseError
        As :func:`eigenwalk._files.read_text`, or when the text is not valid JSON (with
        the line).
    """
    text = read_text(path, what)
    try:
        return loads(text, constants, overflow)
    except json.JSONDecodeError as error:
        raise ParseError(f"not valid JSON: {error.msg}", path, error.lineno) from None
