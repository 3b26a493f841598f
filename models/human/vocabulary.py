"""Names: the movements the generator knows and the pose vector's entries."""

from __future__ import annotations

import math
from typing import Final, Literal

#: Every movement the generator knows. The first eight are the default library's
#: movements (names fixed by the contract); ``still`` and ``random`` are behaviours.
MOVEMENTS: Final[tuple[str, ...]] = (
    "goodbye",
    "clapping",
    "raise_arms",
    "bolt",
    "crossed_arms",
    "hands_on_hips",
    "airplane",
    "calibration_pose",
    "still",
    "random",
)
#: The original system's movements (the default movement library).
LIBRARY_MOVEMENTS: Final[tuple[str, ...]] = MOVEMENTS[:8]
#: Movements outside the library, for demonstrations of "a movement the robot does not
#: know" (and for teaching it one): forward punches, arm circles, front-crawl strokes.
EXTRA_MOVEMENTS: Final[tuple[str, ...]] = ("punch", "arm_circles", "swim")
#: Everything a :class:`Step` may name.
ALL_MOVEMENTS: Final[tuple[str, ...]] = MOVEMENTS + EXTRA_MOVEMENTS

Handedness = Literal["right", "left"]

#: Names of the pose vector's entries (angles in radians, offsets in metres).
POSE_FIELDS: Final[tuple[str, ...]] = (
    "walk_right",  # the whole person moved toward their right (m)
    "walk_forward",  # the whole person moved forward (m)
    "turn_left",  # the whole person turned to their left about the vertical (rad)
    "rise",  # the whole person raised (on tiptoe, a hop) (m)
    "knee_right",  # knee flexion, lowers the pelvis (rad)
    "knee_left",
    "shift_right",  # pelvis offset toward the user's right (m)
    "shift_forward",  # pelvis offset forward (m)
    "lean_forward",  # trunk pitch, + = bow forward
    "lean_right",  # trunk roll, + = top toward the user's right
    "twist_left",  # trunk yaw, + = chest turns to the user's left
    "head_pitch",  # + = nod down
    "head_roll",  # + = top of the head toward the user's right
    "right_elev",
    "right_plane",
    "right_rot",
    "right_elbow",
    "left_elev",
    "left_plane",
    "left_rot",
    "left_elbow",
)
N_POSE: Final[int] = len(POSE_FIELDS)
_P: Final[dict[str, int]] = {n: i for i, n in enumerate(POSE_FIELDS)}
#: Index of the first of the four angles of each arm in the pose vector.
ARM_OFFSET: Final[dict[str, int]] = {"right": _P["right_elev"], "left": _P["left_elev"]}
#: The two sides and their lateral sign (+ = the user's right).
_SIDES: Final[tuple[tuple[Handedness, float], ...]] = (("right", 1.0), ("left", -1.0))

#: Joint limits of the arm angles (radians): elev, plane, rot, elbow.
ARM_LIMITS: Final[tuple[tuple[float, float], ...]] = (
    (0.0, math.pi),
    (math.radians(-60.0), math.radians(150.0)),
    (math.radians(-150.0), math.radians(150.0)),
    (0.0, math.radians(150.0)),
)

_DEG: Final[float] = math.pi / 180.0
