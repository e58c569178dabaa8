"""Sphinx configuration of the eigenwalk documentation.

Build with ``python -m sphinx -W -b html docs docs/_build/html`` (warnings are errors).
The CLI reference is generated from ``eigenwalk.cli.build_parser()`` and the tutorials
from ``tutorials/*.py`` at build time (see ``_ext/eigenwalk_docs.py``); neither is
executed here: the test suite runs the tutorials.
"""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
# Document the working tree even where eigenwalk is installed non-editable.
sys.path.insert(0, str(DOCS.parent))

import eigenwalk  # noqa: E402

project = "eigenwalk"
author = "the eigenwalk authors"
copyright = "the eigenwalk authors"
release = eigenwalk.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "eigenwalk_docs",
]

exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
templates_path: list[str] = []
html_static_path = ["_static"]
html_theme = "alabaster"
html_theme_options = {"description": "learning and tracking cyclic human motion"}

# Members are documented in the order of the source and of ``__all__``.
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # numpydoc sections already give types, shapes and units
# Every automodule says which members it documents (the eigenwalk-api directive lists
# them from __all__), so there are no default options.
# numpydoc: no autosummary tables of class members (autodoc lists them already).
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# No network at build time: no intersphinx; a failing cross-reference is a warning (-W).
nitpicky = False

# Keep "--option" as typed (no en dashes) in the CLI reference and the docstrings.
smartquotes_action = "qe"
