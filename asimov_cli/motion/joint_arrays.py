"""The joint table's checks over whole arrays of poses, for long trajectories.

A trajectory can hold hundreds of thousands of poses: checking each in Python
would take seconds. These find the offending pose with numpy, then let
`check_named_positions` (the one definition of a limit) word the message.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from asimov_cli.model.joints import (
    ANKLE_PAIRS,
    ANKLE_PITCH_GAIN,
    ANKLE_PITCH_LIMIT,
    ANKLE_ROLL_GAIN,
    ANKLE_ROLL_LIMIT,
    DEFAULT_LIMITS,
    FLOAT32_SLACK,
    JOINT_NAMES,
    JointLimit,
    JointLimitError,
    check_named_positions,
)

FloatArray = npt.NDArray[np.float64]


def pitch_roll(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Ankle pitch and roll arrays from motor A and B arrays (see `ankle_pitch_roll`)."""
    return (a - b) / (2 * ANKLE_PITCH_GAIN), -(a + b) / (2 * ANKLE_ROLL_GAIN)


def named_ankles(joints: Sequence[int]) -> list[tuple[tuple[int, int], int, int]]:
    """Each ankle pair whose two motors are both in `joints`, with their column numbers."""
    column = {joint: c for c, joint in enumerate(joints)}
    return [
        (pair, column[pair[0]], column[pair[1]])
        for pair in ANKLE_PAIRS
        if pair[0] in column and pair[1] in column
    ]


def _outside(values: FloatArray, limit: JointLimit) -> npt.NDArray[np.bool_]:
    # The same closed, widened interval as JointLimit.contains; NaN counts as outside.
    inside = (values >= limit.low - FLOAT32_SLACK) & (values <= limit.high + FLOAT32_SLACK)
    return ~inside


def first_violation(
    positions: FloatArray,
    joints: Sequence[int],
    limits: Mapping[str, JointLimit | None] | None = None,
) -> tuple[int, str] | None:
    """The first row of `positions` (rows: poses, columns: `joints`) outside a limit.

    Returns (row, message) with the message `check_named_positions` gives for
    that pose, or None when every pose passes.
    """
    table = DEFAULT_LIMITS if limits is None else limits
    bad = np.zeros(positions.shape[0], dtype=bool)
    for c, joint in enumerate(joints):
        limit = table.get(JOINT_NAMES[joint])
        if limit is not None:
            bad |= _outside(positions[:, c], limit)
    for _, col_a, col_b in named_ankles(joints):
        pitch, roll = pitch_roll(positions[:, col_a], positions[:, col_b])
        bad |= _outside(pitch, ANKLE_PITCH_LIMIT) | _outside(roll, ANKLE_ROLL_LIMIT)
    names = [JOINT_NAMES[j] for j in joints]
    for row in np.flatnonzero(bad):
        pose = dict(zip(names, (float(v) for v in positions[row]), strict=True))
        try:
            check_named_positions(pose, table)
        except JointLimitError as error:
            return int(row), str(error)
    return None
