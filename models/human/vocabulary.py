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
#: Everyday movements of children and adults in a movement-game session that are not
#: the library's: examples of what the robot does not know (a classifier's background
#: class, with :data:`EXTRA_MOVEMENTS` and ``random``).
BACKGROUND_MOVEMENTS: Final[tuple[str, ...]] = (
    "kick",  # a ball, either leg, once or twice, the arms counter-swinging
    "leg_lift_side",  # one leg lifted out to the side
    "march",  # walking in place: alternating knee lifts, arms swinging
    "run_in_place",  # faster, knees higher, elbows bent, small bounces
    "jump",  # crouch, take off, land; 1-3 jumps
    "jumping_jacks",  # arms over the head while the legs spread, hops
    "bow",  # the trunk forward and back
    "touch_toes",  # a deep forward bend, the hands to the feet
    "lunge",  # a step forward, both knees bending, and back
    "point",  # one straight arm pointing forward, held
    "stop",  # "stop!": an arm forward, palm out
    "push_button",  # an arm pushing forward 1-3 times
    "throw",  # an overhand throw
    "draw",  # a shape or letters drawn in the air with one hand
    "swipe",  # a hand swiping across in front of the body
    "climb_ladder",  # hand over hand overhead, knee lifts
    "beckon",  # "come here": the forearm curling toward the body
    "hands_on_head",
    "scratch_head",
    "shrug",
    "look_around",  # turning the body and the head one way and the other
    "dance",  # free arms with a rhythmic bounce
)
#: Behaviours that are not movements of their own: ``tpose`` (arms straight out to the
#: sides, held — the start signal of the Kinder-Gator recordings' protocol) and the two
#: of :data:`MOVEMENTS` (``still``, ``random``).
BEHAVIOURS: Final[tuple[str, ...]] = ("still", "random", "tpose")
#: Every movement outside the library a training set's background class can hold.
NOT_LIBRARY_MOVEMENTS: Final[tuple[str, ...]] = BACKGROUND_MOVEMENTS + EXTRA_MOVEMENTS + (
    "random",
)
#: Everything a :class:`Step` may name.
ALL_MOVEMENTS: Final[tuple[str, ...]] = (
    MOVEMENTS + EXTRA_MOVEMENTS + BACKGROUND_MOVEMENTS + ("tpose",)
)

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
    # legs (appended, so the entries above keep their indices): a free leg has left the
    # floor (the hips are then held by the other leg); a step moves a planted foot
    "right_leg_free",  # 0 = the foot planted, 1 = the leg hangs from the hip (between: blend)
    "left_leg_free",
    "right_leg_lift",  # hip flexion: the thigh forward from hanging (rad; < 0 = behind)
    "right_leg_out",  # hip abduction: the thigh sideways, away from the midline (rad)
    "left_leg_lift",
    "left_leg_out",
    "right_step_forward",  # a planted foot's place, forward of where it stands at rest (m)
    "right_step_out",  # ... and sideways, away from the midline (m)
    "left_step_forward",
    "left_step_out",
    "shrug",  # both shoulder joints raised (m)
    "head_yaw",  # + = the head turns to the user's left
    "right_protract",  # the shoulder joint brought forward, as in reaching (m)
    "left_protract",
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
