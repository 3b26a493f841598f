"""A continuous skeleton stream of one synthetic user."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from models.body import N_JOINTS, FloatArray
from models.human.body import Body
from models.human.kinematics import pose_to_frames
from models.human.moves import step_poses
from models.human.sensor import (
    _DRIFT_WEIGHT,
    _DROP_WEIGHT_N,
    CONTACT_LIMBS,
    CONTACT_M,
    CONTACT_TRUNK,
    SensorNoise,
    _SensorState,
)
from models.human.steps import Step, rest_pose
from models.human.vocabulary import ALL_MOVEMENTS, LIBRARY_MOVEMENTS, N_POSE


@dataclass(frozen=True)
class Chunk:
    """Frames pulled from a :class:`Performer`: ``times`` (T,) seconds since the stream
    began, ``frames`` (T, 15, 3) (all-NaN while tracking is lost), ``user`` (T,) the
    tracked user's id (0 while lost), ``movement`` the movement of each frame."""

    times: FloatArray
    frames: FloatArray
    user: np.ndarray
    movement: tuple[str, ...]

    @property
    def tracked(self) -> np.ndarray:
        """(T,) bool: a body is in the frame."""
        return np.asarray(np.isfinite(self.frames).any(axis=(1, 2)))


class Performer:
    """A continuous skeleton stream of one synthetic user.

    Steps (:class:`Step`) are queued with :meth:`play` / :meth:`set_steps`; frames are
    pulled with :meth:`next`. Each step starts from the pose the previous one ended in,
    so sequences are smooth. When the queue is empty the user does ``idle``: ``"still"``
    (stands, breathing and swaying) or ``"free"`` (free arm motion, pauses and, now and
    then, one of the library movements — a child waiting for the game).

    Not thread-safe: one thread pulls frames; guard with a lock to steer it from another.
    """

    def __init__(
        self,
        body: Body,
        *,
        rate_hz: float = 30.0,
        noise: SensorNoise | None = None,
        rng: np.random.Generator | int | None = None,
        idle: Literal["still", "free"] = "still",
        idle_movements: Sequence[str] = LIBRARY_MOVEMENTS,
    ) -> None:
        if not (math.isfinite(rate_hz) and 1.0 <= rate_hz <= 240.0):
            raise ValueError(f"rate_hz must be in [1, 240], got {rate_hz}")
        if idle not in ("still", "free"):
            raise ValueError(f"idle must be 'still' or 'free', got {idle!r}")
        bad = [m for m in idle_movements if m not in ALL_MOVEMENTS]
        if bad:
            raise ValueError(f"idle_movements has unknown movement(s) {bad}")
        self.rate_hz = float(rate_hz)
        self.noise = noise if noise is not None else SensorNoise()
        self.idle = idle
        self.idle_movements = tuple(idle_movements)
        self._rng = np.random.default_rng(rng)
        self._body = body
        self._rest = rest_pose(self._rng)
        self._pose = self._rest.copy()
        self._queue: deque[Step] = deque()
        self._buf: FloatArray = np.zeros((0, N_JOINTS, 3))
        self._buf_pose: FloatArray = np.zeros((0, N_POSE))
        self._buf_name = "still"
        self._pos = 0
        self._frame_no = 0
        self._user = 1
        self._sensor = _SensorState()
        self._rho = 0.6 ** (30.0 / self.rate_hz)
        self._jitter_weight = self.noise.jitter_weights()
        self._rho_drift = math.exp(-1.0 / (1.0 * self.rate_hz))
        self.current: Step | None = None

    # ------------------------------------------------------------------ steering

    @property
    def body(self) -> Body:
        return self._body

    @property
    def user(self) -> int:
        return self._user

    @property
    def time(self) -> float:
        """Stream time of the next frame (s)."""
        return self._frame_no / self.rate_hz

    @property
    def busy(self) -> bool:
        """True while a queued (not idle) step is playing or waiting."""
        return bool(self._queue) or (self.current is not None and self._pos < len(self._buf))

    def play(self, step: Step, *, now: bool = True) -> None:
        """Do ``step`` — at once (``now``: drop the queue and cut the current step,
        continuing smoothly from the present pose) or after what is queued."""
        if now:
            self._queue.clear()
            self._cut()
        self._queue.append(step)

    def set_steps(self, steps: Sequence[Step]) -> None:
        """Replace everything to do by ``steps``, starting now."""
        self._queue.clear()
        self._cut()
        self._queue.extend(steps)

    def lose_tracking(self, duration_s: float) -> None:
        """The sensor loses the user for ``duration_s`` (the motion goes on)."""
        if not (math.isfinite(duration_s) and duration_s >= 0):
            raise ValueError(f"duration_s must be >= 0, got {duration_s}")
        self._lose(round(duration_s * self.rate_hz))

    def _lose(self, frames: int) -> None:
        if frames > 0:
            if self._sensor.lost == 0:
                self._user += 1  # a re-found user gets a new id, as with OpenNI
            self._sensor.lost = max(self._sensor.lost, frames)

    def _cut(self) -> None:
        if self._pos > 0:
            self._pose = self._buf_pose[self._pos - 1]
        self._buf = self._buf[:0]
        self._buf_pose = self._buf_pose[:0]
        self._pos = 0
        self.current = None

    # ------------------------------------------------------------------ frames

    def _idle_step(self) -> Step:
        g = self._rng
        if self.idle == "still":
            return Step("still", duration_s=10.0)
        r = g.random()
        if r < 0.25 and self.idle_movements:
            return Step(
                str(g.choice(self.idle_movements)),
                duration_s=float(g.uniform(3.0, 6.0)),
                speed=float(g.uniform(0.8, 1.25)),
                amplitude=float(g.uniform(0.8, 1.1)),
                handedness="right" if g.random() < 0.85 else "left",
            )
        if r < 0.45:
            return Step("still", duration_s=float(g.uniform(2.0, 6.0)))
        return Step(
            "random", duration_s=float(g.uniform(4.0, 12.0)), speed=float(g.uniform(0.7, 1.2))
        )

    def _start_next(self) -> None:
        from_queue = bool(self._queue)
        step = self._queue.popleft() if from_queue else self._idle_step()
        if step.height_m is not None and abs(step.height_m - self._body.height_m) > 1e-9:
            b = self._body
            self._body = replace(
                Body.from_height(step.height_m, self._rng),
                distance_m=b.distance_m,
                lateral_m=b.lateral_m,
                facing_rad=b.facing_rad,
                sensor_height_m=b.sensor_height_m,
                sensor_tilt_rad=b.sensor_tilt_rad,
                torso_fraction=b.torso_fraction,
            )
            self._rest = rest_pose(self._rng)
            self._pose = self._rest.copy()
            self._lose(round(1.0 * self.rate_hz))  # the new person walks in
        if not step.tracked:
            self._lose(max(1, round(step.duration_s * self.rate_hz)))
        sub = int(self._rng.integers(2**31)) if step.style is None else step.style
        poses = step_poses(
            step, self._body, rate_hz=self.rate_hz, rest=self._rest, start=self._pose, rng=sub
        )
        self._buf_pose = poses
        self._buf = pose_to_frames(self._body, poses)
        self._buf_name = step.movement
        self._pos = 0
        self.current = step if from_queue else None

    def next(self, n: int = 1) -> Chunk:
        """The next ``n`` frames."""
        if n < 0:
            raise ValueError(f"n must be >= 0, got {n}")
        frames = np.empty((n, N_JOINTS, 3))
        users = np.zeros(n, dtype=np.int64)
        names: list[str] = []
        k = 0
        while k < n:
            if self._pos >= len(self._buf):
                if len(self._buf_pose):
                    self._pose = self._buf_pose[-1]
                self._start_next()
            take = min(n - k, len(self._buf) - self._pos)
            frames[k : k + take] = self._buf[self._pos : self._pos + take]
            for i in range(k, k + take):  # sensed before the next step can change it
                users[i] = self._sense(frames[i])
            names.extend([self._buf_name] * take)
            self._pos += take
            k += take
        times = (self._frame_no + np.arange(n)) / self.rate_hz
        self._frame_no += n
        return Chunk(times=times, frames=frames, user=users, movement=tuple(names))

    def _sense(self, frame: FloatArray) -> int:
        """Apply jitter, dropout and lost tracking to one frame in place; the user id."""
        nz, st, g = self.noise, self._sensor, self._rng
        if nz.lost_tracking > 0 and st.lost == 0:
            p = nz.lost_tracking / 60.0 / self.rate_hz
            if g.random() < p:
                self._lose(round(g.uniform(*nz.lost_s) * self.rate_hz))
        if nz.jitter_m > 0 or nz.speed_jitter > 0 or nz.contact_jitter_m > 0:
            base = nz.jitter_m * self._jitter_weight
            if nz.speed_jitter > 0:
                prev = st.previous if st.previous is not None else frame
                speed = np.linalg.norm(frame - prev, axis=1) * self.rate_hz
                st.previous = frame.copy()
                base = base + nz.speed_jitter * speed
            if nz.contact_jitter_m > 0:
                limbs = frame[list(CONTACT_LIMBS)]
                trunk = frame[list(CONTACT_TRUNK)]
                near = (
                    np.linalg.norm(limbs[:, None] - trunk[None], axis=2).min(axis=1) < CONTACT_M
                )
                base = base.copy()
                base[list(CONTACT_LIMBS)] += nz.contact_jitter_m * near
            sd = base[:, None] * math.sqrt(1 - self._rho**2)
            if math.isinf(nz.tail_df):
                shock = g.standard_normal((N_JOINTS, 3))
            else:
                shock = g.standard_t(nz.tail_df, (N_JOINTS, 3)) * math.sqrt(
                    (nz.tail_df - 2.0) / nz.tail_df
                )
            st.jitter = self._rho * st.jitter + sd * shock
            frame += st.jitter
        if nz.glitch_rate > 0 and nz.glitch_m > 0:
            p_start = nz.glitch_rate * self._jitter_weight / self.rate_hz
            starting = (st.glitch_left <= 0) & (g.random(N_JOINTS) < p_start)
            if starting.any():
                n = int(starting.sum())
                st.glitch[starting] = nz.glitch_m * g.standard_normal((n, 3))
                st.glitch_left[starting] = g.geometric(0.5, n)
            on = st.glitch_left > 0
            frame[on] += st.glitch[on]
            st.glitch_left[on] -= 1
        if nz.drift_m > 0:
            sd_d = nz.drift_m * _DRIFT_WEIGHT[:, None]
            if st.drift is None:
                st.drift = sd_d * g.standard_normal((N_JOINTS, 3))
            st.drift = self._rho_drift * st.drift + sd_d * math.sqrt(
                1 - self._rho_drift**2
            ) * g.standard_normal((N_JOINTS, 3))
            frame += st.drift
        if nz.dropout > 0:
            mean_len = 0.2 * self.rate_hz
            p_start = np.minimum(nz.dropout * _DROP_WEIGHT_N / (mean_len * (1 - nz.dropout)), 0.5)
            starting = (st.dropped <= 0) & (g.random(N_JOINTS) < p_start)
            st.dropped[starting] = g.geometric(1.0 / mean_len, int(starting.sum()))
            missing = st.dropped > 0
            frame[missing] = np.nan
            st.dropped[missing] -= 1
        if st.lost > 0:
            st.lost -= 1
            frame[:] = np.nan
            return 0
        return self._user
