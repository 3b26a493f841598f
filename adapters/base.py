"""The base of every adapter: the bus it talks through, its lifecycle, the errors.

Every adapter follows the same lifecycle (py_trees style): ``__init__`` takes its settings
and a :class:`BusPort` and does nothing else; ``setup()`` connects and verifies (raising
:class:`NotReady` when it may work later, :class:`FatalAdapterError` when it never will);
then it runs in its own threads until ``close()``.

Adapters never import ``app/``: the daemon (or ``naomi adapter …``) hands them an object
that satisfies :class:`BusPort`, backed by a real Zenoh session; tests may hand them
:class:`RecordingBus`, a real in-memory implementation.
"""

from __future__ import annotations

import platform
import threading
from collections.abc import Callable
from typing import Protocol, TypeVar

from adapters.messages import Message

M = TypeVar("M", bound=Message)


# --------------------------------------------------------------------------- errors


class NaomiError(Exception):
    """Root of naomi's exception tree; vendor errors are translated into these."""


class ConfigError(NaomiError):
    """The configuration is wrong (file, key path and what was expected in the message)."""


class AdapterError(NaomiError):
    """An adapter failed."""


class NotReady(AdapterError):
    """The adapter cannot work now (device absent, robot unreachable) but may later."""


class FatalAdapterError(AdapterError):
    """The adapter can never work with this configuration (bad model path, wrong SDK)."""


class MissingDependency(FatalAdapterError):
    """An optional SDK is not installed; the message names the pip extra to install."""

    def __init__(self, package: str, extra: str, platforms: str | None = None) -> None:
        message = (
            f"{package} is not installed: install it with `pip install 'naomi[{extra}]'` "
            f"(or `make run`, which installs every extra)"
        )
        if platforms is not None:
            here = f"{platform.system()} {platform.machine()}, Python {platform.python_version()}"
            message += (
                f"; {package} is published only for {platforms}, and the extra installs "
                f"nothing elsewhere (this is {here})"
            )
        super().__init__(message)
        self.package = package
        self.extra = extra


# --------------------------------------------------------------------------- ports


class BusPort(Protocol):
    """What an adapter may do on the bus. ``suffix`` is a contract key suffix
    (``skeleton``, ``robot/command``, …); the bus adds ``<prefix>/<robot_id>/``."""

    def publish(self, suffix: str, message: Message) -> None:
        """Publish ``message`` (must be the contract model of ``suffix``)."""

    def subscribe(self, suffix: str, model: type[M], callback: Callable[[M], None]) -> None:
        """Call ``callback`` with every valid payload on ``suffix`` (invalid ones are
        rejected on ``errors``). Callbacks run on a bus thread: they must not block."""

    def declare_alive(self, component: str) -> None:
        """Declare this process's liveliness token for ``component``."""


class Adapter(Protocol):
    """The common lifecycle."""

    def setup(self) -> None: ...

    def close(self) -> None: ...


def import_optional(module: str, extra: str, platforms: str | None = None) -> object:
    """Import an optional SDK lazily, or raise :class:`MissingDependency` naming the
    extra to install (and ``platforms``, where the SDK has wheels, when it has not all)."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise MissingDependency(module, extra, platforms) from err


# --------------------------------------------------------------------------- fake bus


class RecordingBus:
    """An in-memory :class:`BusPort` for tests: delivers publications to local
    subscribers synchronously and records everything published."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.published: list[tuple[str, Message]] = []
        self.alive: set[str] = set()
        self._subs: dict[str, list[Callable[[Message], None]]] = {}

    def publish(self, suffix: str, message: Message) -> None:
        with self._lock:
            self.published.append((suffix, message))
            subs = list(self._subs.get(suffix, ()))
        for cb in subs:
            cb(message)

    def subscribe(self, suffix: str, model: type[M], callback: Callable[[M], None]) -> None:
        def deliver(msg: Message) -> None:
            if isinstance(msg, model):
                callback(msg)

        with self._lock:
            self._subs.setdefault(suffix, []).append(deliver)

    def declare_alive(self, component: str) -> None:
        with self._lock:
            self.alive.add(component)

    def messages(self, suffix: str) -> list[Message]:
        with self._lock:
            return [m for s, m in self.published if s == suffix]


# --------------------------------------------------------------------------- context


class AdapterContext:
    """What the wiring (``app/``) tells an adapter beyond its own settings section.

    ``grammar_phrases`` are the command phrases of the grammar (``fsm/commands.py``),
    handed to speech recognisers so they never keep a second, hand-written list;
    ``grammar_jsgf`` is the same grammar as JSGF text; ``grammar_help`` the phrases
    grouped by intent, each group's first one canonical (help texts). ``time_scale``
    multiplies every wait (1.0 = real time; tests use smaller values). ``speak`` tells
    the robot adapter to voice ``speech/say`` itself (``speech_out: {adapter: robot}``).
    """

    def __init__(
        self,
        *,
        robot_id: str = "nao",
        prefix: str = "naomi",
        lang: str = "en",
        languages: tuple[str, ...] = ("en", "pt"),
        time_scale: float = 1.0,
        speak: bool = False,
        grammar_phrases: tuple[str, ...] = (),
        grammar_jsgf: str = "",
        parse_intent: Callable[[str], tuple[str | None, str | None]] | None = None,
        grammar_help: tuple[tuple[str, tuple[str, ...]], ...] = (),
    ) -> None:
        self.robot_id = robot_id
        self.prefix = prefix
        self.lang = lang
        self.languages = languages
        self.time_scale = time_scale
        self.speak = speak
        self.grammar_phrases = grammar_phrases
        self.grammar_jsgf = grammar_jsgf
        self.parse_intent = parse_intent
        self.grammar_help = grammar_help
