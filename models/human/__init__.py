"""A parametric human in front of a depth sensor, performing naomi's movements.

The package, one module per part: :mod:`~models.human.vocabulary` (names),
:mod:`~models.human.body` (the body), :mod:`~models.human.kinematics` (poses to joint
positions), :mod:`~models.human.signals`, :mod:`~models.human.steps` and the movement
scripts (:mod:`~models.human.moves_library`, :mod:`~models.human.moves_other`,
:mod:`~models.human.moves_body`, :mod:`~models.human.moves_gestures`, with shared pieces
in :mod:`~models.human.scripting`; :mod:`~models.human.moves`),
:mod:`~models.human.sensor` (the sensor model),
:mod:`~models.human.performer` (the streaming user), :mod:`~models.human.performance`
(whole arrays), :mod:`~models.human.dataset` (training sets) and
:mod:`~models.human.realism` (statistics to compare with real recordings).

The synthetic users of naomi: a standing body whose segment lengths follow its height
(a 5-year-old of about 1.1 m to an adult of 1.8 m), seen by a Kinect-like sensor, doing
the original system's movements with the variation real people show (speed, amplitude,
handedness, style, sensor jitter, dropped joints, lost tracking).

Output is the contract's skeleton (:mod:`models.body`): arrays (T, 15, 3) in metres,
Kinect/OpenNI skeleton space (right-handed, y up, z from the sensor toward the user, x to
the sensor's left = the user's right when they face it), NaN for a joint not tracked.

How motion is made
------------------
Motion is generated in *joint space* (a hand that must follow a path — drawing in the
air, swiping, pushing — is put on it by inverse kinematics). A pose is a vector
of :data:`N_POSE` angles and offsets (:data:`POSE_FIELDS`): where the whole person has
moved or turned, the knees' flexion, the pelvis sway, the trunk's forward/side lean and
twist, the head's nod/tilt/turn, per leg whether it is off the floor and how it swings or
where it stepped, shrugged or protracted shoulders, and per arm four angles —

* ``elev`` θ: angle of the upper arm from hanging straight down (0) to straight up (π);
* ``plane`` φ: the plane it is raised in, 0 = to the side (abduction), π/2 = forward
  (flexion), > π/2 = across the body, < 0 = behind;
* ``rot`` ψ: humeral rotation, positive = internal (a bent forearm swings toward the
  belly), negative = external (the forearm turns up/out, as in the "psi" pose);
* ``elbow`` β: elbow flexion, 0 = straight.

Forward kinematics with fixed arm bone lengths turns poses into joint positions
(:func:`pose_to_frames`), so arms never stretch. Planted feet stay where they stand
(or where a step put them) and bent knees lower the hips; a *free* leg (``leg_free``)
leaves the floor, hangs from a hip held by the standing leg and swings by its
``leg_lift`` (hip flexion) and ``leg_out`` (abduction), the transitions blended so that
no joint jumps. Poses that must touch the body (hands
on the hips, arms crossed, hands meeting in a clap) are found by analytic inverse
kinematics (:func:`arm_ik`) and then, like every other key pose, interpolated in joint
space with minimum-jerk timing.

Besides the library's movements, the generator knows everyday movements children and
adults make in a movement-game session that the robot does not know
(:data:`BACKGROUND_MOVEMENTS`, :mod:`~models.human.moves_body`,
:mod:`~models.human.moves_gestures`: kicks, jumps, bows, throws, drawing in the air,
"come here"…), for a classifier's background class; :mod:`~models.human.realism`
compares their statistics with real recordings. A window can start with a lead-in
(:func:`perform`'s ``lead_in``): the T-pose start signal of the Kinder-Gator protocol or
free motion.

A performance follows how a person asked to do something behaves: a reaction delay,
a reach from the current pose, the movement itself (held with small drift, or periodic
at a human tempo), and a return to rest. :class:`Performer` strings such steps into one
continuous stream (the synthetic adapter's source); :func:`perform` and
:func:`scenario` return whole arrays; :func:`synthetic_dataset` makes many varied
performances (bodies from a small child to an adult, speeds, amplitudes, handedness,
sensor noise) for training classifiers.

What a Kinect adds is modelled on the shared Kinder-Gator recordings (:class:`SensorNoise`):
fast jitter, slow skeleton-fit drift that makes bone lengths wobble 4–8 %, dropped
joints, lost tracking; and the fit's systematic habits (:class:`Body`): shoulders that
rise and a torso/hips that are pulled up when the arms go overhead, knees reported
behind the leg line.

Geometry sources: segment ratios are medians of the shared Kinder-Gator recordings
(Kinect v1 joints of 8 children aged 5–9 and 8 adults), where children have relatively
larger heads and shorter legs. The torso joint is placed as the Kinect SDK's "Spine"
(low, on the back) by default; :meth:`Body.random` varies it up to the OpenNI/NITE
torso (mid-trunk), so models trained on it do not depend on the convention.
"""

from __future__ import annotations

from models.human.body import Body, body_hip_width
from models.human.dataset import synthetic_dataset
from models.human.kinematics import (
    arm_ik,
    arm_ik_many,
    arm_vectors,
    pose_to_frames,
    rot_toward,
    rot_toward_many,
)
from models.human.moves import step_poses
from models.human.performance import LeadIn, perform, scenario
from models.human.performer import Chunk, Performer
from models.human.sensor import SensorNoise
from models.human.signals import min_jerk
from models.human.steps import Step, rest_pose
from models.human.vocabulary import (
    ALL_MOVEMENTS,
    ARM_LIMITS,
    ARM_OFFSET,
    BACKGROUND_MOVEMENTS,
    BEHAVIOURS,
    EXTRA_MOVEMENTS,
    LIBRARY_MOVEMENTS,
    MOVEMENTS,
    N_POSE,
    NOT_LIBRARY_MOVEMENTS,
    POSE_FIELDS,
    Handedness,
)

__all__ = [
    "ALL_MOVEMENTS",
    "ARM_LIMITS",
    "ARM_OFFSET",
    "BACKGROUND_MOVEMENTS",
    "BEHAVIOURS",
    "EXTRA_MOVEMENTS",
    "LIBRARY_MOVEMENTS",
    "MOVEMENTS",
    "NOT_LIBRARY_MOVEMENTS",
    "N_POSE",
    "POSE_FIELDS",
    "Body",
    "Chunk",
    "Handedness",
    "LeadIn",
    "Performer",
    "SensorNoise",
    "Step",
    "arm_ik",
    "arm_ik_many",
    "arm_vectors",
    "body_hip_width",
    "min_jerk",
    "perform",
    "pose_to_frames",
    "rest_pose",
    "rot_toward",
    "rot_toward_many",
    "scenario",
    "step_poses",
    "synthetic_dataset",
]
