"""Soak: a daemon process under 30 Hz skeleton frames and random utterances for minutes.

``naomi run`` (its own process: simulated robot in the daemon, log voice, a copy of the
default movement library) is driven by an outside client that knows only the wire
contract (:class:`tests.scenario_helpers.WireClient`): a synthetic child
(:class:`tests.scenario_helpers.Child`, moving freely, 30 frames per wall second) and a
random stream of utterances, grouped in random *episodes* — "do you know this
movement?" while doing a movement, teaching (name, start/stop demonstrations, "done"),
"show me …" known and unknown names, chatter, "learn by touch", "cancel" at random
moments, freeze/resume, the child leaving the sensor's view — each cut short at random.
Names taught come from a small pool, so the library is replaced, not grown.

After a warm-up (one complete query, lesson, query — which waits for the classifier's
refit after the lesson — and show, so that every code path has been loaded) the
daemon's resident memory (VmRSS) is sampled every 2 s. Printed, one line:
duration, frames, utterances, transitions seen by the client vs published by the daemon
(its ``state A -> B`` log lines) and whether the ``fsm/state`` sequence is consistent
(each message's ``previous`` is the state before it), RSS start/end/growth in MB against
:data:`RSS_BOUND_MB`, and exceptions (tracebacks, ERROR lines) in the daemon's log.

Usage: python bench/soak.py [--minutes 10] [--seed 0] [--time-scale 1.0]
"""

from __future__ import annotations

import argparse
import random
import re
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from tests.conftest import free_port  # noqa: E402
from tests.procs import Proc  # noqa: E402
from tests.scenario_helpers import (  # noqa: E402
    Child,
    WireClient,
    library_template,
    now,
    scenario_config,
)

#: Bound on the daemon's RSS growth over a soak (MB), start = after the warm-up. The
#: daemon's RSS is about 300 MB; 40 MB leaves room for allocator noise and the
#: classifier refits of re-taught movements, and is far below what a leak of one
#: frame, message or timer per frame (18 000 frames in 10 min) would cost.
RSS_BOUND_MB = 40.0
#: Frames per wall second from the child, whatever the time scale.
FRAME_HZ = 30.0
#: Movements the child does (library ones are recognised; others are "unknown").
MOVES = ("goodbye", "clapping", "raise_arms", "bolt", "hands_on_hips", "airplane",
         "punch", "arm_circles", "swim")
#: Names taught (a small pool: re-teaching replaces).
TAUGHT = ("soak wave", "soak punch", "soak swim")
SHOWN = ("goodbye", "clapping", "airplane", "the moonwalk", "soak wave", "soak punch")
CHATTER = ("hello there", "what a nice robot", "hmm", "look at me", "banana",
           "can you dance", "i like trains")
STATE_LINE = re.compile(r"app\.machine_outputs: state (\S+) -> (\S+) \((\S+)\)")
#: Timeouts (seconds before the time scale) in the soak: as configured by default,
#: shorter for listen so that an abandoned lesson does not stall the machine for long.
TIMEOUTS = {"listen": 12.0, "record_demo": 20.0, "kinesthetic": 10.0, "classify": 30.0,
            "learn": 60.0, "reproduce": 30.0, "name": 8.0}
LIBRARY_CACHE = ROOT / "var" / "bench-library"
#: Wall seconds after an utterance with no transition that mean it was ignored.
GRACE = 0.5


def rss_mb(pid: int) -> float:
    """Resident set size of process ``pid`` in MB (Linux /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no VmRSS for pid {pid}")


@dataclass
class SoakResult:
    seconds: float
    frames: int
    utterances: int
    seen: int
    published: int
    consistent: bool
    problems: list[str]
    rss_start: float
    rss_end: float
    rss_max: float
    rss_bound: float
    tracebacks: int
    error_lines: list[str]
    error_events: list[str]
    exit_code: int
    visits: Counter[str] = field(default_factory=Counter)

    @property
    def growth(self) -> float:
        return self.rss_end - self.rss_start

    @property
    def ok(self) -> bool:
        return (
            self.consistent
            and self.seen == self.published
            and self.growth < self.rss_bound
            and self.tracebacks == 0
            and not self.error_lines
            and self.exit_code == 0
        )

    def line(self) -> str:
        verdict = "met" if self.growth < self.rss_bound else "NOT met"
        return (
            f"soak: {self.seconds / 60:.1f} min, {self.frames} frames "
            f"({self.frames / max(self.seconds, 1e-9):.1f} Hz), {self.utterances} utterances; "
            f"transitions seen {self.seen} / published {self.published}, sequence "
            f"{'consistent' if self.consistent else 'INCONSISTENT'}; "
            f"daemon RSS start {self.rss_start:.1f} MB end {self.rss_end:.1f} MB "
            f"(max {self.rss_max:.1f}) growth {self.growth:+.1f} MB (bound {self.rss_bound:.0f} "
            f"MB: {verdict}); exceptions in the daemon's log: {self.tracebacks} tracebacks, "
            f"{len(self.error_lines)} ERROR lines; exit {self.exit_code}; "
            f"states visited {dict(sorted(self.visits.items()))}"
        )


class Driver:
    """The child and the voice of the soak, pacing on what the client sees."""

    def __init__(self, client: WireClient, child: Child, scale: float, rng: random.Random):
        self.c = client
        self.child = child
        self.scale = scale
        self.rng = rng
        self.utterances = 0
        self._said_at = -1e9
        self._said_mark = 0

    def say(self, text: str) -> None:
        self._said_mark = self.c.states.mark()
        self._said_at = self.c.say(text)
        self.utterances += 1

    def state(self) -> str:
        seen = self.c.states.since(0)
        return str(seen[-1]["state"]) if seen else "idle"

    def pause(self, stream_s: float) -> None:
        time.sleep(stream_s * self.scale)

    def until(self, states: set[str], stream_s: float) -> bool:
        """Wait for the machine to be in one of ``states`` — as a result of the last
        utterance: a state from before it counts only once :data:`GRACE` s have passed
        without a transition (the utterance was ignored)."""
        deadline = now() + stream_s * self.scale + 2.0
        while now() < deadline:
            moved = self.c.states.mark() > self._said_mark
            if self.state() in states and (moved or now() - self._said_at > GRACE):
                return True
            time.sleep(0.05)
        return False

    def settle(self) -> None:
        """Back to imitate/idle (cancel or resume what is going on), then a breath."""
        for _ in range(3):
            if self.until({"imitate", "idle"}, 40.0):
                break
            self.say("resume" if self.state() == "stopped" else "cancel")
        self.pause(self.rng.uniform(0.3, 2.0))

    def interrupted(self, p: float = 0.12) -> bool:
        """Now and then, cut an episode short with something else."""
        if self.rng.random() >= p:
            return False
        self.say(self.rng.choice(["cancel", "cancel", "no", "stop", "done",
                                  self.rng.choice(CHATTER)]))
        return True

    # episodes ------------------------------------------------------------------

    def query(self, move: str | None = None) -> None:
        self.child.perform(move or self.rng.choice(MOVES), 8.0, settle=False)
        self.pause(0.8)
        self.say("do you know this movement?")
        if self.interrupted(0.1):
            return
        self.until({"reproduce", "listen", "imitate", "idle"}, 10.0)
        if self.state() == "listen" and self.rng.random() < 0.5:
            self.say(self.rng.choice(["no", "cancel"]))

    def teach(self, complete: bool = False) -> None:
        self.child.still()
        self.say(self.rng.choice(["learn this movement", "let me teach you", "teach"]))
        if not self.until({"listen"}, 5.0):
            return
        if complete or self.rng.random() < 0.7:
            self.say(f"call it {self.rng.choice(TAUGHT)}")
        move = self.rng.choice(MOVES)
        for n in range(3):
            if not complete and self.interrupted():
                return
            self.say(self.rng.choice(["start", "begin", "i'm ready"]))
            self.until({"record_demo"}, 3.0)
            self.child.perform(move, self.rng.uniform(1.5, 3.0), settle=False)
            while self.child.busy:
                time.sleep(0.05)
            if not complete and n == 1 and self.rng.random() < 0.15:
                self.say("done")  # learn from two
                break
            self.say("stop")
            self.until({"listen", "learn"}, 3.0)
        self.until({"reproduce", "imitate", "idle"}, 60.0)

    def show(self, name: str | None = None) -> None:
        self.say(f"show me {name or self.rng.choice(SHOWN)}")
        if self.until({"reproduce"}, 2.0) and self.rng.random() < 0.2:
            self.pause(self.rng.uniform(0.2, 2.0))
            self.say("cancel")

    def chatter(self) -> None:
        for _ in range(self.rng.randint(1, 3)):
            self.say(self.rng.choice(CHATTER))
            self.pause(self.rng.uniform(0.2, 1.0))

    def touch(self) -> None:
        self.say("learn by touch")
        self.until({"kinesthetic"}, 3.0)
        self.pause(self.rng.uniform(0.5, 2.0))
        self.say(self.rng.choice(["stop", "cancel", "done"]))

    def freeze(self) -> None:
        if self.rng.random() < 0.5:
            self.say(self.rng.choice(["freeze", "emergency stop"]))
        else:
            self.c.estop("soak")
        self.until({"stopped"}, 3.0)
        self.pause(self.rng.uniform(0.5, 2.0))
        self.say(self.rng.choice(["resume", "continue"]))

    def leave(self) -> None:
        self.child.hide()
        self.pause(self.rng.uniform(1.0, 5.0))  # user_lost after 3 s (before scaling)
        self.child.show()
        self.child.still()

    def random_episode(self) -> str:
        episodes: list[tuple[str, Callable[[], None], int]] = [
            ("query", self.query, 5), ("teach", self.teach, 3), ("show", self.show, 3),
            ("chatter", self.chatter, 2), ("touch", self.touch, 1),
            ("freeze", self.freeze, 1), ("leave", self.leave, 1),
        ]
        name, fn, _ = self.rng.choices(episodes, weights=[w for *_, w in episodes])[0]
        fn()
        self.settle()
        return name


def check_sequence(states: list[dict[str, object]], initial: str) -> list[str]:
    """Each ``fsm/state``'s ``previous`` is the state before it; problems found."""
    problems = []
    last = initial
    for i, s in enumerate(states):
        if s.get("previous") != last:
            problems.append(f"#{i}: {s.get('previous')} -> {s.get('state')} after {last}")
        last = str(s.get("state"))
    return problems


def soak(
    minutes: float,
    *,
    seed: int = 0,
    time_scale: float = 1.0,
    rss_bound_mb: float = RSS_BOUND_MB,
    library: Path | None = None,
    workdir: Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> SoakResult:
    """Run a soak of ``minutes`` (after the warm-up) and return what it measured."""
    tmp = workdir or Path(tempfile.mkdtemp(prefix="naomi-soak-"))
    if library is None:
        LIBRARY_CACHE.mkdir(parents=True, exist_ok=True)
        library = library_template(tmp, LIBRARY_CACHE)
    port = free_port()
    cfg = scenario_config(
        tmp / "soak", port, library,
        robot={"adapter": "sim"},
        speech_out={"adapter": "log", "print_lines": False},
        fsm={"time_scale": time_scale, "timeouts": TIMEOUTS},
        log_level="INFO",
    )
    rng = random.Random(seed)
    say = progress or (lambda _msg: None)
    daemon = Proc(["run", "--config", str(cfg)])
    client: WireClient | None = None
    child: Child | None = None
    samples: list[tuple[float, float]] = []
    stop_sampling = threading.Event()
    sampler: threading.Thread | None = None
    driver: Driver | None = None
    t0 = t_end = now()
    try:
        daemon.wait_for(lambda line: "daemon ready" in line, 180)
        pid = daemon.popen.pid
        client = WireClient(port)
        st = client.wait_ready(90, adapters=("robot",))
        initial = str(st["state"])
        child = Child(client, time_scale=time_scale, rate_hz=FRAME_HZ * time_scale,
                      seed=seed, idle="free")
        driver = Driver(client, child, time_scale, rng)
        driver.until({"imitate"}, 30.0)
        say("warm-up: a query, a lesson, a query, a show")
        driver.query("goodbye")
        driver.settle()
        driver.teach(complete=True)
        driver.settle()
        # the classifier refits on a thread of its own after ``learned``; a query waits
        # for it (its memory belongs to the warm-up, not to the soak)
        driver.query("clapping")
        driver.settle()
        driver.show("goodbye")
        driver.settle()
        say(f"warm-up done: RSS {rss_mb(pid):.1f} MB")

        def sample() -> None:
            while True:
                try:
                    samples.append((now(), rss_mb(pid)))
                except (OSError, RuntimeError):
                    return
                if stop_sampling.wait(2.0):
                    return

        sampler = threading.Thread(target=sample, name="soak-rss", daemon=True)
        sampler.start()
        frames0, utter0 = child.published, driver.utterances
        t0 = now()
        episodes: Counter[str] = Counter()
        while now() - t0 < minutes * 60.0:
            name = driver.random_episode()
            episodes[name] += 1
            if samples:
                say(f"  {(now() - t0):6.1f} s {name:8s} -> {driver.state():9s} "
                    f"RSS {rss_mb(pid):.1f} MB")
            if len(samples) > 1 and sum(episodes.values()) % 10 == 0:
                say(f"{(now() - t0) / 60:.1f} min: RSS {samples[-1][1]:.1f} MB, "
                    f"episodes {dict(episodes)}")
        t_end = now()
        frames = child.published - frames0
        utterances = driver.utterances - utter0
        child.close()
        time.sleep(1.0)
        samples.append((now(), rss_mb(pid)))
        stop_sampling.set()
        sampler.join(5)
        final = client.status()
        seen_states = client.states.since(0)
        problems = check_sequence(seen_states, initial)
        if final is not None and seen_states and final["state"] != seen_states[-1]["state"]:
            problems.append(f"daemon in {final['state']}, last seen {seen_states[-1]['state']}")
        error_events = [str(e.get("reason")) for e in client.events.since(0)
                        if e.get("kind") == "error"]
    finally:
        stop_sampling.set()
        if child is not None:
            child.close()
        if client is not None:
            client.close()
        code = daemon.stop()
    out = daemon.lines
    published = sum(1 for line in out if STATE_LINE.search(line))
    return SoakResult(
        seconds=t_end - t0,
        frames=frames,
        utterances=utterances,
        seen=len(seen_states),
        published=published,
        consistent=not problems,
        problems=problems[:10],
        rss_start=samples[0][1],
        rss_end=samples[-1][1],
        rss_max=max(r for _, r in samples),
        rss_bound=rss_bound_mb,
        tracebacks=sum(1 for line in out if "Traceback" in line),
        error_lines=[line for line in out if " ERROR " in line or "CRITICAL" in line][:20],
        error_events=error_events,
        exit_code=code,
        visits=Counter(str(s["state"]) for s in seen_states),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-scale", type=float, default=1.0,
                    help="the FSM's time scale (frames stay at 30 Hz of wall time)")
    ap.add_argument("--verbose", action="store_true", help="progress on stderr")
    args = ap.parse_args()

    def progress(msg: str) -> None:
        if args.verbose:
            print(msg, file=sys.stderr, flush=True)

    result = soak(args.minutes, seed=args.seed, time_scale=args.time_scale, progress=progress)
    print(result.line())
    for p in result.problems:
        print(f"  sequence: {p}", file=sys.stderr)
    for line in result.error_lines:
        print(f"  daemon: {line}", file=sys.stderr)
    sys.exit(0 if result.ok else 1)


if __name__ == "__main__":
    main()
