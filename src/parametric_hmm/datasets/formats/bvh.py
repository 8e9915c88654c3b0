"""BVH (Biovision hierarchy): a skeleton of joints with offsets and channels, then per-frame values.

::

    HIERARCHY
    ROOT Hips
    {
        OFFSET 0 0 0
        CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
        JOINT Chest
        {
            OFFSET 0 5.2 0
            CHANNELS 3 Zrotation Xrotation Yrotation
            End Site
            {
                OFFSET 0 4.0 0
            }
        }
    }
    MOTION
    Frames: 2
    Frame Time: 0.033333
    8.03 35.01 88.36 -3.41 14.78 -164.35 13.09 40.30 -24.60
    ...

Forward kinematics, as BVH readers do (Blender, MotionBuilder, the CMU
conversions): a joint's local transform is a translation, its ``OFFSET``
with any position channels replacing the matching components, followed by
its rotation channels applied in the order listed, each an angle in degrees
about the parent frame's rotated axes (intrinsic), so ``Zrotation Xrotation
Yrotation`` is ``R = Rz(z) Rx(x) Ry(y)``. A joint's world position is its
parent's world rotation applied to its translation, plus the parent's world
position; an ``End Site`` is a point at its offset in its joint's frame
(named ``<joint>_end``).

Each frame of ``F`` joints costs ``F`` products of 3x3 matrices, vectorised
over frames. Coordinates keep the file's axes (usually y up).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..._aliases import renamed_keyword
from .._loader_options import TrialOptions, shared_options
from ..movement_set import MovementSet
from ._common import (
    FormatError,
    PointChoice,
    finish_trial,
    frame_rows,
    read_text_lines,
    select_points,
    trial_set,
)

__all__ = ["Joint", "forward_kinematics", "is_bvh", "load_bvh", "parse_bvh"]

_AXES = {"X": 0, "Y": 1, "Z": 2}
_CHANNELS = {f"{axis}{kind}" for axis in "XYZ" for kind in ("position", "rotation")}


@dataclass
class Joint:
    """One node of a BVH skeleton.

    Attributes
    ----------
    name : str
        Joint name (``<joint>_end`` for an End Site).
    parent : int
        Index of the parent joint in the skeleton's list, -1 for a root.
    offset : ndarray of shape (3,)
        Position in the parent's frame, file units.
    channels : list of str
        Channel names in file order (``"Zrotation"``, ``"Xposition"``, ...).
    first_channel : int
        Column of its first channel in a frame row.
    end_site : bool
        Whether it is an End Site (a point without channels or children).
    """

    name: str
    parent: int
    offset: np.ndarray
    channels: list[str] = field(default_factory=list)
    first_channel: int = 0
    end_site: bool = False


@renamed_keyword("parameter", "setting")
@shared_options("label", "setting", "subject")
def load_bvh(
    path,
    *,
    point_names: PointChoice = None,
    angles: bool = False,
    end_sites: bool = True,
    units: str = "cm",
    label: str = "unlabelled",
    setting=None,
    subject: str = "",
) -> MovementSet:
    """Load a BVH file as one trial: joint positions by forward kinematics, or joint angles.

    Parameters
    ----------
    path : str or path-like
    point_names : mapping or sequence of str, optional
        Joints to keep, as in :func:`load_c3d` (``{"RightHand": "wrist"}``).
        Default: every joint (and End Site), in file order.
    angles : bool, default False
        Return each joint's three rotation channels in file order, radians
        (unwrapped, so a turn through 180 degrees does not jump), instead of
        positions; ``metadata["angle_order"]`` gives the order per joint.
        Every chosen joint must have three rotation channels.
    end_sites : bool, default True
        Include End Sites as points (positions only).
    units : {"m", "cm", "mm"}, default "cm"
        Units of the offsets and position channels (BVH does not state them;
        most capture exports use centimetres).
    {shared_options}

    Returns
    -------
    MovementSet
        One sequence of shape (n_frames, 3 * n_points), metres (or radians
        with ``angles=True``), at ``1 / Frame Time`` Hz, in the file's axes.

    Raises
    ------
    FormatError
        (a ``ValueError``) naming the file, line and column of a malformed
        hierarchy (a missing brace, an unknown channel, a bad number) or a
        frame row with the wrong number of values.
    ValueError
        For a missing joint or implausible units.
    """
    options = TrialOptions(label, setting, max_gap=0.0, zero_is_gap=False, subject=subject)
    path = Path(path)
    joints, frames, frame_time = parse_bvh(path)
    rate = 1.0 / frame_time
    if angles:
        kept = [k for k, joint in enumerate(joints) if joint.channels]
        labels = [joints[k].name for k in kept]
        names, chosen = select_points(labels, point_names, path)
        columns, orders = [], {}
        for name, k in zip(names, (kept[c] for c in chosen), strict=True):
            joint = joints[k]
            rotations = [
                c for c, channel in enumerate(joint.channels) if channel.endswith("rotation")
            ]
            if len(rotations) != 3:
                raise ValueError(
                    f"{path}: joint {joint.name!r} has {len(rotations)} rotation channels; "
                    "angles=True needs three per joint (load positions instead)"
                )
            columns += [joint.first_channel + c for c in rotations]
            orders[name] = "".join(joint.channels[c][0] for c in rotations)
        X = np.unwrap(np.radians(frames[:, columns]), axis=0)
        return trial_set(
            [X],
            rate=rate,
            names=names,
            path=path,
            options=options,
            file_format="BVH",
            units="rad",
            angle_order=orders,
        )
    kept = [k for k, joint in enumerate(joints) if end_sites or not joint.end_site]
    names, chosen = select_points([joints[k].name for k in kept], point_names, path)
    positions = forward_kinematics(joints, frames)[:, [kept[c] for c in chosen]]
    X = finish_trial(
        positions.reshape(len(frames), -1),
        rate=rate,
        names=names,
        units=units,
        path=path,
        options=options,
    )
    return trial_set(
        [X],
        rate=rate,
        names=names,
        path=path,
        options=options,
        file_format="BVH",
    )


def is_bvh(lines: list[str]) -> bool:
    """Whether the file starts with the BVH keyword."""
    return bool(lines) and lines[0].strip().upper() == "HIERARCHY"


# ------------------------------------------------------------------- kinematics


def forward_kinematics(joints: list[Joint], frames: np.ndarray) -> np.ndarray:
    """World positions of every joint in every frame.

    Parameters
    ----------
    joints : list of Joint
        The skeleton, parents before children (as :func:`parse_bvh` returns it).
    frames : ndarray of shape (n_frames, n_channels)
        Channel values per frame (file units, degrees).

    Returns
    -------
    ndarray of shape (n_frames, n_joints, 3)
        Positions in file units.
    """
    n_frames = len(frames)
    rotations = np.empty((len(joints), n_frames, 3, 3))
    positions = np.empty((n_frames, len(joints), 3))
    for k, joint in enumerate(joints):
        translation = np.repeat(joint.offset[None], n_frames, axis=0)
        local = np.broadcast_to(np.eye(3), (n_frames, 3, 3))
        for c, channel in enumerate(joint.channels):
            values = frames[:, joint.first_channel + c]
            axis = _AXES[channel[0]]
            if channel.endswith("position"):
                translation[:, axis] = values
            else:
                local = local @ _axis_rotation(axis, np.radians(values))
        if joint.parent < 0:
            rotations[k] = local
            positions[:, k] = translation
        else:
            parent = rotations[joint.parent]
            rotations[k] = parent @ local
            positions[:, k] = (
                np.einsum("tij,tj->ti", parent, translation) + positions[:, joint.parent]
            )
    return positions


def _axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) by ``angle`` radians about the x, y or z axis."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.zeros((len(angle), 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[:, axis, axis] = 1.0
    R[:, i, i] = c
    R[:, j, j] = c
    R[:, i, j] = -s
    R[:, j, i] = s
    return R


# ---------------------------------------------------------------------- parsing


class _Tokens:
    """The hierarchy's whitespace-separated words with their line and column."""

    def __init__(self, lines: list[str], path: Path) -> None:
        self.path = path
        self.words: list[tuple[str, int, int]] = []
        for number, text in enumerate(lines, start=1):
            column = 0
            for word in text.replace("{", " { ").replace("}", " } ").split():
                column = text.find(word.strip(), column)
                self.words.append((word, number, column + 1))
                column += len(word)
        self.next = 0
        self.end_line = len(lines)

    def take(self, what: str) -> tuple[str, int, int]:
        if self.next >= len(self.words):
            raise FormatError(
                self.path, f"the hierarchy ends where {what} was expected", line=self.end_line
            )
        word = self.words[self.next]
        self.next += 1
        return word

    def expect(self, keyword: str) -> None:
        word, line, column = self.take(repr(keyword))
        if word != keyword:
            raise FormatError(
                self.path, f"expected {keyword!r} (got {word!r})", line=line, column=column
            )

    def number(self, what: str) -> float:
        word, line, column = self.take(what)
        try:
            value = float(word)
        except ValueError:
            value = np.nan
        if not np.isfinite(value):
            raise FormatError(
                self.path, f"{what} {word!r} is not a number", line=line, column=column
            )
        return value

    def peek(self) -> str:
        return self.words[self.next][0] if self.next < len(self.words) else ""


def parse_bvh(path) -> tuple[list[Joint], np.ndarray, float]:
    """Read a BVH file's skeleton and motion.

    Returns
    -------
    joints : list of Joint
        Every joint and End Site, parents before children.
    frames : ndarray of shape (n_frames, n_channels)
        The channel values of each frame (file units, degrees).
    frame_time : float
        Seconds per frame.

    Raises
    ------
    FormatError
        Naming the file, line and column of the first malformed part.
    """
    path = Path(path)
    lines = read_text_lines(path)
    motion = next((k for k, text in enumerate(lines) if text.strip() == "MOTION"), None)
    if motion is None:
        raise FormatError(path, "no MOTION line; a BVH file has a HIERARCHY and a MOTION part")
    tokens = _Tokens(lines[:motion], path)
    tokens.expect("HIERARCHY")
    joints: list[Joint] = []
    n_channels = 0
    while tokens.next < len(tokens.words):
        word, line, column = tokens.take("ROOT")
        if word != "ROOT":
            raise FormatError(path, f"expected ROOT (got {word!r})", line=line, column=column)
        n_channels = _joint(tokens, joints, -1, n_channels)
    if not joints:
        raise FormatError(path, "the hierarchy has no ROOT joint", line=motion)
    n_frames, frame_time, first = _motion_header(lines, motion, path)
    body = frame_rows(lines, first, n_frames, "'Frames:'", path, separator=None)
    frames = np.empty((n_frames, n_channels))
    for row, (line, values) in enumerate(body):
        frames[row] = _frame_row(values, n_channels, path, line)
    return joints, frames, frame_time


def _joint(tokens: _Tokens, joints: list[Joint], parent: int, n_channels: int) -> int:
    """Parse one ROOT/JOINT block (after its keyword); returns the channel count so far."""
    name, line, column = tokens.take("a joint name")
    if name in ("{", "}"):
        raise FormatError(tokens.path, "a joint needs a name", line=line, column=column)
    if any(joint.name == name for joint in joints):
        raise FormatError(tokens.path, f"joint {name!r} is defined twice", line=line, column=column)
    tokens.expect("{")
    tokens.expect("OFFSET")
    offset = np.array([tokens.number("the offset") for _ in range(3)])
    index = len(joints)
    joints.append(Joint(name, parent, offset, first_channel=n_channels))
    if tokens.peek() == "CHANNELS":
        tokens.take("CHANNELS")
        count_word, line, column = tokens.take("a channel count")
        if not count_word.isdigit():
            raise FormatError(
                tokens.path,
                f"channel count {count_word!r} is not a whole number",
                line=line,
                column=column,
            )
        for _ in range(int(count_word)):
            channel, line, column = tokens.take("a channel name")
            if channel not in _CHANNELS:
                raise FormatError(
                    tokens.path,
                    f"unknown channel {channel!r} (expected Xposition ... Zrotation)",
                    line=line,
                    column=column,
                )
            joints[index].channels.append(channel)
        n_channels += len(joints[index].channels)
    while True:
        word, line, column = tokens.take("'}'")
        if word == "}":
            return n_channels
        if word == "JOINT":
            n_channels = _joint(tokens, joints, index, n_channels)
        elif word == "End":
            tokens.expect("Site")
            tokens.expect("{")
            tokens.expect("OFFSET")
            site = np.array([tokens.number("the offset") for _ in range(3)])
            tokens.expect("}")
            joints.append(Joint(_end_name(joints, index), index, site, end_site=True))
        else:
            raise FormatError(
                tokens.path,
                f"expected JOINT, End Site or '}}' (got {word!r})",
                line=line,
                column=column,
            )


def _end_name(joints: list[Joint], parent: int) -> str:
    name = f"{joints[parent].name}_end"
    taken = {joint.name for joint in joints}
    k = 2
    while name in taken:
        name = f"{joints[parent].name}_end{k}"
        k += 1
    return name


def _motion_header(lines: list[str], motion: int, path: Path) -> tuple[int, float, int]:
    """Frame count, frame time and the index of the first frame line."""
    k = motion + 1
    while k < len(lines) and not lines[k].strip():
        k += 1
    key, _, value = lines[k].partition(":") if k < len(lines) else ("", "", "")
    if key.strip() != "Frames" or not value.strip().isdigit():
        raise FormatError(path, "expected 'Frames: <count>' after MOTION", line=k + 1)
    n_frames = int(value)
    k += 1
    key, _, value = lines[k].partition(":") if k < len(lines) else ("", "", "")
    try:
        frame_time = float(value)
    except ValueError:
        frame_time = np.nan
    if key.strip() != "Frame Time" or not np.isfinite(frame_time) or frame_time <= 0:
        raise FormatError(path, "expected 'Frame Time: <seconds>' (a positive number)", line=k + 1)
    return n_frames, frame_time, k + 1


def _frame_row(values: list[str], n_channels: int, path: Path, line: int) -> np.ndarray:
    """One frame's channel values; a bad one is named by its place in the row (column)."""
    if len(values) != n_channels:
        raise FormatError(
            path, f"{len(values)} values where the hierarchy has {n_channels} channels", line=line
        )
    row = np.empty(n_channels)
    for k, word in enumerate(values):
        try:
            row[k] = float(word)
        except ValueError:
            row[k] = np.nan
        if not np.isfinite(row[k]):
            raise FormatError(path, f"{word!r} is not a finite number", line=line, column=k + 1)
    return row
