"""JSON text parsed with one failure mode for every reader."""

from __future__ import annotations

import json
from typing import Any

__all__ = ["loads"]


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def loads(text: str, constants: bool = True) -> Any:
    """``json.loads``, raising only ``json.JSONDecodeError`` for text it cannot parse.

    A value nested thousands of levels deep makes the standard parser raise
    ``RecursionError``; it becomes a ``JSONDecodeError`` at position 0, so that a reader's
    handler for malformed JSON also covers it. With ``constants=False`` the non-standard
    ``NaN``, ``Infinity`` and ``-Infinity`` that Python's parser accepts are refused too.
    """
    try:
        return json.loads(text) if constants else json.loads(text, parse_constant=_no_constant)
    except RecursionError:
        raise json.JSONDecodeError("values nested too deeply", text, 0) from None
    except ValueError as exc:
        if isinstance(exc, json.JSONDecodeError):
            raise
        raise json.JSONDecodeError(str(exc), text, 0) from None
