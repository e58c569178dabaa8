"""The documentation keeps up with the code.

Thresholds (stated here, enforced below):

* 100% of the public functions and classes (every name in the ``__all__`` of every public
  eigenwalk module, defined in eigenwalk) have a docstring;
* at least 95% of those that take named parameters have a numpydoc ``Parameters``
  section (for a class, ``Parameters`` or ``Attributes`` of the class or its
  ``__init__``) that names every one of them;
* at least 95% of the public methods and properties of those classes have a docstring;
* every public object is documented in the API reference (``docs/api/*.rst``);
* the Sphinx build passes with warnings as errors (when sphinx is installed).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import eigenwalk

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"

DOCSTRING_THRESHOLD = 1.0
PARAMETERS_THRESHOLD = 0.95
METHOD_DOCSTRING_THRESHOLD = 0.95


def _public_modules() -> list:
    modules = [eigenwalk]
    for info in pkgutil.walk_packages(eigenwalk.__path__, prefix="eigenwalk."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        modules.append(importlib.import_module(info.name))
    return modules


def _public_objects() -> dict[str, object]:
    """Qualified name -> function or class, each object once (at its first listing)."""
    found: dict[str, object] = {}
    seen: set[int] = set()
    for module in _public_modules():
        for name in getattr(module, "__all__", ()):
            try:
                obj = getattr(module, name)
            except (ModuleNotFoundError, AttributeError):
                # A lazily imported name whose module is not written yet: nothing to
                # document (``import eigenwalk`` itself checks what exists).
                continue
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not getattr(obj, "__module__", "").startswith("eigenwalk"):
                continue
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            found[f"{module.__name__}.{name}"] = obj
    return found


def _named_parameters(obj) -> list[str]:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p.name for p in signature.parameters.values()
            if p.name not in ("self", "cls")
            and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def _documented_names(obj) -> set[str]:
    from numpydoc.docscrape import NumpyDocString

    sections = ["Parameters", "Other Parameters"]
    texts = [inspect.getdoc(obj) or ""]
    if inspect.isclass(obj):
        sections.append("Attributes")
        # The parameters are those of the __init__ the class has, maybe inherited.
        owner = next((c for c in obj.__mro__ if "__init__" in vars(c)), object)
        if owner is not obj and owner.__module__.startswith("eigenwalk"):
            texts.append(inspect.getdoc(owner) or "")
        init = vars(owner).get("__init__")
        if init is not None and init.__doc__:
            texts.append(inspect.getdoc(init))
    names: set[str] = set()
    for text in texts:
        try:
            parsed = NumpyDocString(text)
        except Exception:  # a malformed docstring documents nothing
            continue
        for section in sections:
            for entry in parsed[section]:
                names.update(n.strip().lstrip("*") for n in entry.name.split(","))
    return names


def _fraction(good: int, total: int) -> float:
    return 1.0 if total == 0 else good / total


def test_every_public_function_and_class_has_a_docstring():
    objects = _public_objects()
    assert len(objects) >= 5, "found almost no public objects: is __all__ set?"
    missing = sorted(name for name, obj in objects.items() if not inspect.getdoc(obj)
                     or obj.__doc__ is None)
    fraction = _fraction(len(objects) - len(missing), len(objects))
    assert fraction >= DOCSTRING_THRESHOLD, (
        f"{fraction:.1%} of {len(objects)} public functions and classes have a docstring "
        f"(threshold {DOCSTRING_THRESHOLD:.0%}); missing: {missing}")


def test_public_callables_document_their_parameters():
    pytest.importorskip("numpydoc")
    incomplete = {}
    total = 0
    for name, obj in _public_objects().items():
        parameters = _named_parameters(obj)
        if not parameters:
            continue
        total += 1
        undocumented = [p for p in parameters if p not in _documented_names(obj)]
        if undocumented:
            incomplete[name] = undocumented
    fraction = _fraction(total - len(incomplete), total)
    assert fraction >= PARAMETERS_THRESHOLD, (
        f"{fraction:.1%} of {total} public callables with parameters document them all "
        f"(threshold {PARAMETERS_THRESHOLD:.0%}); undocumented: {incomplete}")


def test_public_methods_have_docstrings():
    missing = []
    total = 0
    for name, obj in _public_objects().items():
        if not inspect.isclass(obj):
            continue
        for attribute, value in vars(obj).items():
            if attribute.startswith("_"):
                continue
            if isinstance(value, (staticmethod, classmethod)):
                value = value.__func__
            if not (inspect.isfunction(value) or isinstance(value, property)):
                continue
            total += 1
            if not (value.__doc__ or "").strip():
                missing.append(f"{name}.{attribute}")
    fraction = _fraction(total - len(missing), total)
    assert fraction >= METHOD_DOCSTRING_THRESHOLD, (
        f"{fraction:.1%} of {total} public methods have a docstring "
        f"(threshold {METHOD_DOCSTRING_THRESHOLD:.0%}); missing: {missing}")


def _extension():
    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        import eigenwalk_docs
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    return eigenwalk_docs


def _documented() -> list[tuple[str, list[str]]]:
    """(module, names) documented by the ``automodule`` and ``eigenwalk-api`` directives."""
    extension = _extension()
    out = []
    for page in sorted((DOCS / "api").glob("*.rst")):
        text = page.read_text(encoding="utf-8")
        for match in re.finditer(r"^\.\. eigenwalk-api:: (\S+)", text, flags=re.MULTILINE):
            out += extension.api_members(match.group(1))
        for match in re.finditer(r"^\.\. automodule:: (\S+)\n((?:   .*\n|\n)*)", text,
                                 flags=re.MULTILINE):
            module, options = match.group(1), match.group(2)
            if ":no-members:" in options:
                continue
            listed = re.search(r":members: (.*)", options)
            names = ([n.strip() for n in listed.group(1).split(",")] if listed else
                     list(getattr(importlib.import_module(module), "__all__", ())))
            out.append((module, names))
    return out


def test_api_reference_covers_every_public_object():
    covered: set[int] = set()
    for module_name, names in _documented():
        module = importlib.import_module(module_name)
        for name in names:
            try:
                covered.add(id(getattr(module, name)))
            except (ModuleNotFoundError, AttributeError):
                continue
    # Subcommand modules are documented on the CLI page, from the parser itself.
    missing = sorted(name for name, obj in _public_objects().items()
                     if id(obj) not in covered
                     and not re.match(r"eigenwalk\.cli\.\w+\.", name))
    assert not missing, f"public objects missing from docs/api/*.rst: {missing}"


def test_markdown_subset_converts_to_rst():
    lines = _extension().markdown_to_rst(
        "# A title\nSome `code`s and [a link](https://x.org), $x^2$.\n"
        "- one\n- two\n```python\nprint(1)\n```")
    assert lines == [
        "", "A title", "=======", "",
        "Some ``code``\\ s and `a link <https://x.org>`__, :math:`x^2`.",
        "", "- one", "- two",
        "", ".. code-block:: python", "", "   print(1)", "",
        "",
    ]


@pytest.mark.slow
def test_sphinx_build_has_no_warnings(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("numpydoc")
    pytest.importorskip("jupytext")
    result = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(tmp_path / "doctrees"), str(DOCS), str(tmp_path / "html")],
        capture_output=True, text=True, timeout=300, cwd=REPO)
    assert result.returncode == 0, result.stderr[-5000:]
    assert (tmp_path / "html" / "cli.html").is_file()
