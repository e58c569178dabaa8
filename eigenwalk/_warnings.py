"""The package's warnings, attributed to the line that called into eigenwalk.

A fixed ``stacklevel`` is right for one call path only: the FPCA's warning with
``stacklevel=3`` named the caller of ``fit`` when called directly, but a line of
:mod:`eigenwalk.learn.pipeline` through :func:`~eigenwalk.learn.learn_prior`, and the
pipeline's own ``stacklevel=4`` one frame above the caller of
:func:`~eigenwalk.learn.fit_model`. Python 3.11 has no ``skip_file_prefixes``, so
:func:`warn` counts the package's frames itself.
"""

from __future__ import annotations

import sys
import warnings

__all__ = ["warn"]

#: The package whose frames a warning passes over: "eigenwalk".
_PACKAGE = __name__.rpartition(".")[0]


def _inside(frame) -> bool:
    """Whether ``frame`` runs code of a module of the package (by module name, which a
    symbolic link or a relative path on ``sys.path`` leaves as it is)."""
    name = frame.f_globals.get("__name__", "")
    return name == _PACKAGE or name.startswith(_PACKAGE + ".")


def warn(message: str, category: type[Warning] = UserWarning) -> None:
    """Issue a warning attributed to the first frame outside the package.

    Parameters
    ----------
    message : str
        The warning's text.
    category : type of Warning
        Its category (default UserWarning).

    Notes
    -----
    The filters, the registry of warnings already shown and
    :func:`warnings.showwarning` see the caller's file and line, as for
    :func:`warnings.warn` with the stack level of that frame. Under ``python -m
    eigenwalk`` and the console script that frame is ``__main__``'s (whose module name is
    not the package's); only a stack of the package's frames alone (a callback from C)
    gives the outermost one.
    """
    frame = sys._getframe(1)
    # stacklevel 2 is the caller of this function; one more for each of the package's
    # frames passed over
    level = 2
    while _inside(frame) and frame.f_back is not None:
        frame = frame.f_back
        level += 1
    warnings.warn(message, category, stacklevel=level)
