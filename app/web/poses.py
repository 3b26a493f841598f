"""The two figures of the live view, in 2D: the child's skeleton and the robot's pose.

Both are drawn from the front with the same 15 joint names (those of the skeleton
contract), so that one list of bones draws either. Coordinates are metres in the
picture plane, x to the right, y up, relative to the figure's torso:

* the child: the skeleton frame's (x, y) minus the torso. With the robot in mirror mode
  (``imitation.mirror``) the child is drawn as in a mirror (the Kinect frame's x, the
  user's right, to the right); otherwise as the camera sees her (x flipped). Either way
  an arm the robot copies is raised on the same side of the screen in both figures.
* the robot, as the child sees it: NAO's arm points by forward kinematics
  (:func:`models.nao.arm_points`, torso frame x forward, y left, z up) projected on
  (y, z), the robot's left on the viewer's right; head, hips and legs are drawn at
  their standing places (the legs do not move in these games).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Final

from models.nao import (
    HIP_OFFSET_Y,
    HIP_OFFSET_Z,
    NECK_OFFSET_Z,
    THIGH_LENGTH,
    TIBIA_LENGTH,
    arm_points,
)

Point = tuple[float, float]
Figure = dict[str, Point]

#: The bones drawn between joints (same names for both figures).
BONES: Final[tuple[tuple[str, str], ...]] = (
    ("head", "neck"),
    ("neck", "torso"),
    ("neck", "left_shoulder"),
    ("left_shoulder", "left_elbow"),
    ("left_elbow", "left_hand"),
    ("neck", "right_shoulder"),
    ("right_shoulder", "right_elbow"),
    ("right_elbow", "right_hand"),
    ("torso", "left_hip"),
    ("left_hip", "left_knee"),
    ("left_knee", "left_foot"),
    ("torso", "right_hip"),
    ("right_hip", "right_knee"),
    ("right_knee", "right_foot"),
    ("left_hip", "right_hip"),
)

#: Where NAO's head is drawn: half a head above the neck joint (m).
HEAD_ABOVE_NECK: Final = 0.06


def _r(v: float) -> float:
    return round(float(v), 3)


def child_figure(joints: Mapping[str, Sequence[float]], *, mirror: bool = True) -> Figure | None:
    """The skeleton frame's joints → 2D points relative to the torso (None without a
    torso or a neck to anchor the figure)."""
    anchor = joints.get("torso") or joints.get("neck")
    if anchor is None or len(anchor) != 3:
        return None
    sign = 1.0 if mirror else -1.0
    out: Figure = {}
    for name, p in joints.items():
        if len(p) == 3:
            out[name] = (_r(sign * (p[0] - anchor[0])), _r(p[1] - anchor[1]))
    return out


def robot_figure(angles: Mapping[str, float]) -> Figure:
    """NAO's joint angles (radians; missing arm joints count as 0) → 2D points of the
    front view, relative to the torso frame's origin."""
    out: Figure = {
        "torso": (0.0, 0.0),
        "neck": (0.0, _r(NECK_OFFSET_Z)),
        "head": (0.0, _r(NECK_OFFSET_Z + HEAD_ABOVE_NECK)),
    }
    for side, prefix in (("L", "left"), ("R", "right")):
        pts = arm_points(angles, side)
        for ours, theirs in (("shoulder", "shoulder"), ("elbow", "elbow"), ("hand", "hand")):
            p = pts[theirs]
            out[f"{prefix}_{ours}"] = (_r(p[1]), _r(p[2]))
        y = HIP_OFFSET_Y if side == "L" else -HIP_OFFSET_Y
        out[f"{prefix}_hip"] = (_r(y), _r(-HIP_OFFSET_Z))
        out[f"{prefix}_knee"] = (_r(y), _r(-HIP_OFFSET_Z - THIGH_LENGTH))
        out[f"{prefix}_foot"] = (_r(y), _r(-HIP_OFFSET_Z - THIGH_LENGTH - TIBIA_LENGTH))
    return out
