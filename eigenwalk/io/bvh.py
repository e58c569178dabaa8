"""Biovision hierarchy (BVH) files, such as the "cgspeed" conversion of the CMU database.

A BVH file has a ``HIERARCHY`` of joints (offset, channels, children) and a ``MOTION``
block of one line of channel values per frame. :func:`read_bvh` returns the channels as a
:class:`~eigenwalk.MotionSequence` with columns ``<joint>.<channel>``: ``Xposition`` ->
``tx``, ``Zrotation`` -> ``rz`` and so on, in the file's channel order; positions in
metres, rotations in radians.

BVH angles are not AMC angles: the cgspeed conversion expresses them about differently
oriented joint frames, in ZYX order. Do not mix the two in one model without converting.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._numbers import MOST_FPS, positive
from ..errors import InputError, ParseError
from ..motion import MotionSequence
from ._text import needs_parse_number, parse_number, read_lines
from ._units import angle_factor, inch_length_scale, to_metres
from .amc import split_cmu_name

__all__ = ["read_bvh", "CMU_LENGTH_SCALE", "is_cgspeed_tpose"]

#: Metres per unit of the CMU data (ASF ``length 0.45``; the cgspeed BVH keeps the units
#: of the AMC root, so the same factor applies).
CMU_LENGTH_SCALE = inch_length_scale(0.45)

#: The longest ``Frame Time:`` read, in seconds: a rate under 1 frame/s is no capture.
_MAX_FRAME_TIME = 1.0

_CHANNELS = {"Xposition": "tx", "Yposition": "ty", "Zposition": "tz",
             "Xrotation": "rx", "Yrotation": "ry", "Zrotation": "rz"}


class _Tokens:
    """Whitespace tokens of the hierarchy with their line numbers."""

    def __init__(self, path: Path, lines: list[str], start: int, stop: int) -> None:
        self.path = path
        # Items carry 1-based line numbers; start and stop are 0-based indices.
        self.items = [(token, number + 1) for number in range(start, stop)
                      for token in lines[number].split()]
        self.position = 0
        self.end_line = stop

    def next(self, what: str) -> tuple[str, int]:
        if self.position >= len(self.items):
            raise ParseError(f"the hierarchy ends early; expected {what}", self.path,
                             self.end_line)
        item = self.items[self.position]
        self.position += 1
        return item

    def expect(self, word: str) -> int:
        token, line = self.next(repr(word))
        if token != word:
            raise ParseError(f"expected {word!r}, found {token!r}", self.path, line)
        return line

    def number(self, what: str) -> float:
        token, line = self.next(what)
        try:
            value = parse_number(token)
        except ValueError:
            raise ParseError(f"{what}: {token!r} is not a number", self.path, line) from None
        if not np.isfinite(value):
            raise ParseError(f"{what}: non-finite value {token!r}", self.path, line)
        return value


def _parse_hierarchy(tokens: _Tokens, root: str, root_line: int,
                     channels: list[tuple[str, str]], names: dict[str, int]) -> None:
    """Parse joint ``root`` (declared on ``root_line``) and every joint inside it,
    appending their channels and recording every joint's line in ``names``.

    The joints still open are a stack, not a recursion: a file nested a thousand joints
    deep would exceed Python's recursion limit.
    """
    open_joints = [root]
    word, word_line = _open_joint(tokens, root, root_line, channels, names)
    while True:
        name = open_joints[-1]
        if word == "}":
            open_joints.pop()
            if not open_joints:
                return
        elif word == "JOINT":
            child, child_line = tokens.next("a joint name")
            open_joints.append(child)
            word, word_line = _open_joint(tokens, child, child_line, channels, names)
            continue
        elif word == "End":
            tokens.expect("Site")
            tokens.expect("{")
            tokens.expect("OFFSET")
            for axis in "xyz":
                tokens.number(f"End Site OFFSET {axis} of joint {name!r}")
            tokens.expect("}")
        else:
            raise ParseError(f"unexpected {word!r} in joint {name!r}", tokens.path, word_line)
        word, word_line = tokens.next("JOINT, End or }")


def _open_joint(tokens: _Tokens, name: str, line: int, channels: list[tuple[str, str]],
                names: dict[str, int]) -> tuple[str, int]:
    """Parse the opening of joint ``name`` (declared on ``line``): its brace, offset and
    channels. Returns the word after them, with its line."""
    if name in names:
        raise ParseError(f"joint name {name!r} used twice (first on line {names[name]})",
                         tokens.path, line)
    names[name] = line
    tokens.expect("{")
    tokens.expect("OFFSET")
    for axis in "xyz":
        tokens.number(f"OFFSET {axis} of joint {name!r}")
    word, word_line = tokens.next("CHANNELS, JOINT, End or }")
    if word != "CHANNELS":
        return word, word_line
    count_token, count_line = tokens.next("the channel count")
    if not (count_token.isascii() and count_token.isdigit()):
        raise ParseError(f"channel count {count_token!r} is not a whole number",
                         tokens.path, count_line)
    for _ in range(int(count_token)):
        channel, channel_line = tokens.next(f"{count_token} channel names")
        if channel not in _CHANNELS:
            raise ParseError(f"unknown channel {channel!r} of joint {name!r} (expected "
                             f"one of {', '.join(_CHANNELS)}; is the count "
                             f"{count_token} right?)", tokens.path, channel_line)
        if (name, _CHANNELS[channel]) in channels:
            raise ParseError(f"channel {channel} of joint {name!r} listed twice",
                             tokens.path, channel_line)
        channels.append((name, _CHANNELS[channel]))
    return tokens.next("JOINT, End or }")


def _header_value(path: Path, lines: list[str], number: int, label: str) -> str:
    if number >= len(lines) or not lines[number].strip().startswith(label):
        found = lines[number].strip() if number < len(lines) else "the end of the file"
        raise ParseError(f"expected {label!r}, found {found!r}", path, number + 1)
    return lines[number].strip()[len(label):].strip()


def _frame_block(data: list[str], n_frames: int, width: int) -> np.ndarray | None:
    """The frame lines as an ``(n_frames, width)`` array, or None when any of them is
    amiss (a count, a width, a value) or read otherwise than Python's ``float`` would.

    numpy's text reader converts as ``float`` does but without a string object per
    value: reading CMU's 05_01.bvh peaked at 3.4 times the file's size, not 12.7. It
    skips blank lines and refuses digits of other scripts, so such files go to
    :func:`_checked_frame_block`, which names the line of the first bad one.
    """
    if n_frames == 0 or len(data) != n_frames:
        return None
    try:
        values = np.loadtxt(data, dtype=np.float64, comments=None, ndmin=2)
    except ValueError:
        return None
    if values.shape != (n_frames, width) or not np.isfinite(values).all():
        return None
    return values


def _checked_frame_block(path: Path, data: list[str], data_start: int, n_frames: int,
                         width: int, motion: int) -> np.ndarray:
    """The frame lines as an array, token by token, raising the :class:`ParseError` of
    the first bad line."""
    rows = [line.split() for line in data]
    for offset, row in enumerate(rows):
        if len(row) != width:
            raise ParseError(f"frame line has {len(row)} values, the hierarchy declares "
                             f"{width} channels", path, data_start + offset + 1)
    if len(rows) != n_frames:
        raise ParseError(f"'Frames: {n_frames}' but {len(rows)} frame lines follow", path,
                         motion + 2)
    flat = [token for row in rows for token in row]
    try:
        values = None if needs_parse_number(flat) else \
            np.array(flat, dtype=np.float64).reshape(n_frames, width)
    except ValueError:
        values = None
    if values is None or not np.isfinite(values).all():
        for offset, row in enumerate(rows):
            for token in row:
                try:
                    ok = np.isfinite(parse_number(token))
                except ValueError:
                    raise ParseError(f"{token!r} is not a number", path,
                                     data_start + offset + 1) from None
                if not ok:
                    raise ParseError(f"non-finite value {token!r}", path,
                                     data_start + offset + 1)
    return values


def is_cgspeed_tpose(first: np.ndarray, second: np.ndarray, names: list[str]) -> bool:
    """Whether raw frame ``first`` is the T-pose frame the cgspeed converter prepends.

    The signature (true of all 39 cgspeed files in the shared data): the root's rotation
    channels are exactly 0, its position equals the next frame's exactly, and every
    rotation value is a whole number of degrees.

    Parameters
    ----------
    first, second : ndarray, shape (c,)
        The first two raw frames, in file units (degrees, file lengths).
    names : list of str
        The c channel names (``joint.rx``, ``joint.tx``, ...), root first.

    Returns
    -------
    bool
        True when ``first`` has the T-pose signature.
    """
    # the channel is after the last dot: a joint name may hold dots of its own
    # (Blender's "hips.C"), and one joint's name may begin with another's ("hips.r")
    split = [name.rsplit(".", 1) for name in names]
    root = split[0][0]
    root_rot = [i for i, (joint, channel) in enumerate(split)
                if joint == root and channel.startswith("r")]
    root_pos = [i for i, (joint, channel) in enumerate(split)
                if joint == root and channel.startswith("t")]
    rotations = [i for i, (_, channel) in enumerate(split) if channel.startswith("r")]
    return (bool(root_rot) and bool(root_pos)
            and bool((first[root_rot] == 0).all())
            and bool((first[root_pos] == second[root_pos]).all())
            and bool((first[rotations] == np.round(first[rotations])).all()))


def read_bvh(path: str | os.PathLike, *, drop_first_frame: bool | str = "auto",
             length_scale: float = CMU_LENGTH_SCALE, root_name: str | None = "root",
             label: str | None = None) -> MotionSequence:
    """Read a BVH motion file.

    Parameters
    ----------
    path : str or path-like
        The ``.bvh`` file (LF or CRLF).
    drop_first_frame : bool or "auto"
        The cgspeed conversion of the CMU data prepends a T-pose as frame 1, so the CMU
        take is frames 2..N. True drops the first frame, False keeps it, ``"auto"``
        (default) drops it only when it has the cgspeed T-pose signature (see
        :func:`is_cgspeed_tpose`). A file of another origin whose root is still at its
        first frame, with rotations of whole degrees there (a keyframed file, say), has
        that signature too: read it with ``drop_first_frame=False``.
    length_scale : float
        Metres per file unit for the position channels; default the CMU factor
        0.056444 (use 0.01 for a BVH in centimetres).
    root_name : str or None
        Name given to the root joint's columns; default ``"root"`` so that the root
        position is ``root.tx``/``root.ty``/``root.tz`` as for AMC data. None keeps the
        file's name (``Hips`` for cgspeed).
    label : str, optional
        Motion class to record (``"walk"``, ``"run"``).

    Returns
    -------
    MotionSequence
        One column per channel, ``<joint>.<tx|ty|tz|rx|ry|rz>`` in file order; metres and
        radians; fps ``1 / Frame Time`` rounded to a whole number when within 0.01 %
        (cgspeed's ``.0083333`` is 120).

    Raises
    ------
    ParseError
        Naming the file and line for an empty file, a missing ``HIERARCHY``/``MOTION``/
        ``Frames:``/``Frame Time:``, an unknown channel or keyword, a channel count that
        does not match the names, a frame line with the wrong number of values, text in
        a number field (digits outside ASCII count as text), a position beyond the
        range of a float once scaled by ``length_scale``, a frame time that is not
        in (0, 1] seconds (under 1 frame/s) or is shorter than
        ``1 / eigenwalk.render.MOST_FPS`` (over ``2**31 - 1`` frames/s, the most a video
        holds), or a frame count that does not match the data lines.

    Warns
    -----
    UserWarning
        Naming the file and line when the last line has text but no line end: the file
        may have been cut short inside its last value.
    """
    path = Path(path)
    if not positive(length_scale):
        raise InputError(f"length_scale must be a finite number > 0 (metres per BVH unit), "
                         f"got {length_scale!r}")
    lines = read_lines(path)
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise ParseError("empty file", path, 1)
    if lines[first].strip() != "HIERARCHY":
        raise ParseError(f"expected 'HIERARCHY', found {lines[first].strip()!r}", path,
                         first + 1)
    motion = next((i for i in range(first + 1, len(lines)) if lines[i].strip() == "MOTION"),
                  None)
    if motion is None:
        raise ParseError("no 'MOTION' line", path, len(lines))

    tokens = _Tokens(path, lines, first + 1, motion)
    tokens.end_line = motion + 1
    channels: list[tuple[str, str]] = []
    tokens.expect("ROOT")
    root, root_line = tokens.next("the root joint's name")
    joints: dict[str, int] = {}
    _parse_hierarchy(tokens, root, root_line, channels, joints)
    if root_name and root_name != root and root_name in joints:
        raise ParseError(f"joint {root_name!r} has the name given to the root joint "
                         f"{root!r} (root_name={root_name!r}); pass another root_name",
                         path, joints[root_name])
    if tokens.position < len(tokens.items):
        token, line = tokens.items[tokens.position]
        raise ParseError(f"unexpected {token!r} after the root joint", path, line)
    if not channels:
        raise ParseError("the hierarchy has no channels", path, motion + 1)

    frames_text = _header_value(path, lines, motion + 1, "Frames:")
    if not (frames_text.isascii() and frames_text.isdigit()):
        raise ParseError(f"frame count {frames_text!r} is not a whole number", path, motion + 2)
    n_frames = int(frames_text)
    time_text = _header_value(path, lines, motion + 2, "Frame Time:")
    try:
        frame_time = parse_number(time_text)
    except ValueError:
        frame_time = float("nan")
    # Seconds per frame, cgspeed's .0083333 for 120 frames/s: a time over 1 s is most
    # likely a frame rate written in its place ('Frame Time: 120'), no capture's rate.
    if not (np.isfinite(frame_time) and 0 < frame_time <= _MAX_FRAME_TIME):
        raise ParseError(f"frame time {time_text!r} is not a number of seconds per frame "
                         f"in (0, {_MAX_FRAME_TIME:g}], a finite frame rate of at least "
                         f"1 frame/s (CMU's cgspeed files state .0083333, 120 frames/s)",
                         path, motion + 3)
    # A time so short that its rate is beyond any eigenwalk takes, a video's included
    # ('Frame Time: 1e-300', 1e300 frames/s), is damage, not a capture.
    with np.errstate(over="ignore"):
        rate = np.float64(1.0) / frame_time
    if not rate <= MOST_FPS:
        raise ParseError(f"frame time {time_text!r} is a frame rate of {rate:g} frames/s: "
                         f"eigenwalk takes a finite frame rate of at most {MOST_FPS} "
                         f"frames/s, the most a video holds (CMU's cgspeed files state "
                         f".0083333, 120 frames/s)", path, motion + 3)
    data_start = motion + 3
    data = lines[data_start:]
    while data and not data[-1].strip():
        data.pop()
    width = len(channels)
    values = _frame_block(data, n_frames, width)
    if values is None:
        values = _checked_frame_block(path, data, data_start, n_frames, width, motion)

    joint_names = [root_name if (root_name and joint == root) else joint
                   for joint, _ in channels]
    names = [f"{joint}.{channel}" for joint, (_, channel) in zip(joint_names, channels)]
    drop = drop_first_frame
    if drop == "auto":
        drop = n_frames >= 2 and is_cgspeed_tpose(values[0], values[1], names)
    elif not isinstance(drop, bool):
        raise InputError(f"drop_first_frame must be True, False or 'auto', got {drop!r}")
    if drop:
        values = values[1:]
    if len(values) == 0:
        raise ParseError("no frames" + (" after the dropped T-pose frame" if drop else ""),
                         path, motion + 2)
    position = np.array([c.startswith("t") for _, c in channels])
    values = values.copy()
    metres, bad, problem = to_metres(values[:, position], length_scale)
    if bad is not None:
        # a finite position can overflow in metres when length_scale is over 1
        frame, column = divmod(bad, int(position.sum()))
        raise ParseError(f"{names[int(np.flatnonzero(position)[column])]}: {problem}",
                         path, data_start + frame + int(drop) + 1)
    values[:, position] = metres
    values[:, ~position] *= angle_factor("deg")
    fps = float(rate)
    if abs(fps - round(fps)) <= 1e-4 * fps:
        fps = float(round(fps))
    ident = split_cmu_name(path)
    subject, trial = ident if ident is not None else (None, path.stem)
    return MotionSequence(values, names, fps=fps, subject=subject, trial=trial, label=label,
                          source=str(path))
