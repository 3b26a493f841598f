"""The wire contract of naomi (ARCHITECTURE.md §3): payload models and key builders.

Every payload is a UTF-8 JSON object validated by one of the frozen pydantic models here.
Units are SI (metres, radians, seconds). Keys are ``<prefix>/<robot_id>/<suffix>``.

This module imports nothing of the project, so any outside program can use it alone.
"""

from __future__ import annotations

import math
import unicodedata
from collections.abc import Mapping
from typing import Annotated, Any, Final, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator, model_validator

# --------------------------------------------------------------------------- vocabulary

#: The 15 OpenNI joints, in contract order (also the order of the joint axis of windows).
JOINTS: Final[tuple[str, ...]] = (
    "head",
    "neck",
    "torso",
    "left_shoulder",
    "left_elbow",
    "left_hand",
    "right_shoulder",
    "right_elbow",
    "right_hand",
    "left_hip",
    "left_knee",
    "left_foot",
    "right_hip",
    "right_knee",
    "right_foot",
)
JOINT_INDEX: Final[Mapping[str, int]] = {name: i for i, name in enumerate(JOINTS)}

#: NAO H25 joint names accepted in commands and states (body joints plus the two hands).
NAO_JOINTS: Final[tuple[str, ...]] = (
    "HeadYaw",
    "HeadPitch",
    "LShoulderPitch",
    "LShoulderRoll",
    "LElbowYaw",
    "LElbowRoll",
    "LWristYaw",
    "LHand",
    "RShoulderPitch",
    "RShoulderRoll",
    "RElbowYaw",
    "RElbowRoll",
    "RWristYaw",
    "RHand",
    "LHipYawPitch",
    "LHipRoll",
    "LHipPitch",
    "LKneePitch",
    "LAnklePitch",
    "LAnkleRoll",
    "RHipYawPitch",
    "RHipRoll",
    "RHipPitch",
    "RKneePitch",
    "RAnklePitch",
    "RAnkleRoll",
)
_NAO_SET: Final[frozenset[str]] = frozenset(NAO_JOINTS)

#: The interaction states (ARCHITECTURE.md §4); part of the contract.
STATES: Final[tuple[str, ...]] = (
    "idle",
    "imitate",
    "record",
    "classify",
    "reproduce",
    "listen",
    "record_demo",
    "learn",
    "kinesthetic",
    "stopped",
    "confirm",
    # the copy-me game (issue 15): the robot shows, the child copies, the copy is scored
    "game_show",
    "game_copy",
    "game_score",
)

#: The command intents (ARCHITECTURE.md §4); part of the contract.
INTENTS: Final[tuple[str, ...]] = (
    "query",
    "start",
    "stop",
    "done",
    "name",
    "teach",
    "teach_by_touch",
    "show",
    "cancel",
    "yes",
    "no",
    "freeze",
    "resume",
    "play",
    "stop_game",
)

#: Event kinds published on ``events``.
EVENT_KINDS: Final[tuple[str, ...]] = (
    "recognized",
    "unknown",
    "demo_recorded",
    "learned",
    "reproduced",
    "cancelled",
    "timeout",
    "user_found",
    "user_lost",
    "estop",
    "resumed",
    "error",
    "adapter",
    "named",
    "confirm",
    "heard",
    "robot_link",
    "demo_rejected",
    "child",
    "child_added",
    "game_started",
    "game_score",
    "game_ended",
    "deleted",
    "imported",
)

#: Largest accepted payload in bytes (``robot/motion`` has its own, larger limit).
MAX_PAYLOAD: Final[int] = 64 * 1024
MAX_MOTION_PAYLOAD: Final[int] = 1024 * 1024

Vec3 = tuple[float, float, float]
Time = Annotated[float, Field(ge=0.0)]


class Message(BaseModel):
    """Base of every payload: frozen, strict about unknown fields, no NaN or infinity."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


# --------------------------------------------------------------------------- payloads


class SkeletonFrame(Message):
    """One tracked body: ``joints`` maps contract joint names to [x, y, z] in metres.

    Kinect/OpenNI skeleton space: right-handed, y up, z from the sensor toward the user,
    x to the sensor's left. Missing joints (occlusion) are simply absent.
    """

    t: Time
    user: int = Field(default=1, ge=0)
    joints: dict[str, Vec3]
    confidence: dict[str, Annotated[float, Field(ge=0.0, le=1.0)]] | None = None

    @field_validator("joints", "confidence")
    @classmethod
    def _known_joints(cls, value: dict[str, Any] | None) -> dict[str, Any] | None:
        # (written for speed: every frame of the 30 Hz stream passes here)
        if value is not None and not value.keys() <= JOINT_INDEX.keys():
            unknown = sorted(set(value) - JOINT_INDEX.keys())
            raise ValueError(f"unknown joint(s) {unknown}; expected names from {list(JOINTS)}")
        return value

    @field_validator("joints")
    @classmethod
    def _plausible(cls, value: dict[str, Vec3]) -> dict[str, Vec3]:
        for name, (x, y, z) in value.items():
            if not (-100.0 <= x <= 100.0 and -100.0 <= y <= 100.0 and -100.0 <= z <= 100.0):
                raise ValueError(f"joint {name!r} at {[x, y, z]} is over 100 m from the sensor")
        return value


class Utterance(Message):
    """Something heard (or typed): ``text`` is matched against the command grammar."""

    text: str = Field(max_length=1000)
    lang: str | None = Field(default=None, max_length=16)
    confidence: float | None = Field(default=None, ge=0.0, le=1.0)
    source: str | None = Field(default=None, max_length=64)


class Say(Message):
    """The robot speaks ``text`` in ``lang``; ``id`` identifies the line instance."""

    text: str = Field(max_length=2000)
    lang: str = Field(max_length=16)
    id: str = Field(max_length=128)


class Speaking(Message):
    """The TTS side reports the start (``active``) and the end of speech ``id``."""

    t: Time
    id: str = Field(max_length=128)
    active: bool


def _check_nao_names(names: list[str]) -> list[str]:
    unknown = [n for n in names if n not in _NAO_SET]
    if unknown:
        raise ValueError(f"unknown NAO joint(s) {unknown}; expected names from {list(NAO_JOINTS)}")
    if len(set(names)) != len(names):
        raise ValueError(f"joint names repeat in {names}")
    return names


NaoNames = Annotated[
    list[str], AfterValidator(_check_nao_names), Field(min_length=1, max_length=len(NAO_JOINTS))
]


class JointCommand(Message):
    """Stream a target: radians (``LHand``/``RHand``: opening 0–1), ``speed`` ∈ (0, 1]."""

    t: Time
    names: NaoNames
    angles: list[float]
    speed: float = Field(default=0.2, gt=0.0, le=1.0)

    @model_validator(mode="after")
    def _same_length(self) -> JointCommand:
        if len(self.angles) != len(self.names):
            raise ValueError(f"angles has {len(self.angles)} values for {len(self.names)} names")
        for name, angle in zip(self.names, self.angles, strict=True):
            if abs(angle) > 2 * math.pi:
                raise ValueError(f"{name} angle {angle} is beyond ±2π rad")
        return self

    def as_dict(self) -> dict[str, float]:
        return dict(zip(self.names, self.angles, strict=True))


class JointState(Message):
    """Measured joint positions (and stiffness 0–1 when known)."""

    t: Time
    names: NaoNames
    angles: list[float]
    stiffness: list[Annotated[float, Field(ge=0.0, le=1.0)]] | None = None

    @model_validator(mode="after")
    def _same_length(self) -> JointState:
        if len(self.angles) != len(self.names):
            raise ValueError(f"angles has {len(self.angles)} values for {len(self.names)} names")
        for name, angle in zip(self.names, self.angles, strict=True):
            if abs(angle) > 2 * math.pi:
                raise ValueError(f"{name} angle {angle} is beyond ±2π rad")
        if self.stiffness is not None and len(self.stiffness) != len(self.names):
            raise ValueError(
                f"stiffness has {len(self.stiffness)} values for {len(self.names)} names"
            )
        return self

    def as_dict(self) -> dict[str, float]:
        return dict(zip(self.names, self.angles, strict=True))


class SetStiffness(Message):
    """Stiffness per joint, 0 (free, can be moved by hand) … 1 (full torque).

    An addition to ARCHITECTURE.md §3 (key ``robot/stiffness``), used for kinesthetic
    teaching; documented in the README.
    """

    t: Time
    names: NaoNames
    stiffness: list[Annotated[float, Field(ge=0.0, le=1.0)]]

    @model_validator(mode="after")
    def _same_length(self) -> SetStiffness:
        if len(self.stiffness) != len(self.names):
            raise ValueError(
                f"stiffness has {len(self.stiffness)} values for {len(self.names)} names"
            )
        return self


class PlayMotion(Message):
    """A timed trajectory: ``times`` (T,) strictly increasing seconds from the start,
    ``angles`` T rows × len(names) columns."""

    id: str = Field(min_length=1, max_length=128)
    names: NaoNames
    times: list[Annotated[float, Field(gt=0.0, le=600.0)]] = Field(min_length=1)
    angles: list[list[float]]

    @model_validator(mode="after")
    def _shape(self) -> PlayMotion:
        if len(self.angles) != len(self.times):
            raise ValueError(f"angles has {len(self.angles)} rows for {len(self.times)} times")
        for i, row in enumerate(self.angles):
            if len(row) != len(self.names):
                raise ValueError(
                    f"angles row {i} has {len(row)} values for {len(self.names)} names"
                )
            if any(abs(a) > 2 * math.pi for a in row):
                raise ValueError(f"angles row {i} has a value beyond ±2π rad")
        for a, b in zip(self.times, self.times[1:], strict=False):
            if not b > a:
                raise ValueError(f"times must be strictly increasing ({a} then {b})")
        return self


class MotionDone(Message):
    """The robot's answer to a ``PlayMotion`` (``ok`` false with a ``reason`` if cut)."""

    t: Time
    id: str = Field(max_length=128)
    ok: bool
    reason: str | None = Field(default=None, max_length=500)


class EStop(Message):
    """Emergency stop: latches the safety governor at once (outside the FSM queue)."""

    t: Time = 0.0
    reason: str | None = Field(default=None, max_length=500)


class StateChanged(Message):
    """Published after every transition of the interaction state machine."""

    t: Time
    state: Literal[
        "idle",
        "imitate",
        "record",
        "classify",
        "reproduce",
        "listen",
        "record_demo",
        "learn",
        "kinesthetic",
        "stopped",
        "confirm",
        "game_show",
        "game_copy",
        "game_score",
    ]
    previous: str
    trigger: str


EventValue = str | int | float | bool | None | list[str]


class Event(Message):
    """An outcome, with flat extra fields (e.g. ``recognized {movement, confidence}``)."""

    model_config = ConfigDict(frozen=True, extra="allow", allow_inf_nan=False)

    t: Time
    kind: str = Field(min_length=1, max_length=64)

    @model_validator(mode="after")
    def _flat(self) -> Event:
        for key, value in (self.model_extra or {}).items():
            if isinstance(value, dict) or (
                isinstance(value, list) and not all(isinstance(v, str) for v in value)
            ):
                raise ValueError(f"event field {key!r} must be a scalar or a list of strings")
        return self

    def field(self, name: str) -> Any:
        return (self.model_extra or {}).get(name)


class InputRejected(Message):
    """A payload on ``key`` failed validation; ``reason`` says why in words."""

    t: Time
    key: str
    reason: str


class AdapterStatus(Message):
    """One part of the system in ``status``: ``alive`` (its liveliness token is
    declared), ``detail`` (what is wrong, e.g. "unreachable; retrying in 4 s") and, for
    the robot, ``connected`` (its link is up: joint states arrive)."""

    alive: bool
    detail: str | None = None
    connected: bool | None = None


class Status(Message):
    """Answer of the ``status`` queryable. ``state`` is the machine's state, or
    ``starting`` while the daemon starts (then ``doing`` says what it is doing)."""

    state: str
    robot_id: str
    adapters: dict[str, AdapterStatus]
    movements: list[str]
    estop: bool = False
    doing: str | None = None
    #: The child profile of the current session (None: no child chosen) and the session.
    child: str | None = None
    session: int | None = None


class RenameMovement(Message):
    """``control/movement/rename`` (any client → daemon): rename a stored movement.
    Names are normalised as spoken ones ("Big Wave" → ``big_wave``). The daemon
    answers on ``events``: ``named {movement, previous}``, or ``error {reason,
    movement}`` (unknown movement, name taken or invalid, the robot busy teaching)."""

    t: Time = 0.0
    old: str = Field(min_length=1, max_length=200)
    new: str = Field(min_length=1, max_length=200)


class DeleteMovement(Message):
    """``control/movement/delete`` (any client → daemon): delete a stored movement and
    its demonstrations. Answered on ``events``: ``deleted {movement}`` or ``error
    {reason, movement}``."""

    t: Time = 0.0
    name: str = Field(min_length=1, max_length=200)


class MovementInfo(Message):
    """Answer of ``movements/<name>``: metadata and the signature."""

    name: str
    source: Literal["kinect", "kinesthetic", "builtin"]
    space: Literal["body", "joint"]
    created: float
    demos: int
    rate_hz: float
    columns: list[str]
    times: list[float]
    trajectory: list[list[float]]
    variance: list[list[float]]
    provenance: dict[str, Any] = Field(default_factory=dict)


# --------------------------------------------------------------------------- children, sessions


#: Longest child id (characters).
MAX_CHILD_ID: Final[int] = 32


def validate_child_id(value: object) -> str:
    """Return ``value`` if it is a child profile id, else raise ``ValueError`` saying why.

    A short id or nickname (no other personal data is needed): 1 to
    :data:`MAX_CHILD_ID` characters, each a lower-case letter of any alphabet, a digit,
    ``_`` or ``-``, the first a letter or a digit (``ana``, ``joão-2``, ``p07``); in
    Unicode NFC. It is safe as a Zenoh key chunk and a file name.
    """
    if not isinstance(value, str):
        raise ValueError(f"child id must be a string, got {type(value).__name__}")
    if not value:
        raise ValueError("child id is empty")
    if len(value) > MAX_CHILD_ID:
        raise ValueError(
            f"child id {value[:40]!r} is {len(value)} characters long; at most {MAX_CHILD_ID}"
        )
    for ch in value:
        ok = ch in "_-" or ch.isdigit() or (ch.isalpha() and ch == ch.lower())
        if not ok or not ch.isprintable() or ch.isspace():
            hint = unicodedata.normalize("NFC", "_".join(value.lower().split()))
            maybe = (
                f" (did you mean {hint!r}?)"
                if hint and hint != value and _child_id_ok(hint) else ""
            )
            raise ValueError(
                f"child id {value!r} contains {ch!r}: an id is lower-case letters, digits, "
                f"'_' and '-' (e.g. ana or p07){maybe}"
            )
    if value[0] in "_-":
        raise ValueError(f"child id {value!r} must start with a letter or a digit")
    if unicodedata.normalize("NFC", value) != value:
        raise ValueError(f"child id {value!r} is not in Unicode normal form NFC")
    return value


def _child_id_ok(value: str) -> bool:
    try:
        validate_child_id(value)
    except ValueError:
        return False
    return True


ChildId = Annotated[str, AfterValidator(validate_child_id)]
Arm = Literal["left", "right"]


class ChildSummary(Message):
    """A child profile with how many sessions it has and when the last one began."""

    id: str
    display_name: str | None = None
    birth_year: int | None = None
    dominant_arm: Arm | None = None
    notes: str | None = None
    sessions: int = 0
    last_session: float | None = None


class SessionSummary(Message):
    """One session (the daemon's run for one child, or without one): when, and how many
    events, recognitions, questions ("Is it …?"), lessons, reproductions and games."""

    id: int
    child: str | None = None
    started: float
    ended: float | None = None
    events: int = 0
    recognised: int = 0
    asked: int = 0
    taught: int = 0
    reproduced: int = 0
    games: int = 0


class ChildList(Message):
    """Answer of ``children``."""

    children: list[ChildSummary]


class ChildDetail(Message):
    """Answer of ``children/<id>``: the profile and its sessions, newest first."""

    child: ChildSummary
    sessions: list[SessionSummary]


class SessionList(Message):
    """Answer of ``sessions`` (``?child=ID`` filters): newest first, at most 200."""

    sessions: list[SessionSummary]


class SessionDetail(Message):
    """Answer of ``sessions/<id>``: the summary, the measures (range of motion per arm,
    time moving, movements performed, similarities; see ``app.measures``) and the
    copy-me scores."""

    session: SessionSummary
    measures: dict[str, Any]
    game_scores: list[dict[str, Any]]


class Report(Message):
    """Answer of ``report/<child>``: the progress report as one HTML document (figures
    embedded as ``data:`` URIs)."""

    child: str
    html: str


class SetChild(Message):
    """``control/child``: the profile of the child who plays from now on (a new session
    begins for them). The profile must exist."""

    t: Time = 0.0
    child: ChildId


class AddChild(Message):
    """``control/child/add``: create a child profile."""

    t: Time = 0.0
    id: ChildId
    display_name: str | None = Field(default=None, max_length=64)
    birth_year: int | None = Field(default=None, ge=1900, le=2100)
    dominant_arm: Arm | None = None
    notes: str | None = Field(default=None, max_length=2000)


# --------------------------------------------------------------------------- keys

SUFFIX_SKELETON: Final = "skeleton"
SUFFIX_HEARD: Final = "speech/heard"
SUFFIX_SAY: Final = "speech/say"
SUFFIX_SPEAKING: Final = "speech/speaking"
SUFFIX_COMMAND: Final = "robot/command"
SUFFIX_STATE: Final = "robot/state"
SUFFIX_MOTION: Final = "robot/motion"
SUFFIX_MOTION_DONE: Final = "robot/motion/done"
SUFFIX_STIFFNESS: Final = "robot/stiffness"
SUFFIX_ESTOP: Final = "control/estop"
SUFFIX_FSM_STATE: Final = "fsm/state"
SUFFIX_EVENTS: Final = "events"
SUFFIX_ERRORS: Final = "errors"
SUFFIX_STATUS: Final = "status"
SUFFIX_MOVEMENTS: Final = "movements"
SUFFIX_ALIVE: Final = "alive"
SUFFIX_CHILD: Final = "control/child"
SUFFIX_ADD_CHILD: Final = "control/child/add"
SUFFIX_CHILDREN: Final = "children"
SUFFIX_SESSIONS: Final = "sessions"
SUFFIX_REPORT: Final = "report"
SUFFIX_MOVEMENT_RENAME: Final = "control/movement/rename"
SUFFIX_MOVEMENT_DELETE: Final = "control/movement/delete"
#: Queryable: the query's payload is an exchange file (ZIP), its parameters ``name``
#: (store it under this name) and ``replace`` (``true``: replace a movement of that
#: name); the answer is ``{"imported": name}`` or ``{"error": reason}``.
SUFFIX_MOVEMENT_IMPORT: Final = "control/movement/import"
#: Queryable ``movements/<name>/file``: the movement's exchange file (ZIP bytes,
#: ``application/zip``), or an error reply ``{"error": reason}``.
MOVEMENT_FILE: Final = "file"

#: Every published key suffix and the model of its payload.
PAYLOADS: Final[Mapping[str, type[Message]]] = {
    SUFFIX_SKELETON: SkeletonFrame,
    SUFFIX_HEARD: Utterance,
    SUFFIX_SAY: Say,
    SUFFIX_SPEAKING: Speaking,
    SUFFIX_COMMAND: JointCommand,
    SUFFIX_STATE: JointState,
    SUFFIX_MOTION: PlayMotion,
    SUFFIX_MOTION_DONE: MotionDone,
    SUFFIX_STIFFNESS: SetStiffness,
    SUFFIX_ESTOP: EStop,
    SUFFIX_FSM_STATE: StateChanged,
    SUFFIX_EVENTS: Event,
    SUFFIX_ERRORS: InputRejected,
    SUFFIX_CHILD: SetChild,
    SUFFIX_ADD_CHILD: AddChild,
    SUFFIX_MOVEMENT_RENAME: RenameMovement,
    SUFFIX_MOVEMENT_DELETE: DeleteMovement,
}


def max_payload(suffix: str) -> int:
    """Largest accepted payload for ``suffix`` in bytes."""
    return MAX_MOTION_PAYLOAD if suffix == SUFFIX_MOTION else MAX_PAYLOAD


def key(prefix: str, robot_id: str, suffix: str) -> str:
    """``<prefix>/<robot_id>/<suffix>``."""
    return f"{prefix}/{robot_id}/{suffix}"

