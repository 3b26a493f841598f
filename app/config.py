"""Configuration: ``config.yaml`` loaded into strict pydantic models.

A wrong key or value fails at start-up with a :class:`ConfigError` naming the file, the
dotted path of the key and what was expected — never with a traceback (the CLI prints
the message and exits with status 2).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from adapters.base import ConfigError
from adapters.robot.naoqi import NaoqiSettings
from adapters.robot.sim import SimSettings
from adapters.skeleton.camera import CameraSettings
from adapters.skeleton.replay import ReplaySettings
from adapters.skeleton.synthetic import SyntheticSettings
from adapters.speech.console import ConsoleSettings
from adapters.speech.espeak import EspeakSettings
from adapters.speech.log import LogSettings
from adapters.speech.sphinx import SphinxSettings
from app.web.settings import WebSettings

#: The default configuration file at the repository root.
DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "config.yaml"

LANGS = ("en", "pt")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class NoneSettings(_Strict):
    """``adapter: none``: another process handles this part of the contract."""

    adapter: Literal["none"] = "none"


class RobotVoiceSettings(_Strict):
    """``speech_out: {adapter: robot}``: the robot adapter speaks (NAO's own voice)."""

    adapter: Literal["robot"] = "robot"


SkeletonSection = Annotated[
    SyntheticSettings | ReplaySettings | CameraSettings | NoneSettings,
    Field(discriminator="adapter"),
]
SpeechInSection = Annotated[
    ConsoleSettings | SphinxSettings | NoneSettings, Field(discriminator="adapter")
]
SpeechOutSection = Annotated[
    LogSettings | EspeakSettings | RobotVoiceSettings | NoneSettings,
    Field(discriminator="adapter"),
]
RobotSection = Annotated[SimSettings | NaoqiSettings | NoneSettings, Field(discriminator="adapter")]


class StoreSettings(_Strict):
    path: str = Field(default="var/naomi.db", description="SQLite file (relative: to the config)")


class Timeouts(_Strict):
    """Seconds (before ``fsm.time_scale``) each waiting state waits for the user."""

    listen: float = Field(default=30.0, gt=0.0)
    record_demo: float = Field(default=20.0, gt=0.0)
    kinesthetic: float = Field(default=60.0, gt=0.0)
    classify: float = Field(default=10.0, gt=0.0)
    learn: float = Field(default=30.0, gt=0.0)
    reproduce: float = Field(default=60.0, gt=0.0)
    confirm: float = Field(default=15.0, gt=0.0, description='waiting for "yes" or "no"')
    name: float = Field(
        default=8.0, gt=0.0, description="how long a name is accepted after learning"
    )
    game_score: float = Field(default=10.0, gt=0.0, description="scoring a copy-me copy")


class FsmSettings(_Strict):
    record_seconds: float = Field(default=5.0, gt=0.0, le=60.0)
    demos_to_learn: int = Field(default=3, ge=1, le=20)
    require_calibration: bool = False
    calibration_seconds: float = Field(default=1.0, gt=0.0, le=10.0)
    user_lost_seconds: float = Field(default=3.0, gt=0.0, le=60.0)
    query_window_as_demo: bool = False
    time_scale: float = Field(default=1.0, gt=0.0, le=10.0)
    kinesthetic_hz: float = Field(default=10.0, gt=0.0, le=50.0)
    require_robot: bool = Field(
        default=True,
        description="play only while a robot is connected (false: the machine runs without "
        "one, e.g. to try recognition with robot: none)",
    )
    check_agreement: bool = Field(
        default=True,
        description="ask for another demonstration when one shows a different movement",
    )
    timeouts: Timeouts = Timeouts()


class SessionSettings(_Strict):
    """What a session records for the child's profile (``naomi run --child ID``)."""

    child: str | None = Field(
        default=None, description="the child profile of the first session (None: no child)"
    )
    skeleton_hz: float = Field(default=10.0, gt=0.0, le=60.0,
                               description="rate the skeleton stream is kept at")
    robot_hz: float = Field(default=10.0, gt=0.0, le=60.0,
                            description="rate the robot's joint states are kept at")
    flush_seconds: float = Field(default=1.0, gt=0.0, le=10.0,
                                 description="how often the recordings are written")

    @field_validator("child")
    @classmethod
    def _child_id(cls, value: str | None) -> str | None:
        from adapters.messages import validate_child_id

        return None if value is None else validate_child_id(value)


class GameSettings(_Strict):
    """The copy-me game."""

    movements_per_round: int = Field(default=5, ge=1, le=50)
    copy_seconds: float = Field(default=6.0, gt=0.5, le=60.0,
                                description="how long the child has to copy a movement")
    movements: list[str] = Field(
        default_factory=list,
        description="the movements the game shows (empty: every skeleton-taught movement)",
    )


class ImitationSettings(_Strict):
    mirror: bool = Field(default=True, description="robot as a mirror image of the user")
    speed: float = Field(default=0.3, gt=0.0, le=1.0, description="fraction of max speed")
    min_cutoff_hz: float = Field(default=1.0, gt=0.0, description="One Euro filter")
    beta: float = Field(default=0.3, ge=0.0, description="One Euro filter speed coefficient")
    cpu_latency_us: int | None = Field(
        default=None,
        ge=0,
        le=10_000_000,
        description="Linux PM QoS CPU latency request held while the daemon runs "
        "(/dev/cpu_dma_latency): keeps the CPUs out of idle states slower to leave than "
        "this; 0 = never idle (lowest latency, most power); null = no request",
    )


class RecognitionSettings(_Strict):
    """The movement classifier (``models.recognition.MovementClassifier``), as
    ``app.recognition.classifier_from_settings`` builds it for the daemon and for
    ``naomi eval``. The defaults are the product's; every other parameter defaults to
    the classifier's own default."""

    method: Literal["dbmm", "svm", "nb"] = "dbmm"
    mirror: Literal["none", "one_armed", "all"] = Field(
        default="one_armed",
        description="movements also learned as their mirror image: none, those done "
        "mostly with one arm, all (the former key mirror_one_armed: true/false is "
        "accepted as one_armed/none)",
    )
    moving_pose: bool = Field(
        default=True,
        description="the DBMM's third member: nearest neighbours of per-frame Moving Pose "
        "descriptors (models.recognition.moving_pose)",
    )
    mp_codebook: int = Field(
        default=32,
        ge=0,
        le=4096,
        description="Moving Pose frames kept per movement, as k-means centres (0: every frame, "
        "much slower)",
    )
    facing: bool = Field(default=True, description="normalise the body's facing")
    proportions: bool = Field(default=False, description="standard bone lengths")
    n_augment: int = Field(default=4, ge=0, le=100, description="variants per taught window")
    C: float = Field(default=1.0, gt=0.0, description="SVM regularisation")
    n_sub: int = Field(default=2, ge=0, le=20, description="DBMM sub-windows")
    sub_fraction: float = Field(
        default=0.9, gt=0.0, le=1.0, description="length of a DBMM sub-window (share)"
    )
    smoothing: float = Field(default=0.1, ge=0.0, lt=1.0, description="DBMM prior smoothing")
    dynamic_weights: bool = Field(default=True, description="DBMM dynamic weight update")
    known_recall: float = Field(
        default=0.9, gt=0.0, le=1.0, description="share of known movements the unknown rule accepts"
    )
    cv_folds: int = Field(default=3, ge=2, le=20, description="folds of the held-out calibration")
    n_components: int = Field(default=128, ge=1, le=4096, description="PCA size")
    nb_pooling: float = Field(default=0.8, ge=0.0, le=1.0, description="NB variance pooling")
    svm_view: tuple[str, ...] | None = Field(
        default=None, description="feature blocks the SVM sees (null: all)"
    )
    nb_view: tuple[str, ...] | None = Field(
        default=None, description="feature blocks the NB sees (null: all)"
    )
    mp_novelty: bool = Field(
        default=False, description="the Moving Pose member's frame-distance unknown test"
    )

    @model_validator(mode="before")
    @classmethod
    def _former_mirror_key(cls, data: Any) -> Any:
        if isinstance(data, dict) and "mirror_one_armed" in data:
            if "mirror" in data:
                raise ValueError("give mirror or the former mirror_one_armed, not both")
            data = dict(data)
            data["mirror"] = "one_armed" if data.pop("mirror_one_armed") else "none"
        return data

    @field_validator("svm_view", "nb_view")
    @classmethod
    def _feature_blocks(cls, value: tuple[str, ...] | None) -> tuple[str, ...] | None:
        from models.recognition.extract import check_view

        return check_view(value, "view")


class LibrarySettings(_Strict):
    builtin: bool = Field(default=True, description="create the default movements on first start")
    cache: str = Field(default="var/library", description="cache of the trained classifier")
    decision_rule: str = Field(
        default="",
        description="the decision rule (known / ask / unknown) to answer with: a file "
        "written by naomi eval --library --fit-decision ('': the one shipped)",
    )


class AppConfig(_Strict):
    robot_id: str = Field(default="nao", pattern=r"^[A-Za-z0-9_-]{1,64}$")
    prefix: str = Field(default="naomi", pattern=r"^[A-Za-z0-9_-]{1,64}(/[A-Za-z0-9_-]{1,64})*$")
    lang: Literal["en", "pt"] = "en"
    languages: tuple[Literal["en", "pt"], ...] = ("en", "pt")
    log_level: Literal["DEBUG", "INFO", "WARNING", "ERROR"] = "INFO"
    zenoh: dict[str, Any] = Field(
        default_factory=lambda: {
            "mode": "peer",
            "listen": {"endpoints": ["tcp/127.0.0.1:7447"]},
            "scouting": {"multicast": {"enabled": False}},
        }
    )
    skeleton: SkeletonSection = SyntheticSettings()
    speech_in: SpeechInSection = ConsoleSettings()
    speech_out: SpeechOutSection = LogSettings()
    robot: RobotSection = SimSettings()
    store: StoreSettings = StoreSettings()
    fsm: FsmSettings = FsmSettings()
    imitation: ImitationSettings = ImitationSettings()
    recognition: RecognitionSettings = RecognitionSettings()
    library: LibrarySettings = LibrarySettings()
    sessions: SessionSettings = SessionSettings()
    game: GameSettings = GameSettings()
    web: WebSettings = WebSettings()

    #: Directory relative paths in this config are resolved against (not a YAML key).
    base_dir: Path = Field(default=Path("."), exclude=True)

    @field_validator("languages")
    @classmethod
    def _some_language(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        if not value:
            raise ValueError("at least one language is needed")
        return value

    def resolve(self, path: str) -> Path:
        """A path from this config: ``~`` expanded, relative ones against ``base_dir``."""
        p = Path(path).expanduser()
        return p if p.is_absolute() else (self.base_dir / p)


# --------------------------------------------------------------------------- loading


def _format_loc(loc: tuple[int | str, ...], model_tags: set[str]) -> str:
    parts: list[str] = []
    for item in loc:
        if isinstance(item, str) and item in model_tags and parts:
            continue  # discriminated-union tag inserted by pydantic, not a YAML key
        parts.append(f"[{item}]" if isinstance(item, int) else str(item))
    return ".".join(parts).replace(".[", "[") or "(top level)"


_TAGS = {
    "synthetic",
    "replay",
    "camera",
    "none",
    "console",
    "pocketsphinx",
    "log",
    "espeak",
    "robot",
    "sim",
    "naoqi",
}


def format_validation_error(
    source: str, err: ValidationError, overrides: tuple[str, ...] | list[str] = ()
) -> str:
    """One line per problem: ``<file>: <key.path>: <what was expected> (got <value>)``;
    a problem with a key set by ``--set KEY=VALUE`` names that option instead of the
    file."""
    given = [(a.split("=", 1)[0].strip(), a) for a in overrides if "=" in a]
    lines = []
    for e in err.errors():
        where = _format_loc(tuple(e["loc"]), _TAGS)
        msg = e["msg"]
        if e["type"] == "extra_forbidden":
            msg = "unknown key (not part of the configuration; check the spelling)"
        got = e.get("input")
        if e["type"] == "union_tag_invalid":
            ctx = e.get("ctx", {})
            where = f"{where}.{ctx.get('discriminator', 'adapter')}".replace("'", "")
            msg = f"expected one of {ctx.get('expected_tags')}"
            got = ctx.get("tag")
        elif e["type"] == "union_tag_not_found":
            where = f"{where}.adapter"
            msg = "missing: every adapter section needs `adapter:`"
        shown = "" if e["type"] in ("missing", "extra_forbidden") else f" (got {got!r})"
        if len(shown) > 120:
            shown = shown[:117] + "...)"
        origin = source
        for dotted, assignment in given:
            if where == dotted or where.startswith(dotted + ".") or dotted.startswith(where + "."):
                origin = f"--set {assignment}"
        lines.append(f"{origin}: {where}: {msg}{shown}")
    return "\n".join(lines)


def _apply_override(data: dict[str, Any], assignment: str) -> None:
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment!r}: expected KEY.PATH=VALUE")
    dotted, raw = assignment.split("=", 1)
    try:
        value = yaml.safe_load(raw) if raw else ""
    except yaml.YAMLError as err:
        raise ConfigError(f"--set {assignment!r}: the value is not valid YAML ({err})") from err
    node: dict[str, Any] = data
    keys = dotted.strip().split(".")
    for k in keys[:-1]:
        child = node.get(k)
        if not isinstance(child, dict):
            child = {}
            node[k] = child
        node = child
    # Changing an adapter drops the previous adapter's options.
    if keys[-1] == "adapter" and len(keys) == 2:
        for other in list(node):
            if other != "adapter":
                del node[other]
    node[keys[-1]] = value


def load_config(
    path: str | Path | None = None, overrides: tuple[str, ...] | list[str] = ()
) -> AppConfig:
    """Load ``path`` (default: the repository's ``config.yaml``) with ``KEY=VALUE``
    overrides applied (``robot.adapter=none``, ``fsm.time_scale=0.1``).

    Raises :class:`ConfigError` with a readable, multi-line message.
    """
    p = Path(path) if path is not None else DEFAULT_CONFIG
    source = str(p)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as err:
        raise ConfigError(f"{source}: no such configuration file") from err
    except OSError as err:
        raise ConfigError(f"{source}: cannot read the configuration ({err.strerror})") from err
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ConfigError(f"{source}: not valid YAML: {err}") from err
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping of sections at the top level")
    data = copy.deepcopy(data)
    for assignment in overrides:
        _apply_override(data, assignment)
    return config_from_dict(
        data, source=source, base_dir=p.resolve().parent, overrides=tuple(overrides)
    )


def config_from_dict(
    data: dict[str, Any],
    *,
    source: str = "<config>",
    base_dir: Path | None = None,
    overrides: tuple[str, ...] = (),
) -> AppConfig:
    """Validate an already-parsed configuration mapping (``overrides``: the ``--set``
    assignments applied to it, named in the errors they cause)."""
    if "base_dir" in data:
        raise ConfigError(f"{source}: base_dir: unknown key (not part of the configuration)")
    try:
        cfg = AppConfig.model_validate(data)
    except ValidationError as err:
        raise ConfigError(format_validation_error(source, err, overrides)) from err
    if base_dir is not None:
        cfg = cfg.model_copy(update={"base_dir": base_dir})
    return cfg


def dump_config(cfg: AppConfig) -> str:
    """The configuration as YAML (what ``load_config`` accepts back)."""
    return yaml.safe_dump(cfg.model_dump(mode="json", exclude={"base_dir"}), sort_keys=False)
