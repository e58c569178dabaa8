"""The ``eigenwalk`` command explains itself: help, version, defaults and one-line errors."""

from __future__ import annotations

import argparse
import inspect
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import eigenwalk
from eigenwalk.cli import build_parser

REPO = Path(__file__).resolve().parents[1]


def _eigenwalk(*args: str, cwd=None) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg", COLUMNS="100")
    return subprocess.run([sys.executable, "-m", "eigenwalk", *args], capture_output=True,
                          text=True, timeout=120, cwd=cwd, env=env)


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    for action in build_parser()._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


#: The subcommands the documentation promises (README, docs/cli.rst and the guides),
#: written out rather than read from the parser under test: a dropped subcommand must
#: fail these tests, not shrink their parameter lists.
SUBCOMMANDS = ("check-posterior", "demo", "evaluate", "fill", "learn", "render", "track")


def test_the_parser_has_exactly_the_documented_subcommands():
    assert sorted(_subparsers()) == sorted(SUBCOMMANDS)


def test_top_level_help_lists_every_subcommand():
    result = _eigenwalk("--help")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("usage: eigenwalk")
    for name in SUBCOMMANDS:         # each at the start of its own line of the list
        assert re.search(rf"^\s+{re.escape(name)}(\s|$)", result.stdout, re.M), name


def test_version():
    result = _eigenwalk("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"eigenwalk {eigenwalk.__version__}"


def test_no_command_prints_help_and_fails():
    result = _eigenwalk()
    assert result.returncode == 2              # a usage error, as argparse's own
    assert "usage: eigenwalk" in result.stdout


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_subcommand_help_shows_every_option_with_its_default(name):
    parser = _subparsers()[name]
    result = _eigenwalk(name, "--help")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"usage: eigenwalk {name}")
    text = " ".join(result.stdout.split())  # argparse wraps lines
    formatter = parser._get_formatter()
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
            continue
        label = action.option_strings[0] if action.option_strings else action.dest
        assert action.help and action.help.strip(), f"eigenwalk {name}: {label} has no help"
        assert label in text or (action.metavar or "") in text
        expanded = " ".join(formatter._expand_help(action).split())
        # argparse may also break lines at hyphens: compare without any whitespace.
        assert "".join(expanded.split()) in "".join(text.split()), (
            f"eigenwalk {name}: help of {label} not shown")
        if action.option_strings and not action.required:
            assert "default" in expanded.lower(), (
                f"eigenwalk {name}: {label} does not say its default: {expanded!r}")


#: "(default: X)", X with at most one level of parentheses inside.
_STATED_DEFAULT = re.compile(r"\(default: ((?:[^()]|\([^()]*\))+)\)")
#: Defaults stated otherwise ("the default camera" is a camera, not a default).
_OTHER_STYLES = re.compile(r"\bdefault\b\s*(:|\d)|\bby default\b|\bomitted\b", re.I)
#: Python reprs of an empty or absent value, which say nothing to a reader.
_REPRS = {"()", "[]", "{}", "None", "''", "set()"}


def _options(name: str):
    """(label, help as shown) of each option of ``name`` that is neither required nor
    -h/--version: those say no default."""
    parser = _subparsers()[name]
    formatter = parser._get_formatter()
    for action in parser._actions:
        if (not action.option_strings or action.required
                or isinstance(action, (argparse._HelpAction, argparse._VersionAction))):
            continue
        yield action, " ".join(formatter._expand_help(action).split())


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_default_is_stated_once_in_one_style_with_a_readable_value(name):
    # Defaults were written "default 0", "; default: ...", "omitted: ..." or not at all,
    # and shown as "(default: ())" or as the name of a class field without its value.
    for action, text in _options(name):
        label = action.option_strings[0]
        stated = _STATED_DEFAULT.findall(text)
        assert len(stated) == 1, f"eigenwalk {name} {label}: {text!r}"
        rest = _STATED_DEFAULT.sub("", text)
        assert not _OTHER_STYLES.search(rest), (
            f"eigenwalk {name} {label} states its default outside '(default: ...)': {text!r}")
        value = stated[0].strip()
        assert value not in _REPRS and "%(" not in value, f"eigenwalk {name} {label}: {value!r}"
        assert not re.search(r"\b[A-Z][a-z]+[A-Z]\w*", value), (
            f"eigenwalk {name} {label} names a class instead of a value: {value!r}")
        if isinstance(action.default, (int, float)) and not isinstance(action.default, bool):
            assert value.startswith(str(action.default)), (
                f"eigenwalk {name} {label} defaults to {action.default}, says {value!r}")


def test_track_states_the_defaults_it_takes_from_the_code():
    from eigenwalk.cli import track
    from eigenwalk.tracking import LikelihoodParams

    shown = {action.option_strings[0]: text for action, text in _options("track")}
    assert shown["--background-weight"].endswith(
        f"(default: {LikelihoodParams.background_weight})")
    assert LikelihoodParams.background_weight == 0.002
    assert shown["--move-scale"].endswith(f"(default: {track.DEFAULT_MOVE_SCALE:g})")
    assert shown["--n-keep"].endswith(f"(default: {track.DEFAULT_N_KEEP})")


def test_an_option_has_one_metavar_in_every_command():
    # track said --prior PRIOR, --camera CAMERA, --fps FPS where render and learn said
    # PRIOR.npz, CAM.json, HZ. --out names each command's own output and render's
    # --background takes no 'median': those differ.
    metavars: dict[str, dict[str, object]] = {}
    for name, parser in _subparsers().items():
        for action in parser._actions:
            if action.metavar is not None:
                assert "_" not in str(action.metavar), (
                    f"eigenwalk {name}: {action.metavar} is a variable name")
            for option in action.option_strings:
                if option not in ("--out", "--background"):
                    metavars.setdefault(option, {})[name] = action.metavar
    for option, by_command in metavars.items():
        assert len(set(by_command.values())) == 1, f"{option}: {by_command}"
    assert metavars["--skeleton"]["render"] == "SKELETON.asf"
    assert metavars["--camera"]["track"] == "CAM.json"


def test_track_help_names_the_demos_settings():
    from eigenwalk.pipeline import run_tracking_demo

    result = _eigenwalk("track", "--help")
    text = " ".join(result.stdout.split())
    defaults = inspect.signature(run_tracking_demo).parameters
    demo = (f"the demo tracks with --anchor {defaults['anchor'].default:g} --background "
            f"{defaults['background'].default}")
    assert demo in text
    assert "recommends an anchor of 0.5 to 0.8 with the median background" in text
    assert "0.5 to 0.8" in (REPO / "docs" / "tracking.rst").read_text()
    # the paper's model stays the default
    parser = _subparsers()["track"]
    assert parser.parse_args(["v", "--camera", "c", "--init", "i", "--out", "o"]).anchor == 0
    assert parser.parse_args(["v", "--camera", "c", "--init", "i", "--out", "o"]).background is None


def test_written_names_every_file():
    from eigenwalk.cli._args import written

    assert written("t.json", None) == "wrote t.json"
    assert written("t.json", "o.avi") == "wrote t.json and o.avi"
    assert written("v.avi", "t.json", "c.json") == "wrote v.avi, t.json and c.json"


def _one_line_error(result: subprocess.CompletedProcess, name: str) -> None:
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"eigenwalk {name}: error: ")
    assert "Traceback" not in result.stderr


BAD_INPUTS = {
    "learn": ["does-not-exist.amc", "--out", "prior.npz"],
    "fill": ["does-not-exist.amc", "--out", "filled"],
    "evaluate": ["no-track.json", "no-truth.json"],
    "track": ["no-video.avi", "--prior", "no-prior.npz", "--camera", "no-cam.json",
              "--init", "no-init.json", "--out", "track.json"],
    "check-posterior": ["no-track.json", "--frame", "3", "--out", "check.json"],
}


@pytest.mark.parametrize("name", sorted(BAD_INPUTS))
def test_bad_input_is_one_line_without_traceback(name, tmp_path):
    result = _eigenwalk(name, *BAD_INPUTS[name], cwd=tmp_path)
    _one_line_error(result, name)
    assert "does-not-exist" in result.stderr or "no-" in result.stderr


def test_debug_shows_the_traceback(tmp_path):
    name = "evaluate"
    result = _eigenwalk("--debug", name, *BAD_INPUTS[name], cwd=tmp_path)
    assert result.returncode == 2          # the status of the same error without --debug
    assert "Traceback" in result.stderr


def test_debug_after_the_command_is_taken_too(tmp_path):
    # "eigenwalk evaluate ... --debug" was "unrecognized arguments: --debug"
    name = "evaluate"
    result = _eigenwalk(name, *BAD_INPUTS[name], "--debug", cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" in result.stderr


def test_a_bug_exits_with_status_3_and_its_traceback(monkeypatch, capsys):
    # An unexpected exception used to exit with Python's 1, check-posterior's "disagrees".
    from eigenwalk import cli
    from eigenwalk.cli import evaluate

    def broken(args):
        raise ZeroDivisionError("planted")

    monkeypatch.setattr(evaluate, "run", broken)
    assert cli.main(["evaluate", "a.json", "b.json"]) == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and "ZeroDivisionError: planted" in err
    assert "internal error (a bug in eigenwalk" in err
    # --debug shows the traceback too, and keeps the status
    assert cli.main(["--debug", "evaluate", "a.json", "b.json"]) == 3
    assert "ZeroDivisionError: planted" in capsys.readouterr().err


@pytest.mark.parametrize("stream", ["none", "closed"])
def test_progress_without_a_usable_stderr(monkeypatch, stream):
    # pythonw and some service runners have no stderr; asking it isatty() crashed.
    import io

    from eigenwalk._progress import progress

    closed = io.StringIO()
    closed.close()
    monkeypatch.setattr(sys, "stderr", None if stream == "none" else closed)
    assert list(progress(range(3), "x")) == [0, 1, 2]
