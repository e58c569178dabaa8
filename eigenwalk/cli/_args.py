"""Argument types shared by the subcommands: bad values fail at parsing, before any work."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError

__all__ = ["seed", "positive_int", "nonnegative_int", "require_folders"]


def seed(text: str) -> int:
    """A random seed: an integer >= 0 (numpy's generators refuse negative seeds)."""
    return _integer(text, 0, "a seed")


def _integer(text: str, low: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"{what} must be an integer >= {low}, got {value}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1 (a count of frames, a step)."""
    return _integer(text, 1, "the value")


def nonnegative_int(text: str) -> int:
    """An integer >= 0 (a first frame)."""
    return _integer(text, 0, "the value")


def require_folders(**outputs: str | None) -> None:
    """Refuse output files (option name without dashes -> path or None) whose folder does
    not exist, before the command's work: a long run would otherwise be lost at the end.
    """
    for option, target in outputs.items():
        if target is not None and not Path(target).resolve().parent.is_dir():
            raise InputError(f"--{option}: the folder of {target!r} does not exist")
