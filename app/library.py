"""The movement library: the store, the generaliser, the classifier and retargeting,
behind the machine's :class:`fsm.interfaces.Library` port.

On first start with an empty store naomi creates the original system's movements by
running its own pipeline: synthetic demonstrations (two bodies — a child and an adult —
× three repetitions, as in the thesis) → :func:`models.generalize.generalize` →
signatures in the store (``source="builtin"``). The classifier is trained on many
synthetic variations of those movements (bodies from a small child to an adult, speeds,
amplitudes, handedness, sensor noise) plus the demonstrations of every movement learned
since, and cached (no pickle: the classifier's own array form, keyed by a hash of what
it was trained on). ``naomi movements reset`` rebuilds it all.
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
from app.config import AppConfig
from app.store import Store, StoredMovement
from fsm.commands import normalise_name
from fsm.interfaces import Classification, Demo, Motion
from models.body import JOINTS, N_JOINTS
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
#: Synthetic training windows per built-in movement for the classifier.
TRAIN_PER_MOVEMENT = 40
#: Frame rate the classifier is trained at (the synthetic users' and Kinect's 30 Hz).
CLASSIFIER_RATE_HZ = 30.0
#: Seconds the robot gets to reach a reproduction's first pose.
LEAD_IN_S = 0.8
#: Bumped when the way the library or its classifier is built changes (invalidates caches).
LIBRARY_VERSION = 4


# --------------------------------------------------------------------------- body arrays


def torso_relative(frames: FloatArray) -> FloatArray:
    """Windows (T, 15, 3) → (T, 45) body-space columns: torso-relative coordinates scaled
    to a reference body (shoulder width :data:`REF_SHOULDER_M`), so that demonstrations
    by a small child and an adult are generalised together. Missing joints are filled by
    linear interpolation over time (a joint never seen stays at the torso)."""
    arr = np.asarray(frames, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[1:] != (N_JOINTS, 3):
        raise ValueError(f"frames must have shape (T, 15, 3), got {arr.shape}")
    torso = _fill_nan(arr[:, JOINTS.index("torso"), :])
    rel = (arr - torso[:, None, :]).reshape(arr.shape[0], -1)
    return _fill_nan(rel) * (REF_SHOULDER_M / shoulder_width(arr))


def shoulder_width(frames: FloatArray) -> float:
    """Median distance between the shoulders over a window (metres)."""
    left = frames[:, JOINTS.index("left_shoulder"), :]
    right = frames[:, JOINTS.index("right_shoulder"), :]
    d = np.linalg.norm(left - right, axis=1)
    d = d[np.isfinite(d) & (d > 0.05)]
    if d.size == 0:
        raise ValueError("frames: the shoulders are never both tracked (cannot scale the body)")
    return float(np.median(d))


def _fill_nan(x: FloatArray) -> FloatArray:
    out = np.array(x, dtype=np.float64, copy=True)
    t = np.arange(out.shape[0])
    for c in range(out.shape[1]):
        col = out[:, c]
        ok = np.isfinite(col)
        if ok.all():
            continue
        col[:] = np.interp(t, t[ok], col[ok]) if ok.any() else 0.0
    return out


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

    def _cache_path(self) -> Path:
        return self.cfg.resolve(self.cfg.library.cache)

    def _training_key(self) -> str:
        # Built-in movements are made deterministically by this code (LIBRARY_VERSION):
        # their name is enough, so a fresh store of built-ins reuses the cache.
        items = [
            (s.name, s.source)
            if s.source == "builtin"
            else (s.name, s.source, s.created, s.n_demos)
            for s in self.store.summaries()
        ]
        from models.features import FEATURES_VERSION
        from models.recognize import FORMAT_VERSION

        payload = json.dumps(
            {
                "v": LIBRARY_VERSION,
                "features": FEATURES_VERSION,
                "format": FORMAT_VERSION,
                # every recognition setting shapes the classifier
                "recognition": self.cfg.recognition.model_dump(),
                "n": TRAIN_PER_MOVEMENT,
                "movements": items,
            },
            sort_keys=True,
        )
        return hashlib.sha256(payload.encode()).hexdigest()[:16]

    def _load_or_train(self) -> Any:
        from models.recognize import MovementClassifier

        key = self._training_key()
        path = self._cache_path() / f"classifier-{key}.npz"
        if path.is_file():
            try:
                with np.load(path, allow_pickle=False) as data:
                    clf = MovementClassifier.from_arrays(dict(data))
                log.info("classifier loaded from %s", path)
                return clf
            except (OSError, ValueError, KeyError) as err:
                log.warning("classifier cache %s unusable (%s); retraining", path, err)
        t0 = time.perf_counter()
        clf = train_classifier(self.store, self.cfg)
        log.info("classifier trained in %.1f s", time.perf_counter() - t0)
        self._save_classifier(clf, path)
        return clf

    def _save_classifier(self, clf: Any, path: Path) -> None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            for old in path.parent.glob("classifier-*.npz"):
                old.unlink(missing_ok=True)
            tmp = path.with_suffix(".tmp.npz")
            np.savez(tmp, **clf.to_arrays())
            tmp.replace(path)
        except OSError as err:
            log.warning("could not cache the classifier at %s: %s", path, err)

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
            label, best, confidence = clf.classify(window)
        return Classification(label, best, float(confidence))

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
                    self._classifier = new_classifier(self.cfg)
                elif name in self._classifier.classes_:  # taught again: the store replaced it
                    self._classifier.remove_class(name)
                self._classifier.add_class(name, windows)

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
        confirmed to be ``name``. For now only logged (adaptation comes with issue 12)."""
        log.info("movement %r confirmed on a window of %d frames (%.1f s); recognition is "
                 "not adapted yet", name, len(frames),
                 float(times[-1] - times[0]) if len(times) > 1 else 0.0)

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


def new_classifier(cfg: AppConfig, seed: int = 0) -> Any:
    """An untrained classifier as the configuration asks."""
    from models.recognize import MovementClassifier

    return MovementClassifier(
        method=cfg.recognition.method,
        random_state=seed,
        mirror="one_armed" if cfg.recognition.mirror_one_armed else "none",
        moving_pose=cfg.recognition.moving_pose,
        mp_codebook=cfg.recognition.mp_codebook,
    )


def train_classifier(store: Store, cfg: AppConfig, seed: int = 0) -> Any:
    """A classifier for every movement in ``store``: built-ins from many synthetic
    variations, learned movements from their demonstrations (augmented)."""
    from models.human import LIBRARY_MOVEMENTS, synthetic_dataset

    names = store.names()
    builtin = [
        n
        for n in names
        if n in LIBRARY_MOVEMENTS and (s := store.get(n)) is not None and s.source == "builtin"
    ]
    clf = new_classifier(cfg, seed)
    if builtin:
        windows, labels = synthetic_dataset(builtin, TRAIN_PER_MOVEMENT, rng=seed)
        clf.fit(windows, labels)
    for name in names:
        if name in builtin:
            continue
        stored = store.get(name)
        if stored is None or stored.space != "body" or not stored.demos:
            continue
        clf.add_class(name, [d.reshape(len(d), N_JOINTS, 3) for d in stored.demos])
    return clf


def rebuild(cfg: AppConfig) -> list[str]:
    """``naomi movements reset``: recreate the built-in movements and drop the cache."""
    cache = cfg.resolve(cfg.library.cache)
    with Store(cfg.resolve(cfg.store.path)) as store:
        names = build_builtin(store)
        for old in cache.glob("classifier-*.npz") if cache.is_dir() else []:
            old.unlink(missing_ok=True)
        lib = MovementLibrary(cfg, store)
        lib.setup()
    return names
