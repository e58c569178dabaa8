"""What a model's methods accept: the optional keywords (``t``, ``x_prev``) that the filter
and the posterior check pass only to the methods that declare them."""

from __future__ import annotations

import inspect
from typing import Any

__all__ = ["declares", "requires"]


def _parameter(method: Any, name: str) -> inspect.Parameter | None:
    try:
        return inspect.signature(method).parameters.get(name)
    except (TypeError, ValueError):  # builtins and C callables without a signature
        return None


def declares(method: Any, name: str) -> bool:
    """Whether ``method`` has an explicit parameter ``name`` that can be passed by keyword."""
    parameter = _parameter(method, name)
    return parameter is not None and parameter.kind in (
        inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)


def requires(method: Any, name: str) -> bool:
    """Whether ``method`` declares ``name`` (see :func:`declares`) without a default."""
    return declares(method, name) \
        and _parameter(method, name).default is inspect.Parameter.empty
