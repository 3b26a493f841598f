"""Helpers for the end-to-end tests and benchmarks: an outside client on the wire, a
synthetic child in front of the "camera", a person's hand on the robot, the default
movement library built once, and naomi deployments (daemon and adapters).

The client knows only the wire contract (ARCHITECTURE.md §3): plain Zenoh sessions and
JSON payloads on ``<prefix>/<robot_id>/…``. It never imports the daemon's code; the
child's body comes from :mod:`models.human` (what a camera would see), turned into the
contract's JSON by :func:`models.body.array_to_frame`.

Run as a module, this file is also a robot adapter process with a hand
(``python -m tests.scenario_helpers robot --config FILE``): the simulated robot adapter
exactly as ``naomi adapter robot --adapter sim`` runs it, plus a test hook — a person
moving the robot's relaxed arms, driven by JSON on ``naomi-test/<robot_id>/hand`` —
because a separate simulator process has no other door for an outside force.
"""

from __future__ import annotations

import argparse
import fcntl
import hashlib
import json
import math
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any, Literal, Protocol

import zenoh

from tests import transitions_seen
from tests.conftest import REPO
from tests.procs import Proc, env

JSON = zenoh.Encoding.APPLICATION_JSON

#: Robot lines' ids as they appear in ``speech/say`` ids (``"<line>-<n>"``).
Record = dict[str, Any]


def now() -> float:
    return time.monotonic()


# --------------------------------------------------------------------------- the client


def open_client(port: int, *, host: str = "127.0.0.1") -> zenoh.Session:
    """A plain Zenoh session in client mode, connected to the daemon's endpoint only."""
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("client"))
    conf.insert_json5("connect/endpoints", json.dumps([f"tcp/{host}:{port}"]))
    conf.insert_json5("listen/endpoints", "[]")
    conf.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(conf)


class Feed:
    """Messages of one key in arrival order, each a dict with ``_at`` (monotonic arrival
    time); waits are positional (``after`` = an index from :meth:`mark`)."""

    def __init__(self, cond: threading.Condition, keep: int | None = None) -> None:
        self._cond = cond
        self.items: list[Record] = []
        self._keep = keep
        self.dropped = 0  # items forgotten when ``keep`` is set

    def add(self, item: Record) -> None:
        with self._cond:
            self.items.append(item)
            if self._keep is not None and len(self.items) > 2 * self._keep:
                cut = len(self.items) - self._keep
                del self.items[:cut]
                self.dropped += cut
            self._cond.notify_all()

    def mark(self) -> int:
        """A position: items after it are the ones that arrive from now on."""
        with self._cond:
            return self.dropped + len(self.items)

    def since(self, after: int = 0) -> list[Record]:
        with self._cond:
            return list(self.items[max(0, after - self.dropped) :])

    def wait(
        self,
        predicate: Callable[[Record], bool],
        timeout: float,
        after: int = 0,
        what: str = "a message",
    ) -> Record:
        """The first item after ``after`` satisfying ``predicate`` (AssertionError with
        what was seen on timeout)."""
        deadline = now() + timeout
        with self._cond:
            while True:
                for item in self.items[max(0, after - self.dropped) :]:
                    if predicate(item):
                        return item
                left = deadline - now()
                if left <= 0:
                    start = max(0, after - self.dropped)

                    def brief(items: list[Record]) -> list[Record]:
                        return [
                            {k: v for k, v in i.items() if k not in ("angles", "names", "_at")}
                            for i in items
                        ]

                    raise AssertionError(
                        f"timed out after {timeout:.0f} s waiting for {what}; last seen: "
                        f"{brief(self.items[start:][-12:])}; just before: "
                        f"{brief(self.items[max(0, start - 6) : start])}"
                    )
                self._cond.wait(min(left, 0.2))


class WireClient:
    """An outside program that knows only the wire contract (Zenoh + JSON).

    It records ``fsm/state``, ``events``, ``speech/say``, ``robot/command`` (times
    only), ``robot/motion``, ``robot/state`` (the last few thousand) and ``errors``; it
    publishes utterances, e-stops and skeleton frames; it queries ``status`` and
    ``movements``.
    """

    def __init__(self, port: int, robot_id: str = "nao", prefix: str = "naomi") -> None:
        self.port = port
        self.robot_id = robot_id
        self.base = f"{prefix}/{robot_id}"
        self.session = open_client(port)
        self._cond = threading.Condition()
        self.states = Feed(self._cond)
        self.events = Feed(self._cond)
        self.says = Feed(self._cond)
        self.commands = Feed(self._cond, keep=2000)
        self.motions = Feed(self._cond)
        self.robot_states = Feed(self._cond, keep=3000)
        self.errors = Feed(self._cond)
        self._subs = [
            self._sub("fsm/state", self.states),
            self._sub("events", self.events),
            self._sub("speech/say", self.says),
            self._sub("robot/command", self.commands, light=True),
            self._sub("robot/motion", self.motions),
            self._sub("robot/state", self.robot_states),
            self._sub("errors", self.errors),
        ]
        self._publishers: dict[str, zenoh.Publisher] = {}
        transitions_seen.register(self, lambda c: [
            (str(x.get("previous")), str(x.get("trigger")), str(x.get("state")))
            for x in c.states.since(0) if "state" in x
        ])

    def _sub(self, suffix: str, feed: Feed, light: bool = False) -> zenoh.Subscriber[None]:
        def handler(sample: zenoh.Sample) -> None:
            at = now()
            try:
                data = json.loads(sample.payload.to_bytes())
            except ValueError:
                data = {"_raw": sample.payload.to_bytes().decode("utf-8", "replace")}
            if light:  # robot/command arrives at the skeleton's rate: keep what is used
                data = {"t": data.get("t"), "n": len(data.get("names", ())),
                        "speed": data.get("speed")}
            data["_at"] = at
            feed.add(data)

        return self.session.declare_subscriber(f"{self.base}/{suffix}", handler)

    def close(self) -> None:
        resources: list[Any] = [*self._subs, *self._publishers.values()]
        for res in resources:
            with suppress(Exception):  # the session may already be gone with the daemon
                res.undeclare()
        self.session.close()

    # publishing ---------------------------------------------------------------

    def publisher(self, suffix: str) -> zenoh.Publisher:
        pub = self._publishers.get(suffix)
        if pub is None:
            from app.bus import congestion_control

            pub = self.session.declare_publisher(
                f"{self.base}/{suffix}",
                encoding=JSON,
                congestion_control=congestion_control(suffix),  # the daemon's policy
            )
            self._publishers[suffix] = pub
        return pub

    def put(self, suffix: str, payload: dict[str, Any]) -> None:
        self.publisher(suffix).put(json.dumps(payload))

    def say(self, text: str, lang: str = "en") -> float:
        """Publish an utterance in ``lang`` (as an ASR would); returns the monotonic send
        time."""
        t = now()
        self.put("speech/heard", {"text": text, "lang": lang, "source": "test"})
        return t

    def estop(self, reason: str = "test") -> float:
        t = now()
        self.put("control/estop", {"t": time.time(), "reason": reason})
        return t

    # queries --------------------------------------------------------------------

    def get(self, suffix: str, timeout: float = 5.0) -> list[Any]:
        out = []
        for reply in self.session.get(f"{self.base}/{suffix}", timeout=timeout):
            if reply.ok is not None:
                out.append(json.loads(reply.ok.payload.to_bytes()))
        return out

    def status(self, timeout: float = 5.0) -> dict[str, Any] | None:
        replies = self.get("status", timeout)
        return replies[0] if replies else None

    def movements(self) -> list[str]:
        replies = self.get("movements")
        assert replies, "no answer to the movements query"
        names: list[str] = replies[0]
        return names

    def wait_ready(self, timeout: float = 60.0, adapters: Sequence[str] = ()) -> dict[str, Any]:
        """Wait until the daemon answers ``status`` with ``adapters`` alive; a status
        round trip also makes sure the daemon knows this client's subscriptions."""
        deadline = now() + timeout
        last: dict[str, Any] | None = None
        while now() < deadline:
            last = self.status(timeout=2.0)
            if last is not None:
                alive = {n for n, a in last.get("adapters", {}).items() if a.get("alive")}
                if set(adapters) <= alive:
                    return last
            time.sleep(0.1)
        raise AssertionError(f"daemon not ready with {list(adapters)} in {timeout} s: {last}")

    # waiting ----------------------------------------------------------------------

    def mark(self) -> dict[str, int]:
        return {
            "states": self.states.mark(),
            "events": self.events.mark(),
            "says": self.says.mark(),
            "motions": self.motions.mark(),
            "commands": self.commands.mark(),
            "robot_states": self.robot_states.mark(),
        }

    def wait_state(
        self, states: str | set[str], timeout: float = 30.0, after: dict[str, int] | None = None
    ) -> Record:
        wanted = {states} if isinstance(states, str) else states
        return self.states.wait(
            lambda s: s.get("state") in wanted, timeout, (after or {}).get("states", 0),
            f"state {sorted(wanted)}",
        )

    def wait_event(
        self,
        kinds: str | set[str],
        timeout: float = 30.0,
        after: dict[str, int] | None = None,
        **fields: Any,
    ) -> Record:
        wanted = {kinds} if isinstance(kinds, str) else kinds
        return self.events.wait(
            lambda e: e.get("kind") in wanted and all(e.get(k) == v for k, v in fields.items()),
            timeout, (after or {}).get("events", 0), f"event {sorted(wanted)} {fields}",
        )

    def wait_line(
        self, line_id: str, timeout: float = 30.0, after: dict[str, int] | None = None
    ) -> Record:
        """The robot saying line ``line_id`` (``speech/say`` ids are ``<line>-<n>``)."""
        return self.says.wait(
            lambda s: str(s.get("id", "")).rsplit("-", 1)[0] == line_id,
            timeout, (after or {}).get("says", 0), f"the robot saying {line_id!r}",
        )

    def answer_yes_if_asked(
        self, movement: str, timeout: float = 30.0, after: dict[str, int] | None = None
    ) -> tuple[Record, bool]:
        """The answer to "do you know this movement?" when ``movement`` is expected:
        ``recognized``, or — when the robot is only fairly sure and asks "Is it
        <movement>?" (``confirm``) — the child's "yes" and the ``recognized`` that
        follows. Returns (the ``recognized``/``unknown`` event, whether it was asked)."""
        first = self.wait_event({"recognized", "unknown", "confirm"}, timeout, after)
        if first["kind"] != "confirm":
            return first, False
        assert first.get("movement") == movement, f"asked about the wrong movement: {first}"
        self.wait_state("confirm", timeout, after)
        self.say("yes")
        return self.wait_event({"recognized", "unknown"}, timeout, after), True

    def state_path(self, after: dict[str, int] | None = None) -> list[str]:
        return [s["state"] for s in self.states.since((after or {}).get("states", 0))]

    def lines_said(self, after: dict[str, int] | None = None) -> list[str]:
        return [
            str(s.get("id", "")).rsplit("-", 1)[0]
            for s in self.says.since((after or {}).get("says", 0))
        ]

    def current_state(self) -> str:
        st = self.status()
        assert st is not None, "the daemon does not answer status"
        return str(st["state"])


# --------------------------------------------------------------------------- robot motion


def angles_of(state: Record, joints: Sequence[str]) -> list[float]:
    names = state.get("names", [])
    index = {n: i for i, n in enumerate(names)}
    return [float(state["angles"][index[j]]) for j in joints if j in index]


def spread(states: Sequence[Record], joints: Sequence[str]) -> float:
    """Largest peak-to-peak excursion (rad) of ``joints`` over ``states``."""
    if not states:
        return 0.0
    rows = [angles_of(s, joints) for s in states]
    rows = [r for r in rows if len(r) == len(joints)]
    if not rows:
        return 0.0
    return float(max(max(col) - min(col) for col in zip(*rows, strict=True)))


def first_motion_after(
    states: Sequence[Record], joints: Sequence[str], since: float, threshold: float
) -> float | None:
    """Arrival time of the first ``robot/state`` at or after ``since`` whose ``joints``
    moved more than ``threshold`` rad from the last state before ``since``."""
    base: list[float] | None = None
    for s in states:
        if s["_at"] < since:
            base = angles_of(s, joints)
            continue
        cur = angles_of(s, joints)
        if base is None:
            base = cur
            continue
        if len(cur) == len(base) and max(abs(a - b) for a, b in zip(cur, base, strict=True)) > (
            threshold
        ):
            return float(s["_at"])
    return None


ARMS = (
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll",
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll",
)


# --------------------------------------------------------------------------- the child


class Child:
    """A synthetic child in front of the sensor, streamed by an outside client.

    A :class:`models.human.Performer` (``idle``: stands still, or moves freely, unless
    told otherwise) pulled by a
    thread and published as contract ``skeleton`` JSON. ``time_scale`` is the daemon's:
    the child lives in the same scaled time as the synthetic skeleton adapter (one frame
    every ``time_scale / rate_hz`` s of wall time, ``t`` advancing ``1 / rate_hz``), so a
    scaled 5 s window holds 5 s of movement.
    """

    def __init__(
        self,
        client: WireClient,
        *,
        height_m: float = 1.2,
        time_scale: float = 1.0,
        rate_hz: float = 30.0,
        seed: int = 7,
        idle: Literal["still", "free"] = "still",
    ) -> None:
        from models.human import Body, Performer

        self.client = client
        self.rate_hz = rate_hz
        self.period = time_scale / rate_hz
        self._performer = Performer(
            Body.from_height(height_m), rate_hz=rate_hz, rng=seed, idle=idle
        )
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._visible = threading.Event()
        self._visible.set()
        self.published = 0
        self.max_gap = 0.0  # longest wall time between two published frames, s
        self.gaps: list[tuple[float, float]] = []  # (monotonic time, gap) over 0.25 s
        self._pub = client.publisher("skeleton")
        self._thread = threading.Thread(target=self._run, name="test-child", daemon=True)
        self._thread.start()

    def perform(self, movement: str, duration_s: float, **variation: Any) -> float:
        """Do ``movement`` for ``duration_s`` (stream seconds) now, then stand still;
        returns the stream time it starts at (see :attr:`time`)."""
        from models.human import Step

        with self._lock:
            self._performer.set_steps([Step(movement, duration_s=duration_s, **variation)])
            return self._performer.time

    @property
    def time(self) -> float:
        """The stream time of the next frame, s (how far the child has got)."""
        with self._lock:
            return self._performer.time

    def still(self) -> None:
        """Stand still from now on (the performer's idle behaviour)."""
        with self._lock:
            self._performer.set_steps([])

    def hide(self) -> None:
        """Leave the sensor's view: nothing is published until :meth:`show`."""
        self._visible.clear()

    def show(self) -> None:
        self._visible.set()
        self.max_gap = 0.0

    @property
    def busy(self) -> bool:
        with self._lock:
            return self._performer.busy

    def wall(self, stream_seconds: float) -> float:
        """Wall-clock seconds of ``stream_seconds`` of the child's time."""
        return stream_seconds * self.period * self.rate_hz

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)

    def _run(self) -> None:
        from models.body import array_to_frame

        deadline = now()
        last: float | None = None
        while not self._stop.is_set():
            with self._lock:
                chunk = self._performer.next(1)
            if self._visible.is_set() and int(chunk.user[0]) != 0:
                joints = array_to_frame(chunk.frames[0])
                if joints:
                    payload = {"t": float(chunk.times[0]), "user": int(chunk.user[0]),
                               "joints": joints}
                    try:
                        self._pub.put(json.dumps(payload))
                        self.published += 1
                        t = now()
                        if last is not None:
                            self.max_gap = max(self.max_gap, t - last)
                            if t - last > 0.25:
                                self.gaps.append((t, t - last))
                        last = t
                    except Exception:  # the session closes under us at the end
                        return
            deadline += self.period
            delay = deadline - now()
            if delay < -0.5:
                deadline = now()
            elif delay > 0:
                self._stop.wait(delay)


# --------------------------------------------------------------------------- a hand


class Hand(Protocol):
    """A person moving the robot's relaxed arms (kinesthetic teaching)."""

    def drag(self, link: str, target: tuple[float, float, float], duration: float) -> None: ...

    def release(self) -> None: ...


class SimHand:
    """A hand on an in-process simulator (:class:`adapters.robot.sim.SimNao`)."""

    def __init__(self, sim: Any) -> None:
        self.sim = sim

    def drag(self, link: str, target: tuple[float, float, float], duration: float) -> None:
        self.sim.drag(link, target, duration, max_force=4.0)

    def release(self) -> None:
        self.sim.release()


HAND_KEY = "naomi-test/{robot_id}/hand"


class ZenohHand:
    """A hand on the robot adapter process of :func:`robot_process_main`."""

    def __init__(self, session: zenoh.Session, robot_id: str = "nao") -> None:
        self.session = session
        self.key = HAND_KEY.format(robot_id=robot_id)

    def drag(self, link: str, target: tuple[float, float, float], duration: float) -> None:
        self.session.put(self.key, json.dumps(
            {"op": "drag", "link": link, "target": list(target), "duration": duration}),
            congestion_control=zenoh.CongestionControl.BLOCK)

    def release(self) -> None:
        self.session.put(self.key, json.dumps({"op": "release"}),
                         congestion_control=zenoh.CongestionControl.BLOCK)


class QiHand:
    """A hand on the NAOqi emulator (its ``NaomiEmulator`` test service, over qi).

    Like a person's hand it is on the robot only while it does something: each touch
    (``drag``, ``release``) opens its own qi session and closes it, so no connection
    sits idle for the length of a module (one such connection was once found dropped
    after the story test, cause unknown; the daemon's own link was fine)."""

    def __init__(self, url: str) -> None:
        self.url = url

    def _touch(self, method: str, *args: Any) -> None:
        import qi

        session = qi.Session()
        try:
            session.connect(self.url)
            getattr(session.service("NaomiEmulator"), method)(*args)
        except RuntimeError as err:
            raise RuntimeError(f"the hand's {method} on {self.url} failed: {err}") from err
        finally:
            session.close()

    def drag(self, link: str, target: tuple[float, float, float], duration: float) -> None:
        self._touch("drag", link, list(target), duration)

    def release(self) -> None:
        self._touch("release")

    def close(self) -> None:
        """Nothing stays open between touches."""


#: Link whose origin a person's hand holds: the simulator's and the emulator's name.
LEFT_WRIST = "l_wrist"
#: Where the hand lifts the left wrist: forward to about shoulder height (torso frame).
LIFT = (0.16, 0.12, 0.10)


# --------------------------------------------------------------------------- the library


def _source_key() -> str:
    """A hash of the code the default library and its classifier are made by."""
    h = hashlib.sha256()
    files = [REPO / rel for rel in ("app/library.py", "models/features.py",
             "models/recognize.py", "models/dbmm.py", "models/generalize.py",
             "models/augment.py", "models/body.py", "app/recognition.py",
             "models/gaps.py", "app/classifier_cache.py", "app/config.py")]
    files += sorted((REPO / "models" / "human").glob("*.py"))
    files += sorted((REPO / "models" / "recognition").glob("*.py"))
    for p in files:
        if p.is_file():
            h.update(p.read_bytes())
    return h.hexdigest()[:12]


_TEMPLATE: dict[str, Path] = {}
_TEMPLATE_LOCK = threading.Lock()


def library_template(workdir: Path, persistent: Path | None = None) -> Path:
    """The default movement library built once per test session: a directory holding
    ``naomi.db`` (the built-in movements) and ``cache/`` (the trained classifier).

    Built with naomi's own code (``MovementLibrary.setup()`` on an empty store) in
    ``workdir``; the classifier cache lives under ``persistent`` when given (e.g. the
    pytest cache, keyed by a hash of the code that makes it), so that a second session
    on the same checkout does not retrain either. Processes sharing ``persistent``
    (pytest-xdist's workers) take turns under a file lock: the first one trains and
    stores the classifier, the others wait and start from its copy."""
    with _TEMPLATE_LOCK:
        if "dir" in _TEMPLATE:
            return _TEMPLATE["dir"]
        if persistent is None:
            root = _build_template(workdir, None)
        else:
            persistent.mkdir(parents=True, exist_ok=True)
            with open(persistent / f"{_source_key()}.lock", "w") as lock:
                fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file is closed
                root = _build_template(workdir, persistent / _source_key())
        _TEMPLATE["dir"] = root
        return root


def _build_template(workdir: Path, keep: Path | None) -> Path:
    """:func:`library_template`'s work in ``workdir``, starting from (and then storing)
    the classifier cache in ``keep`` when given."""
    from app.config import config_from_dict
    from app.library import MovementLibrary
    from app.store import Store

    root = workdir / "library-template"
    root.mkdir(parents=True, exist_ok=True)
    cache = root / "cache"
    if keep is not None:
        keep.mkdir(parents=True, exist_ok=True)
        if cache.exists() or cache.is_symlink():
            cache.unlink() if cache.is_symlink() else shutil.rmtree(cache)
        shutil.copytree(keep, cache)
    cfg = config_from_dict({
        "store": {"path": str(root / "naomi.db")},
        "library": {"builtin": True, "cache": str(cache)},
    })
    with Store(root / "naomi.db") as store:
        MovementLibrary(cfg, store).setup()
    if keep is not None:
        shutil.rmtree(keep, ignore_errors=True)
        shutil.copytree(cache, keep)
    return root


def copy_library(template: Path, dest: Path) -> tuple[Path, Path]:
    """Copy the template into ``dest``; return (store path, cache dir)."""
    dest.mkdir(parents=True, exist_ok=True)
    for f in template.glob("naomi.db*"):
        shutil.copy2(f, dest / f.name)
    shutil.copytree(template / "cache", dest / "cache", dirs_exist_ok=True)
    return dest / "naomi.db", dest / "cache"


# --------------------------------------------------------------------------- configuration


def scenario_config(
    tmp: Path, port: int, library: Path | None, **sections: Any
) -> Path:
    """A config (tests.procs.write_config) on ``port`` with a copy of the default
    library (``library`` = the template; None: an empty store, no built-ins)."""
    from tests.procs import write_config

    extra: dict[str, Any] = {}
    if library is not None:
        store, cache = copy_library(library, tmp / "lib")
        extra = {"store": {"path": str(store)},
                 "library": {"builtin": True, "cache": str(cache)}}
    return write_config(tmp, port, **{**extra, **sections})


# --------------------------------------------------------------------------- processes


@dataclass
class Procs:
    """Processes started by a test, stopped (TERM, then KILL) in reverse order."""

    items: list[Any] = field(default_factory=list)

    def add(self, proc: Any) -> Any:
        self.items.append(proc)
        return proc

    def stop_all(self) -> list[int]:
        codes = []
        for p in reversed(self.items):
            codes.append(p.stop())
        self.items.clear()
        return codes


@contextmanager
def in_process_daemon(config: Path) -> Iterator[Any]:
    """``naomi run`` in this process (its adapters reachable for tests, e.g. the
    simulator behind ``daemon.adapters["robot"].sim``); closed after."""
    from app.config import load_config
    from app.daemon import Daemon

    d = Daemon(load_config(config))
    stop = threading.Event()
    thread: threading.Thread | None = None
    try:
        d.setup()
        thread = threading.Thread(target=d.run, args=(stop,), name="test-daemon", daemon=True)
        thread.start()
        yield d
    finally:
        stop.set()
        if thread is not None:
            thread.join(10)
        d.close()


class HelperProc(Proc):
    """Like :class:`tests.procs.Proc`, for ``python -m tests.scenario_helpers ARGS``."""

    def __init__(self, args: list[str]) -> None:
        self.args = ["scenario_helpers", *args]
        self.popen = subprocess.Popen(
            [sys.executable, "-m", "tests.scenario_helpers", *args],
            cwd=str(REPO), env=env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True,
        )
        self.lines = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()


def robot_process(config: Path) -> HelperProc:
    """The robot adapter process with a hand (see the module docstring), ready."""
    proc = HelperProc(["robot", "--config", str(config)])
    proc.wait_for(lambda line: "robot adapter sim ready" in line, 90)
    return proc


def robot_process_main(config: str) -> int:
    """``python -m tests.scenario_helpers robot --config FILE``."""
    import logging

    from adapters.robot.sim import SimRobot
    from app.bus import Bus
    from app.config import load_config
    from app.wiring import adapter_context, build_adapter

    cfg = load_config(config, ["robot.adapter=sim"])
    logging.basicConfig(level=cfg.log_level, format="%(levelname)s %(name)s: %(message)s")
    stop = threading.Event()

    def handler(signum: int, frame: FrameType | None) -> None:
        stop.set()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)
    bus = Bus(cfg, role="client")
    bus.setup()
    adapter = build_adapter("robot", cfg, bus, adapter_context(cfg))
    assert isinstance(adapter, SimRobot)
    try:
        adapter.setup()
        hand = SimHand(adapter.sim)

        def on_hand(sample: zenoh.Sample) -> None:
            try:
                req = json.loads(sample.payload.to_bytes())
                if req.get("op") == "drag":
                    hand.drag(str(req["link"]), tuple(req["target"]), float(req["duration"]))
                else:
                    hand.release()
            except Exception as err:  # a bad request must not kill the robot
                print(f"hand: bad request ({err})", flush=True)

        bus.subscribe_raw(HAND_KEY.format(robot_id=cfg.robot_id), on_hand)
        print("naomi: robot adapter sim ready (with a test hand)", flush=True)
        while not stop.wait(0.5):
            pass
    finally:
        adapter.close()
        bus.close()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.scenario_helpers")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("robot", help="the sim robot adapter with a test hand")
    r.add_argument("--config", required=True)
    args = p.parse_args(argv)
    if args.cmd == "robot":
        return robot_process_main(args.config)
    return 2


def wait_until(what: str, predicate: Callable[[], bool], timeout: float = 30.0) -> float:
    t0 = now()
    while not predicate():
        if now() - t0 > timeout:
            raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")
        time.sleep(0.02)
    return now() - t0


def percentile(values: Sequence[float], q: float) -> float:
    xs = sorted(values)
    if not xs:
        return math.nan
    k = min(len(xs) - 1, max(0, math.ceil(q / 100 * len(xs)) - 1))
    return xs[k]


if __name__ == "__main__":
    sys.exit(main())
