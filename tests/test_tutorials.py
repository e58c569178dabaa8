"""Every tutorial runs as a plain script, with small settings, and leaves its figures."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TUTORIALS = sorted((REPO / "tutorials").glob("[0-9][0-9]_*.py"))


def test_there_are_tutorials():
    assert len(TUTORIALS) >= 1


@pytest.mark.parametrize("path", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_is_jupytext_percent_format(path):
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0] == "# ---", "jupytext header missing"
    assert "#       format_name: percent" in lines
    cells = [i for i, line in enumerate(lines) if line.startswith("# %%")]
    assert cells, "no # %% cells"
    first = cells[0]
    assert lines[first] == "# %% [markdown]"
    assert lines[first + 1].startswith("# # "), "the first cell must start with a title"
    assert sum(line == "# %%" for line in lines) >= 2, "fewer than two code cells"
    # The docs render markdown line by line only within a paragraph; keep inline code and
    # maths on one line so that they render the same in a notebook and in the docs.
    in_markdown = False
    for number, line in enumerate(lines, start=1):
        if line.startswith("# %%"):
            in_markdown = line == "# %% [markdown]"
        elif in_markdown and not line.strip().startswith("# ```"):
            assert line.count("`") % 2 == 0, f"line {number}: inline code broken over lines"
            assert line.replace("$$", "").count("$") % 2 == 0, (
                f"line {number}: inline maths broken over lines")


def _uses_data(path: Path) -> bool:
    return "EIGENWALK_TUTORIAL_SYNTHETIC" in path.read_text(encoding="utf-8")


#: Each tutorial as it runs (on CMU data where it is found), and those that read data
#: once more with the synthetic fallback forced.
RUNS = [(p, False) for p in TUTORIALS] + [(p, True) for p in TUTORIALS if _uses_data(p)]


@pytest.mark.slow
@pytest.mark.parametrize("path, synthetic", RUNS,
                         ids=[p.stem + ("-synthetic" if s else "") for p, s in RUNS])
def test_tutorial_runs(path, synthetic, tmp_path):
    env = dict(os.environ, EIGENWALK_TUTORIAL_SMALL="1", MPLBACKEND="Agg")
    if synthetic:
        env["EIGENWALK_TUTORIAL_SYNTHETIC"] = "1"
    result = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
    # A figure the tutorial prints should never be NaN.
    assert not re.search(r"\bnan\b", result.stdout, flags=re.IGNORECASE), result.stdout
    figures = list(tmp_path.glob("*.png"))
    assert figures, f"{path.name} saved no figure"
    for figure in figures:
        assert figure.stat().st_size > 1000, f"{figure.name} is (nearly) empty"


@pytest.mark.parametrize("path", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_has_a_docs_page(path):
    page = REPO / "docs" / "tutorials" / f"{path.stem}.rst"
    assert page.is_file(), f"add {page.relative_to(REPO)} for {path.name}"
    assert f".. eigenwalk-tutorial:: tutorials/{path.name}" in page.read_text()
    assert path.stem in (REPO / "docs" / "tutorials" / "index.rst").read_text()
