"""Warnings on the command line: one line of the command's own, not Python's report."""

from __future__ import annotations

import warnings

import pytest

from eigenwalk import cli
from eigenwalk.cli import evaluate


def _warning_command(category):
    def run(args):
        warnings.warn("planted: the sequence may not be periodic", category)
        return 0
    return run


def test_a_warning_is_a_line_of_the_command(monkeypatch, capsys):
    # Python printed the path and source line of the code that warned
    # (".../cli/__init__.py:93: UserWarning: ... / return int(args._run(args) or 0)")
    monkeypatch.setattr(evaluate, "run", _warning_command(UserWarning))
    assert cli.main(["evaluate", "a.json", "b.json"]) == 0
    err = capsys.readouterr().err
    assert err == "eigenwalk evaluate: warning: planted: the sequence may not be periodic\n"
    monkeypatch.setattr(evaluate, "run", _warning_command(RuntimeWarning))
    assert cli.main(["evaluate", "a.json", "b.json"]) == 0
    assert capsys.readouterr().err.startswith("eigenwalk evaluate: warning (RuntimeWarning): ")


def test_debug_keeps_pythons_warnings_and_the_hook_is_undone(monkeypatch, capsys):
    monkeypatch.setattr(evaluate, "run", _warning_command(UserWarning))
    with pytest.warns(UserWarning, match="planted"):
        assert cli.main(["--debug", "evaluate", "a.json", "b.json"]) == 0
    assert "eigenwalk evaluate: warning" not in capsys.readouterr().err
    before = warnings.showwarning
    cli.main(["evaluate", "a.json", "b.json"])
    assert warnings.showwarning is before
