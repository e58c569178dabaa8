"""The documentation keeps up with the code.

Thresholds (stated here, enforced below):

* 100% of the public functions and classes (every name in the ``__all__`` of every public
  eigenwalk module, defined in eigenwalk) have a docstring;
* at least 95% of those that take named parameters have a numpydoc ``Parameters``
  section (for a class, ``Parameters`` or ``Attributes`` of the class or its
  ``__init__``) that names every one of them (the ``add_arguments(parser)`` and
  ``run(args)`` of the subcommand modules, whose protocol :mod:`eigenwalk.cli`
  documents, are not counted);
* at least 95% of the public methods and properties of those classes have a docstring;
* every public object is documented in the API reference (``docs/api/*.rst``);
* the Sphinx build passes with warnings as errors (when sphinx is installed).

And the docs say what the code does: the prior-format page matches the files
:meth:`CyclicPrior.save` writes and its reader example agrees with ``CyclicPrior.angles``;
the examples of the README and of the guide pages run; the README keeps its two
quick-start commands; ``docs/make_figures.py`` runs and its figures stay small.

The numpydoc sections are parsed here (not with numpydoc) so that the checks run in the
test environment, which has no docs extra.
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
            obj = getattr(module, name, None)
            if obj is None:
                continue  # reported by test_every_name_in_all_exists
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not getattr(obj, "__module__", "").startswith("eigenwalk"):
                continue
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            found[f"{module.__name__}.{name}"] = obj
    return found


def test_every_name_in_all_exists():
    missing = []
    for module in _public_modules():
        for name in getattr(module, "__all__", ()):
            try:
                getattr(module, name)
            except (AttributeError, ModuleNotFoundError):
                missing.append(f"{module.__name__}.{name}")
    assert not missing, f"names listed in __all__ but not defined: {missing}"


def _named_parameters(obj) -> list[str]:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p.name for p in signature.parameters.values()
            if p.name not in ("self", "cls")
            and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


_SECTION_RULE = re.compile(r"^-{3,}$")


def _section_entries(text: str, sections: set[str]) -> set[str]:
    """Names documented in the given numpydoc sections of a docstring.

    A section is a title line underlined with dashes; its entries are the lines at the
    section's own indentation, ``name : type`` or ``name1, name2 : type`` or ``name``.
    """
    lines = text.splitlines()
    names: set[str] = set()
    current = None
    for index, line in enumerate(lines):
        following = lines[index + 1].strip() if index + 1 < len(lines) else ""
        if line.strip() and _SECTION_RULE.match(following):
            current = line.strip() if line.strip() in sections else None
            continue
        if current is None or not line.strip() or _SECTION_RULE.match(line.strip()):
            continue
        if line[0].isspace():
            continue  # a description line
        head = line.split(" : ")[0] if " : " in line else line.rstrip(":")
        names.update(n.strip().lstrip("*") for n in head.split(","))
    return names


def _documented_names(obj) -> set[str]:
    sections = {"Parameters", "Other Parameters"}
    texts = [inspect.getdoc(obj) or ""]
    if inspect.isclass(obj):
        sections.add("Attributes")
        # The parameters are those of the __init__ the class has, maybe inherited.
        owner = next((c for c in obj.__mro__ if "__init__" in vars(c)), object)
        if owner is not obj and owner.__module__.startswith("eigenwalk"):
            texts.append(inspect.getdoc(owner) or "")
        init = vars(owner).get("__init__")
        if init is not None and init.__doc__:
            texts.append(inspect.getdoc(init))
    names: set[str] = set()
    for text in texts:
        names |= _section_entries(text, sections)
    return names


#: ``add_arguments(parser)`` and ``run(args)`` of each subcommand module: the protocol of
#: :mod:`eigenwalk.cli` documents their one argument, the ``argparse`` parser / namespace.
_SUBCOMMAND_PROTOCOL = re.compile(r"^eigenwalk\.cli\.\w+\.(add_arguments|run)$")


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
    incomplete = {}
    total = 0
    for name, obj in _public_objects().items():
        parameters = _named_parameters(obj)
        if not parameters or _SUBCOMMAND_PROTOCOL.match(name):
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
        import eigenwalk_rst
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    return eigenwalk_rst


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
            covered.add(id(getattr(module, name, None)))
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


def _code_blocks(page: Path) -> list[str]:
    """The ``.. code-block:: python`` blocks of an rST page, dedented."""
    import textwrap

    blocks = []
    for match in re.finditer(r"^\.\. code-block:: python\n\n((?:   .*\n|\n)+)",
                             page.read_text(encoding="utf-8"), flags=re.MULTILINE):
        blocks.append(textwrap.dedent(match.group(1)))
    return blocks


def _small_prior():
    import numpy as np

    from eigenwalk.prior import CyclicPrior

    T, rng = 12, np.random.default_rng(0)
    phase = 2 * np.pi * np.arange(T) / T
    mean = np.stack([np.sin(phase), 0.5 * np.cos(phase), 0.1 * np.sin(2 * phase)], axis=1)
    basis = np.linalg.qr(rng.standard_normal((T * 3, 2)))[0].T
    return CyclicPrior(mean, basis.reshape(2, T, 3), [2.0, 1.0], [0.3, 0.1],
                       ["a.rx", "b.rx", "root.tx"], fps=120, mean_period=110,
                       scores=rng.standard_normal((4, 2)), stride_length=1.3,
                       metadata={"note": "test"})


def test_prior_format_page_matches_the_files_written(tmp_path):
    import json
    import zipfile

    import numpy as np

    page = DOCS / "prior_format.rst"
    text = page.read_text(encoding="utf-8")
    tables = text.split(".. list-table::")
    members = re.findall(r"\* - ``(\w+)\.npy``", tables[1])
    keys = re.findall(r"\* - ``(\w+)``", tables[2])
    prior = _small_prior()
    path = prior.save(tmp_path / "prior.npz")
    with zipfile.ZipFile(path) as archive:
        assert sorted(archive.namelist()) == sorted(f"{m}.npy" for m in members)
    with np.load(path, allow_pickle=False) as archive:
        header = json.loads(str(archive["header"][()]))
        assert archive["names"].dtype.kind == "U"
        assert archive["header"].shape == ()
        assert archive["mean"].shape == (header["n_samples"], header["n_angles"])
    assert sorted(header) == sorted(keys)
    assert header["format_version"] == int(re.search(r"format_version (\d+)", text)[1])


def test_camera_format_page_matches_the_files_written(tmp_path):
    import json

    import cv2
    import numpy as np

    from eigenwalk.body import Camera

    text = (DOCS / "camera_format.rst").read_text(encoding="utf-8")
    example = json.loads(text.split(".. code-block:: json")[1].split("\n\n.. ")[0])
    fields = re.findall(r"\* - ``(\w+)``", text.split(".. list-table::")[1])
    camera = Camera.look_at(eye=(0, 1, 5), target=(0, 1, 0), size=(640, 480), focal=800)
    camera.save(tmp_path / "cam.json")
    written = json.loads((tmp_path / "cam.json").read_text())
    assert sorted(written) == sorted(fields) == sorted(example)
    assert example["format_version"] == int(re.search(r"format_version (\d+)", text)[1])
    # the page's example is that camera, and projects as OpenCV does from rvec, tvec
    loaded = Camera.load(tmp_path / "cam.json")
    (tmp_path / "example.json").write_text(json.dumps(example))
    documented = Camera.load(tmp_path / "example.json")
    for key in ("K", "R", "t"):
        np.testing.assert_allclose(getattr(documented, key), getattr(loaded, key), atol=1e-12)
    point = np.array([[0.3, 1.4, -0.5]])
    rvec, _ = cv2.Rodrigues(documented.R)
    pixels, _ = cv2.projectPoints(point, rvec, documented.t, documented.K, None)
    np.testing.assert_allclose(documented.project(point), pixels[:, 0], atol=1e-9)


def test_prior_format_reader_example_agrees_with_cyclicprior(tmp_path, monkeypatch):
    import numpy as np

    prior = _small_prior()
    prior.save(tmp_path / "prior.npz")
    monkeypatch.chdir(tmp_path)
    (reader,) = [b for b in _code_blocks(DOCS / "prior_format.rst") if "CubicSpline" in b]
    namespace: dict = {}
    exec(compile(reader, "prior_format.rst", "exec"), namespace)
    rng = np.random.default_rng(1)
    for phase in [0.0, 0.3, 5.5, 11.9, -2.25, 30.1]:
        coeffs = rng.standard_normal(2)
        np.testing.assert_allclose(namespace["angles"](phase, coeffs),
                                   prior.angles(phase, coeffs), atol=1e-12)


def _readme_example() -> str:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)
    assert len(blocks) == 1, "the README should have one Python example"
    return blocks[0]


def test_readme_example_is_short():
    code = [line for line in _readme_example().splitlines()
            if line.strip() and not line.lstrip().startswith("#")]
    assert len(code) <= 20, f"the README example has {len(code)} lines of code"


def test_readme_quick_start_is_the_two_commands():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    block = re.search(r"## Quick start\n\n```\n(.*?)```", text, flags=re.DOTALL).group(1)
    assert block.splitlines() == [
        "python -m pip install . && eigenwalk demo",
        'python -m pip install -e ".[test]" && python -m pytest',
    ]


@pytest.mark.cmu
@pytest.mark.slow
def test_readme_example_runs(cmu_dir, tmp_path, monkeypatch):
    """The README's example, top to bottom, on a short walk with few particles."""
    from eigenwalk.body import Body
    from eigenwalk.io import read_amc
    from eigenwalk.render import camera_for_walk, render_walk

    monkeypatch.chdir(tmp_path)
    (tmp_path / "cmu").symlink_to(cmu_dir)
    code = _readme_example()
    # two subjects: one alone leaves so many incomplete cycles that the imputation creeps
    # (docs/learning.rst), and the fit warns
    small = code.replace('subjects=["07", "08", "16", "38", "39"]', 'subjects=["07", "16"]')
    small = small.replace("n_particles=1000", "n_particles=50")
    # 40 frames: drift_ratio compares the first and last 20
    small = small.replace("n_frames=90", "n_frames=40")
    assert small.count("n_particles=50") == 1 and 'subjects=["07", "16"]' in small
    assert small.count("n_frames=40") == 1
    namespace = {"__name__": "__readme__"}
    exec(compile(small, "README.md", "exec"), namespace)
    from eigenwalk.tracking import TrackResult

    result = TrackResult.load(tmp_path / "track.json")
    assert result.markers.shape == (40, 15, 3)
    assert (tmp_path / "prior.npz").is_file()
    assert namespace["errors"].mean_marker_mm > 0

    # The tracking page's example, on a short render of a held-out walk.
    walk = read_amc(cmu_dir / "35" / "35_01.amc")
    root = walk.select(["root.tx", "root.ty", "root.tz"]).angles[::4][:6]
    body = Body.default()
    camera = camera_for_walk(root, size=(160, 120))
    rendering = render_walk(walk, body, camera, rng=0, frames=6, step=4, quiet=True)

    camera.save(tmp_path / "camera.json")
    (block,) = _code_blocks(DOCS / "tracking.rst")
    block = block.replace("n_particles=2000", "n_particles=50")
    truth = rendering.truth
    namespace = {"frames": rendering.frames, "angles0": truth.angles[0],
                 "translation0": truth.translation[0], "rotation0": truth.rotation[0]}
    (tmp_path / "track.json").unlink()
    exec(compile(block, "tracking.rst", "exec"), namespace)
    assert TrackResult.load(tmp_path / "track.json").n_frames == 6


def test_static_figures_are_small():
    figures = sorted((DOCS / "_static").glob("*.png"))
    assert {"mean_cycle.png", "snr_curves.png", "aligned.png"} <= {f.name for f in figures}
    for figure in figures:
        assert figure.stat().st_size < 200 * 1024, f"{figure.name} is over 200 kB"


@pytest.mark.slow
def test_make_figures_script_runs(tmp_path):
    result = subprocess.run(
        [sys.executable, str(DOCS / "make_figures.py"), "--small", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    made = sorted(p.name for p in tmp_path.glob("*.png"))
    assert made == sorted(p.name for p in (DOCS / "_static").glob("*.png"))


def _run_blocks(page: str, namespace: dict | None = None) -> dict:
    """Execute the Python blocks of a docs page in order, in one namespace."""
    namespace = {"__name__": "__docs__"} if namespace is None else namespace
    for number, block in enumerate(_code_blocks(DOCS / page)):
        exec(compile(block, f"{page}, block {number + 1}", "exec"), namespace)
    return namespace


def test_filters_page_examples_run():
    import numpy as np

    namespace = _run_blocks("filters.rst")
    pf, kf = namespace["pf"], namespace["kf"]
    # The particle filter and the Kalman filter agree on this easy model.
    assert np.allclose(pf.x, np.ravel(kf.x), atol=0.1)
    assert namespace["saver"].x.shape == (50, 2)


def test_diagnostics_page_example_runs(tmp_path, monkeypatch):
    from eigenwalk.filters import LinearGaussianModel

    model = LinearGaussianModel(F=[[1.0]], Q=[[0.1]], H=[[1.0]], R=[[0.5]], x0=[0.0],
                                P0=[[1.0]])
    _, zs = model.simulate(6, rng=0)
    monkeypatch.chdir(tmp_path)
    block = _code_blocks(DOCS / "diagnostics.rst")[0].replace("n_steps=2000", "n_steps=300")
    namespace = {"model": model, "zs": zs, "k": 5}
    exec(compile(block, "diagnostics.rst", "exec"), namespace)
    assert namespace["check"].agrees
    assert (tmp_path / "check.png").is_file()


@pytest.mark.cmu
def test_data_and_learning_page_examples_run(cmu_dir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "cmu").symlink_to(cmu_dir)
    namespace = _run_blocks("data.rst")
    assert namespace["skeleton"].length_scale > 0
    namespace = _run_blocks("learning.rst")
    assert namespace["angles"].shape == (10, 19)
    assert (tmp_path / "prior.npz").is_file()
