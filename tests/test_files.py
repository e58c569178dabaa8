"""Replacing a file in one step (eigenwalk._files.replace_atomically)."""

from __future__ import annotations

import os
import stat

import pytest

from eigenwalk._files import replace_atomically


def _write(text):
    def write(temporary):
        with open(temporary, "x") as stream:
            stream.write(text)
    return write


def test_the_file_is_replaced_and_no_temporary_is_left(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    assert replace_atomically(target, _write("new")) == target
    assert target.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_the_temporary_is_beside_the_target_hidden_and_with_its_suffix(tmp_path):
    seen = []
    replace_atomically(tmp_path / "walk.mp4", lambda temporary: (seen.append(temporary),
                                                                 temporary.write_bytes(b"")))
    assert seen[0].parent == tmp_path and seen[0].name.startswith(".walk.")
    assert seen[0].suffix == ".mp4" and not seen[0].exists()


def test_a_failed_write_leaves_the_old_file_and_removes_the_partial_one(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")

    def broken(temporary):
        temporary.write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        replace_atomically(target, broken)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_a_symbolic_link_is_kept_and_the_file_it_points_to_replaced(tmp_path):
    (tmp_path / "data").mkdir()
    target = tmp_path / "data" / "out.txt"
    target.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    assert replace_atomically(link, _write("new")) == target
    assert link.is_symlink() and link.read_text() == "new"
    assert [p.name for p in (tmp_path / "data").iterdir()] == ["out.txt"]


def test_the_new_file_gets_the_mode_the_umask_gives(tmp_path):
    old = os.umask(0o027)
    try:
        replace_atomically(tmp_path / "out.txt", _write("new"))
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "out.txt").stat().st_mode) == 0o640
