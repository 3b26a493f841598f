"""The movement library: the store, the generaliser, the classifier and retargeting,
behind the machine's :class:`fsm.interfaces.Library` port.

On first start with an empty store naomi creates the original system's movements by
running its own pipeline: synthetic demonstrations (two bodies — a child and an adult —
× three repetitions, as in the thesis) → :func:`models.generalize.generalize` →
signatures in the store (``source="builtin"``). The classifier is trained on many
synthetic people performing those movements (:func:`training_windows`: bodies from a
small child to an adult, speeds, amplitudes, handedness, lead-ins, the noise of a
Kinect v1 skeleton) and, as *background*, on the other movements children make in a
session (kicks, jumps, bows, pointing, drawing in the air…: movements it must know it
does not know). Movements learned since are added to it incrementally; a child's
confirmed answers adapt it to that child. :mod:`app.classifier_cache` keeps it on
disk so that a start takes seconds; ``naomi movements reset`` rebuilds it all.

Its answers are known / ask / unknown by the decision rule of
``app/data/decision-rule.json`` (:mod:`models.recognition.decision`), calibrated on
real people (``naomi eval --dataset kinder-gator --library --fit-decision``) for the
classifier this code builds; when the classifier differs (other settings), the unknown
rule alone answers known or unknown.
"""

from __future__ import annotations

import hashlib
import json
import logging
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adapters.messages import MovementInfo
from app.classifier_cache import ClassifierCache, Taught, code_digest
from app.config import AppConfig
from app.recognition import CLASSIFIER_RATE_HZ, classifier_from_settings
from app.store import Store, StoredMovement
from fsm.commands import normalise_name
from fsm.interfaces import Classification, Demo, Motion
from models.body import JOINTS, N_JOINTS
from models.gaps import fill_nan_columns
from models.generalize import Signature, generalize
from models.nao import IMITATION_JOINTS
from models.retarget import Retargeter

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: Shoulder width of the reference body that body-space signatures are scaled to (m).
REF_SHOULDER_M = 0.35
#: The body-space columns of a signature: torso-relative joint coordinates.
BODY_COLUMNS: tuple[str, ...] = tuple(f"{j}.{a}" for j in JOINTS for a in "xyz")
#: The two demonstrators of each built-in movement (heights in metres) and repetitions.
DEMO_HEIGHTS: tuple[float, ...] = (1.15, 1.72)
DEMO_REPS = 3
#: Synthetic training windows per built-in movement, and per background movement.
TRAIN_PER_MOVEMENT = 40
TRAIN_PER_BACKGROUND = 12
#: Training windows start with the arms out (T-pose) or with free arm motion with these
#: probabilities (whatever the child did before the question; the Kinder-Gator start
#: signal), and last this long (seconds, lead-in included).
TRAIN_LEAD_IN: tuple[float, float] = (0.5, 0.2)
TRAIN_DURATION_S: tuple[float, float] = (3.5, 9.0)
#: Seconds the robot gets to reach a reproduction's first pose.
LEAD_IN_S = 0.8
#: Bumped when the way the library or its classifier is built changes (invalidates caches).
LIBRARY_VERSION = 7
#: The decision rule calibrated on real people for the classifier this code builds.
DECISION_RULE_FILE = Path(__file__).with_name("data") / "decision-rule.json"
#: The user a confirmed answer adapts the classifier to when no child is chosen (for
#: the rest of the daemon's run only).
SESSION_USER = "(this session)"


# --------------------------------------------------------------------------- body arrays


def torso_relative(frames: FloatArray) -> FloatArray:
    """Windows (T, 15, 3) → (T, 45) body-space columns: torso-relative coordinates scaled
    to a reference body (shoulder width :data:`REF_SHOULDER_M`), so that demonstrations
    by a small child and an adult are generalised together. Missing joints are filled by
    linear interpolation over time (a joint never seen stays at the torso)."""
    arr = np.asarray(frames, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[1:] != (N_JOINTS, 3):
        raise ValueError(f"frames must have shape (T, 15, 3), got {arr.shape}")
    torso = fill_nan_columns(arr[:, JOINTS.index("torso"), :])
    rel = (arr - torso[:, None, :]).reshape(arr.shape[0], -1)
    return fill_nan_columns(rel) * (REF_SHOULDER_M / shoulder_width(arr))


def shoulder_width(frames: FloatArray) -> float:
    """Median distance between the shoulders over a window (metres)."""
    left = frames[:, JOINTS.index("left_shoulder"), :]
    right = frames[:, JOINTS.index("right_shoulder"), :]
    d = np.linalg.norm(left - right, axis=1)
    d = d[np.isfinite(d) & (d > 0.05)]
    if d.size == 0:
        raise ValueError("frames: the shoulders are never both tracked (cannot scale the body)")
    return float(np.median(d))


def body_frames(trajectory: FloatArray) -> FloatArray:
    """A body-space signature (T, 45) back to frames (T, 15, 3) (torso at the origin)."""
    return np.asarray(trajectory, dtype=np.float64).reshape(-1, N_JOINTS, 3)


def motion_from_signature(
    stored: StoredMovement, *, mirror: bool, lead_in_s: float = LEAD_IN_S
) -> Motion:
    """The robot trajectory reproducing a stored movement."""
    sig = Signature.from_arrays(stored.signature)
    times = np.asarray(sig.times, dtype=np.float64)
    times = times - times[0] + lead_in_s
    if stored.space == "joint":
        names = tuple(stored.columns)
        angles = np.asarray(sig.trajectory, dtype=np.float64)
    else:
        retarget = Retargeter(mirror=mirror)
        rows = [
            retarget.update(_joint_map(f), float(t))
            for f, t in zip(body_frames(sig.trajectory), sig.times, strict=True)
        ]
        names = tuple(n for n in IMITATION_JOINTS if all(n in r for r in rows))
        angles = np.asarray([[r[n] for n in names] for r in rows], dtype=np.float64)
    return Motion(
        names=names,
        times=tuple(float(t) for t in times),
        angles=tuple(tuple(float(a) for a in row) for row in angles),
    )


def _joint_map(frame: FloatArray) -> dict[str, FloatArray]:
    return {name: frame[i] for i, name in enumerate(JOINTS) if np.isfinite(frame[i]).all()}


def at_rate(frames: FloatArray, times: FloatArray, rate_hz: float) -> FloatArray:
    """A window resampled to ``rate_hz`` (linear, per coordinate; NaN stays missing)
    when its own rate (from ``times``) differs by more than 10 % — a 15 Hz camera's
    window is then what the 30 Hz classifier expects."""
    own = estimate_rate(times, rate_hz)
    t = np.asarray(times, dtype=np.float64)
    if abs(own - rate_hz) <= 0.1 * rate_hz or len(t) < 2:
        return frames
    new_t = np.arange(t[0], t[-1] + 1e-9, 1.0 / rate_hz)
    flat = np.asarray(frames, dtype=np.float64).reshape(len(t), -1)
    out = np.empty((len(new_t), flat.shape[1]))
    for c in range(flat.shape[1]):
        col = flat[:, c]
        ok = np.isfinite(col)
        out[:, c] = np.interp(new_t, t[ok], col[ok]) if ok.sum() >= 2 else np.nan
    return out.reshape(len(new_t), *np.shape(frames)[1:])


def estimate_rate(times: FloatArray, default: float = 30.0) -> float:
    t = np.asarray(times, dtype=np.float64)
    if t.size < 2 or t[-1] <= t[0]:
        return default
    return float((t.size - 1) / (t[-1] - t[0]))


# --------------------------------------------------------------------------- the library


class MovementLibrary:
    """:class:`fsm.interfaces.Library` over the store and the models (thread-safe)."""

    def __init__(self, cfg: AppConfig, store: Store) -> None:
        self.cfg = cfg
        self.store = store
        self._lock = threading.RLock()  # names, motions, store changes
        #: The classifier is changed in place (add_class, rename_class): this lock guards
        #: it apart from ``_lock``, so that names and motions stay available meanwhile.
        self._clf_lock = threading.Lock()
        self._names: list[str] = []
        self._motions: dict[str, Motion] = {}
        self._classifier: Any = None
        # the classifier update of the last learned movement, running after learn()
        self._update: threading.Thread | None = None
        self._after_lock = threading.Lock()
        #: What :meth:`setup` is doing (the daemon's ``status`` while it starts).
        self.doing = "not started"
        self._cache = ClassifierCache(cfg.resolve(cfg.library.cache))
        self._base_key = ""
        #: The child profile of the current session (None: no child chosen); set by
        #: the daemon through :meth:`set_child`.
        self.child: str | None = None

    # lifecycle ---------------------------------------------------------------

    def setup(self) -> None:
        """Create the built-in movements if the store has none; load or train the
        classifier."""
        if self.cfg.library.builtin and not self.store.names():
            self._doing("building the default movement library (first start)")
            t0 = time.perf_counter()
            build_builtin(self.store)
            log.info("built the default movement library in %.1f s", time.perf_counter() - t0)
        self._names = self.store.names()
        if self._names:
            self._doing(f"loading or training the classifier ({len(self._names)} movements)")
        self._classifier = self._load_or_train() if self._names else None
        if self.child:  # chosen before the classifier was ready: their own examples now
            self.set_child(self.child)
        self._doing("warming up")
        self._warm_up()
        self._doing("ready")

    def _doing(self, what: str) -> None:
        self.doing = what
        log.info("movement library: %s", what)

    def _warm_up(self) -> None:
        """Compute every stored movement's motion, generalise two small synthetic
        demonstrations and classify one still window now, so that the first answer and
        the first lesson after start do not pay for them (about 10 ms a motion, 0.9 s
        the first generalisation; first calls also load code and fill caches). A
        movement whose motion cannot be made is logged and left for :meth:`motion` to
        report when asked."""
        for name in self.names():
            try:
                self.motion(name)
            except Exception as err:
                log.warning("movement %r: its motion cannot be made (%s)", name, err)
        # the first generalisation in a process takes ~0.9 s (loading its libraries),
        # the next ones ~15 ms: pay it here, not after a child's last "stop"
        wave = np.sin(np.linspace(0.0, 2.0 * np.pi, 60))[:, None] * np.linspace(0.05, 0.1, 6)
        rng = np.random.default_rng(0)
        demos = [wave + 0.005 * rng.standard_normal(wave.shape) for _ in range(2)]
        try:  # a warm-up that fails only costs the first call its speed
            generalize(demos, rate_hz=CLASSIFIER_RATE_HZ, random_state=0)
            if self._classifier is not None and self._classifier.classes_:
                from models.features import NEUTRAL_POSE

                n = int(2 * CLASSIFIER_RATE_HZ)
                still = np.repeat(NEUTRAL_POSE[None] * 0.35, n, axis=0)
                self.classify(still, np.arange(n) / CLASSIFIER_RATE_HZ)
        except Exception:
            log.warning("warm-up failed; the first answer will be slower", exc_info=True)

    def base_key(self) -> str:
        """What the base classifier (built-ins and background) is made from, hashed."""
        builtin = self._builtin()
        from models.features import FEATURES_VERSION
        from models.recognition import FORMAT_VERSION

        payload = json.dumps(
            {
                "v": LIBRARY_VERSION,
                "features": FEATURES_VERSION,
                "format": FORMAT_VERSION,
                # every recognition setting shapes the classifier
                "recognition": self.cfg.recognition.model_dump(),
                "n": [TRAIN_PER_MOVEMENT, TRAIN_PER_BACKGROUND],
                "background": list(background_kinds()),
                "lead_in": TRAIN_LEAD_IN,
                "duration": TRAIN_DURATION_S,
                "builtin": builtin,
                "code": code_digest(),
            },
            sort_keys=True,
        )
        return hashlib.sha256(payload.encode()).hexdigest()[:16]

    def _builtin(self) -> list[str]:
        """The built-in movements of the store."""
        return sorted(s.name for s in self.store.summaries() if s.source == "builtin")

    def _taught(self) -> list[Taught]:
        """The taught movements the classifier learns (body space), oldest first."""
        out = [
            (s.name, float(s.created), int(s.n_demos))
            for s in self.store.summaries()
            if s.source != "builtin" and s.space == "body" and s.n_demos
        ]
        return sorted(out, key=lambda t: (t[1], t[0]))

    def _load_or_train(self) -> Any:
        key = self.base_key()
        self._base_key = key
        taught = self._taught()
        clf = self._cache.load_current(key, taught) if taught else None
        if clf is not None:
            log.info("classifier loaded (%d taught movements)", len(taught))
            return self._with_rule(clf)
        clf = self._cache.load_base(key) if self._builtin() else None
        if clf is None and self._builtin():
            self._doing("training the classifier (first start: a minute or two)")
            t0 = time.perf_counter()
            clf = train_base(self.store, self.cfg)
            log.info("classifier trained in %.1f s", time.perf_counter() - t0)
            self._cache.save_base(key, clf)
        if clf is None:  # no built-in movements: the taught ones alone, no background
            clf = classifier_from_settings(self.cfg.recognition, rate_hz=CLASSIFIER_RATE_HZ)
        for i, (name, _, _) in enumerate(taught):
            stored = self.store.get(name)
            if stored is None:
                continue
            self._doing(f"adding taught movement {i + 1} of {len(taught)} ({name})")
            clf.add_class(name, [d.reshape(len(d), N_JOINTS, 3) for d in stored.demos])
        if taught:
            self._cache.save_current(key, taught, clf)
        return self._with_rule(clf)

    def _with_rule(self, clf: Any) -> Any:
        """``clf`` with the calibrated decision rule, when it was calibrated for this
        base classifier."""
        path = self.cfg.library.decision_rule
        rule = load_decision_rule(
            self._base_key, self.cfg.resolve(path) if path else DECISION_RULE_FILE
        )
        clf.decision_rule = rule
        # calibrated on the built-in movements: a movement taught from a few
        # demonstrations is answered by the classifier's own unknown rule
        clf.decision_rule_movements = frozenset(self._builtin()) if rule else None
        if rule is None:
            log.warning(
                "no decision rule calibrated for this classifier (settings or code differ "
                "from the shipped ones): answers are known or unknown, without 'is it ...?'"
            )
        return clf

    def _save_current(self) -> None:
        """After a change of the classifier (caller holds ``_clf_lock``)."""
        if self._classifier is not None and self._base_key:
            self._cache.save_current(self._base_key, self._taught(), self._classifier)

    # fsm.interfaces.Library -------------------------------------------------------

    def names(self) -> list[str]:
        with self._lock:
            return list(self._names)

    def classify(self, frames: FloatArray, times: FloatArray) -> Classification:
        window = at_rate(frames, times, CLASSIFIER_RATE_HZ)
        self.wait_updated()  # a movement just learned is known to the answer
        with self._clf_lock:
            clf = self._classifier
            if clf is None or not clf.classes_:
                return Classification(None, None, 0.0)
            r = clf.classify(window, user=self._user())
        return Classification(r.label, r.best, float(r.confidence), r.decision)

    def describe(self, frames: FloatArray, times: FloatArray) -> tuple[str, FloatArray]:
        """The best movement for a window and its decision features (what the decision
        rule answers from; for calibrating it: ``naomi eval --library --fit-decision``)."""
        window = at_rate(frames, times, CLASSIFIER_RATE_HZ)
        self.wait_updated()
        with self._clf_lock:
            clf = self._classifier
            if clf is None:
                raise RuntimeError("the library has no classifier (no movements)")
            r = clf.classify(window, user=self._user())
            return r.best, clf.decision_features([window], user=self._user())[0]

    def decision_feature_names(self) -> tuple[str, ...]:
        """What each of :meth:`describe`'s decision features is."""
        with self._clf_lock:
            clf = self._classifier
            if clf is None:
                raise RuntimeError("the library has no classifier (no movements)")
            return tuple(clf.decision_feature_names)

    def _user(self) -> str:
        return self.child if self.child else SESSION_USER

    def set_child(self, child: str | None) -> None:
        """The child who plays from now on (None: nobody in particular): answers use
        their own confirmed examples (kept in the store with their profile, loaded
        here), and movements learned from now on name them in their provenance
        (``"child"``)."""
        child = child or None
        with self._clf_lock:
            self.child = child
            clf = self._classifier
            if clf is None or child is None:
                return
            clf.forget_user(child)
            kept = self.store.adaptations(child)
            used = 0
            for a in kept:
                if a.movement in clf.movements_:
                    clf.adapt(a.movement, np.asarray(a.frames, dtype=np.float64), user=child)
                    used += 1
        if kept:
            log.info(
                "recognition adapted to %s: %d confirmed windows (%d of movements no "
                "longer known)", child, used, len(kept) - used,
            )

    def wait_updated(self, timeout: float | None = None) -> bool:
        """Wait until the classifier knows every movement learned so far (its update
        runs after :meth:`learn` returns); False if ``timeout`` passed first."""
        thread = self._update
        if thread is not None:
            thread.join(timeout)
            if thread.is_alive():
                return False
        return True

    @property
    def updating(self) -> bool:
        """Whether a learned movement is still being added to the classifier."""
        thread = self._update
        return thread is not None and thread.is_alive()

    def learn(self, demos: Sequence[Demo], name: str | None) -> str:
        if not demos:
            raise ValueError("demos is empty: nothing to learn from")
        spaces = {d.space for d in demos}
        if len(spaces) != 1:
            raise ValueError(f"demos mix spaces {sorted(spaces)}")
        space = demos[0].space
        with self._lock:
            final = normalise_name(name) if name else self._default_name()
        if space == "body":
            columns = BODY_COLUMNS
            arrays = [torso_relative(d.values) for d in demos]
            raw = [np.asarray(d.values, dtype=np.float64).reshape(len(d.values), -1) for d in demos]
        else:
            columns = demos[0].columns
            arrays = [np.asarray(d.values, dtype=np.float64) for d in demos]
            raw = arrays
        rate = float(np.median([estimate_rate(d.times) for d in demos]))
        sig = generalize(arrays, rate_hz=rate, random_state=0)
        source = "kinect" if space == "body" else "kinesthetic"
        self.store.save_movement(
            final,
            source=source,
            space=space,
            columns=columns,
            rate_hz=rate,
            signature=sig.to_arrays(),
            demos=raw,
            provenance={
                "demos": len(demos),
                "durations_s": [round(d.duration, 3) for d in demos],
                "n_components": sig.n_components,
                "n_clusters": sig.n_clusters,
                **({"child": self.child} if self.child else {}),
            },
            replace=True,
        )
        with self._lock:
            self._names = self.store.names()
            self._motions.pop(final, None)
        if space == "body":
            windows = [at_rate(d.values, d.times, CLASSIFIER_RATE_HZ) for d in demos]
            self._start_update(final, windows)
        return final

    def _start_update(self, name: str, windows: list[FloatArray]) -> None:
        """Add ``name`` to the classifier after :meth:`learn` returns: the movement is
        stored and can be reproduced at once while the classifier refits (a second or
        so); :meth:`classify` waits for it."""

        def add() -> None:
            with self._clf_lock:
                if self._classifier is None:
                    self._classifier = classifier_from_settings(self.cfg.recognition)
                elif name in self._classifier.classes_:  # taught again: the store replaced it
                    self._classifier.remove_class(name)
                self._classifier.add_class(name, windows)
                dropped = self._classifier.dropped_background_
                if dropped:
                    log.info(
                        "%r looks like %s, which the classifier had as movements it does "
                        "not know; it no longer counts them so", name,
                        ", ".join(d.lstrip("~") for d in dropped),
                    )
                self._save_current()

        self._after(f"learning {name!r}", add)

    def _after(self, what: str, change: Callable[[], None]) -> None:
        """Run a change of the classifier on a thread of its own, after the changes
        queued before it (so they apply in order); :meth:`wait_updated` waits for all."""
        before: threading.Thread | None = None  # set below, under the lock

        def run() -> None:
            nonlocal before
            if before is not None:
                before.join()
                before = None  # no chain of finished threads kept alive
            t0 = time.perf_counter()
            try:
                change()
            except Exception as err:  # reported; the store is unaffected
                log.error("classifier: %s failed: %s (the store has it; a restart "
                          "retrains the classifier from it)", what, err)
                return
            log.info("classifier: %s done in %.2f s", what, time.perf_counter() - t0)

        with self._after_lock:  # learn (a worker) and rename (the machine) may race
            before = self._update
            thread = threading.Thread(target=run, name="naomi-classifier-update", daemon=True)
            self._update = thread
            thread.start()

    def _default_name(self) -> str:
        taken = set(self._names)
        n = 1
        while f"movement_{n}" in taken:
            n += 1
        return f"movement_{n}"

    def rename(self, old: str, new: str) -> str:
        final = normalise_name(new)
        with self._lock:
            self.store.rename(old, final)
            self._names = self.store.names()
            self._motions.pop(old, None)

        def rename_class() -> None:
            with self._clf_lock:
                clf = self._classifier
                if clf is not None and old in clf.classes_:
                    clf.rename_class(old, final)
                    self._save_current()

        # after any update still learning ``old``; the caller (the machine) never waits
        self._after(f"renaming {old!r} to {final!r}", rename_class)
        return final

    def motion(self, name: str) -> Motion | None:
        with self._lock:
            cached = self._motions.get(name)
        if cached is not None:
            return cached
        stored = self.store.get(name)
        if stored is None:
            return None
        motion = motion_from_signature(stored, mirror=self.cfg.imitation.mirror)
        with self._lock:
            self._motions[name] = motion
        return motion

    def adapt(self, name: str, frames: FloatArray, times: FloatArray) -> None:
        """:meth:`fsm.interfaces.Library.adapt`: the window ``frames`` (T, 15, 3) was
        confirmed to be ``name``: it joins the movement for the current child, kept in
        the store with their profile (with no child chosen: for the rest of this run
        only); no retraining."""
        window = at_rate(frames, times, CLASSIFIER_RATE_HZ)
        t0 = time.perf_counter()
        with self._clf_lock:
            clf = self._classifier
            if clf is None or name not in clf.classes_:
                log.warning("cannot adapt to %r: the classifier does not know it", name)
                return
            clf.adapt(name, window, user=self._user())
        if self.child:  # kept with the child's profile: it holds after a restart
            try:
                self.store.save_adaptation(self.child, name, window.astype(np.float32))
            except Exception as err:  # the answer still adapts for this run
                log.warning("could not keep %s's confirmed %r: %s", self.child, name, err)
        log.info(
            "recognition adapted to %s: %r (%.0f ms)",
            self.child or "this session", name, 1000 * (time.perf_counter() - t0),
        )

    def info(self, name: str) -> MovementInfo | None:
        stored = self.store.get(name)
        if stored is None:
            return None
        sig = stored.signature
        return MovementInfo(
            name=stored.name,
            source=stored.source,
            space=stored.space,
            created=stored.created,
            demos=len(stored.demos),
            rate_hz=stored.rate_hz,
            columns=list(stored.columns),
            times=[float(t) for t in sig["times"]],
            trajectory=np.asarray(sig["trajectory"], dtype=np.float64).tolist(),
            variance=np.asarray(sig["variance"], dtype=np.float64).tolist(),
            provenance=stored.provenance,
        )

    # management over the wire (app.library_control) ---------------------------------

    def delete(self, name: str) -> bool:
        """Delete the stored movement ``name`` (False if there is none); the classifier
        forgets it after the updates queued before."""
        with self._lock:
            if not self.store.delete(name):
                return False
            self._names = self.store.names()
            self._motions.pop(name, None)

        def remove_class() -> None:
            with self._clf_lock:
                clf = self._classifier
                if clf is not None and name in clf.classes_ and len(clf.classes_) > 1:
                    clf.remove_class(name)

        self._after(f"forgetting {name!r}", remove_class)
        return True

    def stored(self, name: str) -> None:
        """``name`` was saved to the store by someone other than :meth:`learn` (an
        imported file): know it from now on; a body-space movement with
        demonstrations is added to the classifier (after the updates queued before)."""
        stored = self.store.get(name)
        if stored is None:
            raise ValueError(f"no movement named {name!r} in the store")
        with self._lock:
            self._names = self.store.names()
            self._motions.pop(name, None)
        if stored.space != "body" or not stored.demos:
            return
        windows = []
        for demo in stored.demos:
            frames = np.asarray(demo, dtype=np.float64).reshape(len(demo), N_JOINTS, 3)
            times = np.arange(len(frames)) / stored.rate_hz
            windows.append(at_rate(frames, times, CLASSIFIER_RATE_HZ))
        self._start_update(name, windows)


# --------------------------------------------------------------------------- building


def builtin_demos(movement: str, seed: int = 0) -> list[FloatArray]:
    """Synthetic demonstrations of a built-in movement: two bodies (a child and an
    adult) × three repetitions, all in one style (same tempo and number of cycles, as
    when a therapist shows the movement and the child copies it) with each
    repetition's own noise and small variations — so that a wave is still a wave
    after generalisation (demonstrations with different numbers of cycles cannot be
    aligned by any warping, and their average no longer waves)."""
    from models.human import Body, perform

    demos = []
    for b, height in enumerate(DEMO_HEIGHTS):
        body = Body.from_height(height)
        for rep in range(DEMO_REPS):
            _, frames = perform(
                movement, body, duration_s=5.0, style=seed + 1000, rng=seed + 100 * b + rep,
            )
            demos.append(frames)
    return demos


def build_builtin(store: Store, seed: int = 0) -> list[str]:
    """Create (or replace) the default movements in ``store``; return their names."""
    from models.human import LIBRARY_MOVEMENTS

    names = []
    for movement in LIBRARY_MOVEMENTS:
        demos = builtin_demos(movement, seed)
        sig = generalize([torso_relative(d) for d in demos], rate_hz=30.0, random_state=0)
        store.save_movement(
            movement,
            source="builtin",
            space="body",
            columns=BODY_COLUMNS,
            rate_hz=30.0,
            signature=sig.to_arrays(),
            demos=[d.reshape(len(d), -1) for d in demos],
            provenance={
                "generator": "models.human",
                "heights_m": list(DEMO_HEIGHTS),
                "repetitions": DEMO_REPS,
                "seed": seed,
                "n_components": sig.n_components,
                "n_clusters": sig.n_clusters,
            },
            replace=True,
        )
        names.append(movement)
    return names


#: Generator movements left out of the base classifier's background: on the tuning
#: participants of Kinder-Gator they drew more of the library movements' performances
#: (adults' small waves) than of the other movements (docs/results-recognition.md).
BACKGROUND_LEFT_OUT: tuple[str, ...] = ("random", "shrug", "arm_circles")


def background_kinds() -> tuple[str, ...]:
    """The movements of the base classifier's background classes ``~kind``."""
    from models.human.vocabulary import NOT_LIBRARY_MOVEMENTS

    return tuple(m for m in NOT_LIBRARY_MOVEMENTS if m not in BACKGROUND_LEFT_OUT)


def training_windows(
    movements: Sequence[str], seed: int = 0
) -> tuple[list[FloatArray], list[str]]:
    """The base classifier's training set: :data:`TRAIN_PER_MOVEMENT` synthetic people
    per movement of ``movements`` and :data:`TRAIN_PER_BACKGROUND` per background
    movement (labelled ``"~kind"``), with lead-ins and the noise of a Kinect v1."""
    from models.human import synthetic_dataset
    from models.human.sensor import KINECT_V1
    from models.recognition.answer import BACKGROUND_PREFIX

    common: dict[str, Any] = {
        "lead_in": TRAIN_LEAD_IN,
        "duration_s": TRAIN_DURATION_S,
        "sensor": KINECT_V1,
        "left_handed": 0.3,
    }
    windows, labels = synthetic_dataset(movements, TRAIN_PER_MOVEMENT, rng=seed, **common)
    bg_w, bg_l = synthetic_dataset(
        background_kinds(),
        TRAIN_PER_BACKGROUND,
        rng=seed + 1,
        label=BACKGROUND_PREFIX + "{}",
        **common,
    )
    return windows + bg_w, labels + bg_l


def train_base(store: Store, cfg: AppConfig, seed: int = 0) -> Any:
    """The base classifier: the built-in movements of ``store`` and the background,
    from synthetic people (:func:`training_windows`)."""
    from models.human import LIBRARY_MOVEMENTS

    builtin = [
        s.name
        for s in store.summaries()
        if s.source == "builtin" and s.name in LIBRARY_MOVEMENTS
    ]
    clf = classifier_from_settings(cfg.recognition, seed, rate_hz=CLASSIFIER_RATE_HZ)
    windows, labels = training_windows(sorted(builtin), seed)
    # every window is another synthetic person already: no augmented variants (five
    # times fewer rows, so that teaching a movement stays well under a second)
    return clf.fit(windows, labels, augment=False)


def train_classifier(store: Store, cfg: AppConfig, seed: int = 0) -> Any:
    """A classifier for every movement in ``store``: the base (:func:`train_base`) and
    every taught movement added from its demonstrations."""
    clf = train_base(store, cfg, seed)
    taught = sorted(
        (s for s in store.summaries() if s.source != "builtin" and s.space == "body"),
        key=lambda s: (s.created, s.name),
    )
    for s in taught:
        stored = store.get(s.name)
        if stored is not None and stored.demos:
            clf.add_class(s.name, [d.reshape(len(d), N_JOINTS, 3) for d in stored.demos])
    return clf


def load_decision_rule(base_key: str, path: Path = DECISION_RULE_FILE) -> Any:
    """The decision rule of ``path`` if it was calibrated for base classifier
    ``base_key`` on the recogniser's decision features, else None (a missing or
    unreadable file, or one of other features, is logged)."""
    from models.recognition.answer import DECISION_FEATURES, readable_rule
    from models.recognition.decision import DecisionRule

    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as err:
        log.warning("decision rule %s unreadable (%s)", path, err)
        return None
    if meta.get("base_key") != base_key:
        return None
    try:
        rule = DecisionRule.from_json(json.dumps(meta["rule"]))
    except (KeyError, ValueError) as err:
        log.warning("decision rule %s unusable (%s)", path, err)
        return None
    if not readable_rule(rule.names):
        log.warning(
            "decision rule %s was fitted on the features %s, the recogniser gives %s and "
            "its class posteriors: not used (refit it with naomi eval --library "
            "--fit-decision)",
            path, list(rule.names), list(DECISION_FEATURES),
        )  # fmt: skip
        return None
    return rule


def rebuild(cfg: AppConfig) -> list[str]:
    """``naomi movements reset``: recreate the built-in movements and drop the cache."""
    with Store(cfg.resolve(cfg.store.path)) as store:
        names = build_builtin(store)
        # the cached classifiers stay: their keys say whether they still fit the store
        lib = MovementLibrary(cfg, store)
        lib.setup()
    return names
