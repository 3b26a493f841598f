"""The shipped movement library on real people (``naomi eval --library``).

The default library is built exactly as the daemon builds it (:class:`app.library.
MovementLibrary` on the configuration, its cache, a fresh store) and asked about every
Kinder-Gator trial through the daemon's own call, :meth:`MovementLibrary.classify`:
one trial, one window, as when a child asks "do you know this movement?" and moves.

Which Kinder-Gator motions are which library movement is :data:`KG_LIBRARY`; motions
close to a library movement but not the same (:data:`KG_RELATED`: a raised hand is not a
wave, a held T is not an airplane) are reported apart; every other motion
(:data:`KG_DIFFERENT`) is a movement the robot was never taught.

Outcomes of one trial:

- a library movement's performance: *recognised* (``known`` with the right name),
  *rightly confirmed* (``ask`` about the right name: the robot asks "Is it …?"),
  *asked wrongly* (``ask`` about another name), *wrong name* (``known`` with another
  name: the worst outcome, a wrong name asserted), *unknown*;
- a different movement: *accepted* when the robot recognises it or asks about it.

Rates come per group (children, adults) with a 95 % interval from a bootstrap over
participants (:data:`N_BOOTSTRAP` resamples of the group's participants with
replacement). The confidence of an answer is meant as the probability that the answer is
right (``known``: the name; ``ask``: the name asked about; ``unknown``: the movement is
none of the library's); :func:`expected_calibration_error` measures it.

The participants of :data:`KG_TUNING_PARTICIPANTS` are the ones the synthetic people
were calibrated on; the others are the held-out half. The shipped decision rule is
fitted on every participant (:func:`fit_decision_rule`), so its own answers on them are
optimistic; :func:`cross_fitted_report` answers each participant with a rule fitted on
the others only, the measure of how the rule does on people it has never seen. Reports
give the two halves apart.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from models.datasets import KinderGatorEntry, list_kinder_gator, read_kinder_gator
from models.recognition.answer import DECISION_FEATURES

if TYPE_CHECKING:
    from models.recognition.decision import DecisionRule

#: Kinder-Gator motion → the library movement it is.
KG_LIBRARY: Final[dict[str, str]] = {
    "Wave-your-hand": "goodbye",
    "Wave-your-other-hand": "goodbye",
    "Fly-like-an-airplane": "airplane",
    "Put-your-hands-on-your-hips-and-lean-to-the-side": "hands_on_hips",
    "Put-your-hands-on-your-hips-and-lean-to-the-other-side": "hands_on_hips",
    "Put-your-hands-on-your-hips-and-twist": "hands_on_hips",
    "Make-the-letter-Y": "raise_arms",
}
#: Motions close to a library movement without being it: neither counted as the
#: movement nor as a different one (their answers are reported on their own).
KG_RELATED: Final[dict[str, str]] = {
    "Raise-your-hand": "one hand raised and held (goodbye waves it)",
    "Raise-your-other-hand": "one hand raised and held (goodbye waves it)",
    "Raise-your-arm-to-one-side": "one arm out to the side (airplane has both)",
    "Raise-your-arm-to-the-other-side": "one arm out to the side (airplane has both)",
    "Make-the-letter-T": "both arms held out to the sides (airplane without flying)",
    "Fly-like-a-bird": "both arms out, flapping (airplane tilts them)",
    "Make-the-letter-X": "arms up in a V with the legs apart (raise_arms)",
    "Make-the-letter-M": "arms up, hands on the head (calibration pose)",
    "Make-the-letter-K": "one arm up diagonally, the other down (bolt)",
    "Make-the-letter-A": "arms down and out diagonally",
    "Make-the-letter-C": "both arms curved to one side",
    "Make-the-letter-P": "one arm curved over the head",
    "Signal-someone-to-come-here": "a beckoning hand (goodbye waves)",
}
#: Participants the synthetic people (the generator's movements, the background) were
#: calibrated on (four children, four adults of the shared recordings); the others are
#: the held-out half.
KG_TUNING_PARTICIPANTS: Final[frozenset[str]] = frozenset(
    {"103", "169", "342", "595", "565", "604", "876", "934"}
)
#: Bootstrap resamples for the intervals.
N_BOOTSTRAP: Final[int] = 2000

Decision = Literal["known", "ask", "unknown"]
Kind = Literal["library", "related", "different"]
#: Which part of a trial a window is: the whole trial, or a recording as the daemon
#: makes one (:func:`recording_window`).
Window = Literal["trial", "recording"]
#: Where a recording window starts in a trial (s): past the T-pose every Kinder-Gator
#: trial begins with, as a child starts moving after "Show me!".
RECORDING_START_S: Final[float] = 1.0


def _about(entry: KinderGatorEntry) -> dict[str, Any]:
    """What a trial's report says of who did which motion (the first fields of
    :class:`Trial` and :class:`Described`)."""
    return {
        "participant": entry.participant,
        "group": entry.group,
        "motion": entry.motion,
        "truth": KG_LIBRARY.get(entry.motion),
        "kind": kind_of(entry.motion),
    }


def kind_of(motion: str) -> Kind:
    """Whether a Kinder-Gator motion is a library movement, a related or a different one."""
    if motion in KG_LIBRARY:
        return "library"
    if motion in KG_RELATED:
        return "related"
    return "different"


def recording_window(times: NDArray[np.float64], seconds: float) -> NDArray[np.bool_]:
    """The frames (mask over ``times`` (T,)) of a recording as the daemon makes one:
    ``seconds`` (``fsm.record_seconds``) from :data:`RECORDING_START_S` into the trial,
    or the whole trial when less than 2 s would be left."""
    t = np.asarray(times, dtype=np.float64) - float(times[0])
    keep = (t >= RECORDING_START_S) & (t < RECORDING_START_S + seconds)
    if not keep.any() or t[keep][-1] - t[keep][0] < 2.0:
        return np.ones(len(t), dtype=bool)
    return np.asarray(keep)


@dataclass(frozen=True)
class Trial:
    """One trial's answer."""

    participant: str
    group: str
    motion: str
    truth: str | None  # the library movement (None: not one)
    kind: Kind
    decision: Decision
    movement: str | None  # the name asserted (known)
    best: str | None  # the closest movement (the name asked about for ask)
    confidence: float

    @property
    def right(self) -> bool:
        """Whether the answer is right: the name (known), the name asked about (ask),
        or "none of mine" (unknown) for a movement that is none."""
        if self.decision == "known":
            return self.movement is not None and self.movement == self.truth
        if self.decision == "ask":
            return self.best is not None and self.best == self.truth
        return self.truth is None


@dataclass(frozen=True)
class Rate:
    """A share with its 95 % participant-bootstrap interval."""

    value: float
    low: float
    high: float
    n: int

    def __str__(self) -> str:
        lo, hi = 100 * self.low, 100 * self.high
        return f"{100 * self.value:5.1f} % [{lo:.1f}, {hi:.1f}] (n={self.n})"


@dataclass(frozen=True)
class GroupSummary:
    group: str
    participants: int
    library: dict[str, Rate]  # recognised, confirmed, recognised_or_confirmed, ...
    different: dict[str, Rate]  # accepted, asserted
    related: dict[str, float]  # share answered known / ask / unknown
    ece: float


@dataclass
class LibraryReport:
    trials: list[Trial] = field(default_factory=list)
    summaries: dict[str, GroupSummary] = field(default_factory=dict)
    setup_s: float = 0.0
    classify_ms: float = 0.0


def _bootstrap(
    trials: Sequence[Trial],
    metric: Callable[[Sequence[Trial]], tuple[float, int]],
    rng: np.random.Generator,
) -> Rate:
    """``metric`` (share, its denominator) with a bootstrap over participants."""
    value, n = metric(trials)
    by_p: dict[str, list[Trial]] = {}
    for t in trials:
        by_p.setdefault(t.participant, []).append(t)
    people = sorted(by_p)
    if not people or n == 0:
        return Rate(value, value, value, n)
    draws = []
    for _ in range(N_BOOTSTRAP):
        pick = rng.integers(0, len(people), len(people))
        sample = [t for i in pick for t in by_p[people[i]]]
        v, m = metric(sample)
        if m:
            draws.append(v)
    lo, hi = np.quantile(draws, [0.025, 0.975]) if draws else (value, value)
    return Rate(value, float(lo), float(hi), n)


def _share(
    pred: Callable[[Trial], bool], among: Callable[[Trial], bool]
) -> Callable[[Sequence[Trial]], tuple[float, int]]:
    def metric(ts: Sequence[Trial]) -> tuple[float, int]:
        pool = [t for t in ts if among(t)]
        return (sum(pred(t) for t in pool) / len(pool) if pool else 0.0), len(pool)

    return metric


def _lib(t: Trial) -> bool:
    return t.kind == "library"


def _diff(t: Trial) -> bool:
    return t.kind == "different"


LIBRARY_OUTCOMES: Final[dict[str, Callable[[Trial], bool]]] = {
    "recognised": lambda t: t.decision == "known" and t.movement == t.truth,
    "confirmed": lambda t: t.decision == "ask" and t.best == t.truth,
    "recognised_or_confirmed": lambda t: t.right,
    "asked_wrongly": lambda t: t.decision == "ask" and t.best != t.truth,
    "wrong_name": lambda t: t.decision == "known" and t.movement != t.truth,
    "unknown": lambda t: t.decision == "unknown",
    "best_guess_right": lambda t: t.best == t.truth,
}
DIFFERENT_OUTCOMES: Final[dict[str, Callable[[Trial], bool]]] = {
    "accepted": lambda t: t.decision in ("known", "ask"),
    "asserted": lambda t: t.decision == "known",
}


def expected_calibration_error(confidence: ArrayLike, right: ArrayLike, n_bins: int = 10) -> float:
    """Expected calibration error: the mean over equal-width confidence bins of
    |accuracy − mean confidence|, weighted by the share of answers in each bin."""
    c = np.asarray(confidence, dtype=np.float64)
    r = np.asarray(right, dtype=np.float64)
    if c.shape != r.shape or c.ndim != 1:
        raise ValueError(
            f"confidence and right must be equal-length vectors, got {c.shape}, {r.shape}"
        )
    if c.size == 0:
        return 0.0
    bins = np.minimum((c * n_bins).astype(int), n_bins - 1)
    ece = 0.0
    for b in range(n_bins):
        m = bins == b
        if m.any():
            ece += m.mean() * abs(r[m].mean() - c[m].mean())
    return float(ece)


def summarise(trials: Sequence[Trial], group: str, seed: int = 0) -> GroupSummary:
    """Rates of one group's trials (see the module docstring)."""
    rng = np.random.default_rng(seed)
    lib = {k: _bootstrap(trials, _share(p, _lib), rng) for k, p in LIBRARY_OUTCOMES.items()}
    diff = {k: _bootstrap(trials, _share(p, _diff), rng) for k, p in DIFFERENT_OUTCOMES.items()}
    rel = [t for t in trials if t.kind == "related"]
    related = {
        d: (sum(t.decision == d for t in rel) / len(rel) if rel else 0.0)
        for d in ("known", "ask", "unknown")
    }
    scored = [t for t in trials if t.kind != "related"]
    ece = expected_calibration_error([t.confidence for t in scored], [t.right for t in scored])
    return GroupSummary(
        group=group,
        participants=len({t.participant for t in trials}),
        library=lib,
        different=diff,
        related=related,
        ece=ece,
    )


def evaluate_library(
    data: str | Path,
    config: str | Path | None = None,
    overrides: Sequence[str] = (),
    *,
    participants: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> LibraryReport:
    """Build the default library from ``config`` (default: the repository's config.yaml,
    with ``overrides``; a temporary store, the configured classifier cache) and answer
    every Kinder-Gator trial under ``data`` (only ``participants`` if given)."""
    import time

    from app.config import load_config
    from app.library import MovementLibrary
    from app.store import Store

    entries = list_kinder_gator(data)
    if participants is not None:
        wanted = {str(p) for p in participants}
        entries = [e for e in entries if e.participant in wanted]
        if not entries:
            raise ValueError(f"participants {sorted(wanted)}: none in {data}")
    report = LibraryReport()
    with tempfile.TemporaryDirectory(prefix="naomi-eval-") as tmp:
        cfg = load_config(config, [*overrides, f"store.path={Path(tmp) / 'naomi.db'}"])
        with Store(cfg.resolve(cfg.store.path)) as store:
            lib = MovementLibrary(cfg, store)
            t0 = time.perf_counter()
            lib.setup()
            report.setup_s = time.perf_counter() - t0
            spent = 0.0
            for i, e in enumerate(entries):
                rec = read_kinder_gator(e.path)
                t1 = time.perf_counter()
                c = lib.classify(rec.frames, rec.times)
                spent += time.perf_counter() - t1
                report.trials.append(
                    Trial(
                        **_about(e),
                        decision=c.decision or "unknown",
                        movement=c.movement,
                        best=c.best,
                        confidence=float(c.confidence),
                    )
                )
                if progress is not None:
                    progress(i + 1, len(entries))
            report.classify_ms = 1000.0 * spent / max(len(entries), 1)
    _summarise_parts(report)
    return report


def _summarise_parts(report: LibraryReport) -> None:
    """The report's summaries per part (tuning, held-out, all participants) and group."""
    parts: tuple[tuple[str, bool | None], ...] = (
        ("tuning", True), ("held-out", False), ("all", None),
    )  # fmt: skip
    for part, tuning in parts:
        for group in ("child", "adult"):
            ts = [
                t
                for t in report.trials
                if t.group == group
                and (tuning is None or (t.participant in KG_TUNING_PARTICIPANTS) == tuning)
            ]
            if ts:
                report.summaries[f"{part}/{group}"] = summarise(ts, group)


#: The decision rule's targets when it is fitted: at most this share of the
#: participants' different movements accepted, and of wrong names asserted (each under
#: the issue's 5 % and 2 %, so that they hold on new people too).
FIT_MAX_ACCEPT_OTHER: Final[float] = 0.03
FIT_MAX_WRONG_NAME: Final[float] = 0.01
#: The regularisation of the decision rule's logistic regressions (sklearn's C), chosen
#: on the tuning participants (leave-one-participant-out among them): 0.1 with the
#: Moving Pose member's own posterior among the features.
FIT_C: Final[float] = 0.1


@dataclass(frozen=True)
class Described:
    """One trial as the library's decision rule sees it: the best movement and the
    decision features (:meth:`app.library.MovementLibrary.describe`)."""

    participant: str
    group: str
    motion: str
    truth: str | None
    kind: Kind
    best: str | None
    features: NDArray[np.float64]
    #: what each of ``features`` is (the library's decision feature names)
    names: tuple[str, ...] = DECISION_FEATURES
    #: the part of the trial described
    window: Window = "trial"


def describe_trials(
    data: str | Path,
    config: str | Path | None = None,
    overrides: Sequence[str] = (),
    *,
    participants: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[list[Described], str]:
    """Every Kinder-Gator trial under ``data`` (only ``participants`` if given) described
    by the default library built as the daemon builds it, twice — the whole trial, then
    its :func:`recording_window` (``window``) — and the library's base classifier key."""
    from app.config import load_config
    from app.library import MovementLibrary
    from app.store import Store

    entries = list_kinder_gator(data)
    if participants is not None:
        wanted = {str(p) for p in participants}
        entries = [e for e in entries if e.participant in wanted]
    if not entries:
        raise ValueError(f"no Kinder-Gator trials in {data} (participants {participants})")
    out: list[Described] = []
    with tempfile.TemporaryDirectory(prefix="naomi-fit-") as tmp:
        cfg = load_config(config, [*overrides, f"store.path={Path(tmp) / 'naomi.db'}"])
        with Store(cfg.resolve(cfg.store.path)) as store:
            lib = MovementLibrary(cfg, store)
            lib.setup()
            key = lib.base_key()
            names = lib.decision_feature_names()
            for i, e in enumerate(entries):
                rec = read_kinder_gator(e.path)
                keep = recording_window(rec.times, cfg.fsm.record_seconds)
                parts: tuple[tuple[Window, NDArray[np.bool_]], ...] = (
                    ("trial", np.ones(len(rec.times), dtype=bool)),
                    ("recording", keep),
                )
                for window, rows in parts:
                    best, f = lib.describe(rec.frames[rows], rec.times[rows])
                    out.append(
                        Described(
                            **_about(e),
                            best=best,
                            features=np.asarray(f, dtype=np.float64),
                            names=names,
                            window=window,
                        )
                    )
                if progress is not None:
                    progress(i + 1, len(entries))
    return out, key


def fit_rule(described: Sequence[Described]) -> DecisionRule:
    """The decision rule fitted on ``described`` trials (related motions left out;
    thresholds chosen on folds by participant for :data:`FIT_MAX_ACCEPT_OTHER` and
    :data:`FIT_MAX_WRONG_NAME`)."""
    from models.recognition.decision import DecisionRule

    scored = [d for d in described if d.kind != "related"]
    if not any(d.truth is not None for d in scored):
        raise ValueError("no library movement's performance among the trials to fit on")
    names = {d.names for d in scored}
    if len(names) != 1:
        raise ValueError("the trials were described with different decision features")
    return DecisionRule.fit(
        np.stack([d.features for d in scored]),
        [d.truth is not None and d.best == d.truth for d in scored],
        [d.truth is not None for d in scored],
        names.pop(),
        groups=[d.participant for d in scored],
        max_accept_other=FIT_MAX_ACCEPT_OTHER,
        max_wrong_name=FIT_MAX_WRONG_NAME,
        C=FIT_C,
    )


def answer(rule: DecisionRule, d: Described) -> Trial:
    """The library's answer to a described trial under ``rule`` (as
    :meth:`app.library.MovementLibrary.classify` answers a built-in movement)."""
    decision, confidence = rule.decide(d.features[None])[0]
    return Trial(
        participant=d.participant,
        group=d.group,
        motion=d.motion,
        truth=d.truth,
        kind=d.kind,
        decision=decision,
        movement=d.best if decision == "known" else None,
        best=d.best,
        confidence=confidence,
    )


def cross_fitted_reports(
    described: Sequence[Described], windows: Sequence[Window] = ("trial", "recording")
) -> dict[Window, LibraryReport]:
    """Each participant's descriptions of each of ``windows`` answered with a decision
    rule fitted on the other participants only (all their descriptions; leave one
    participant out, one rule per participant for every window): how the rule does on
    people it was not fitted on, with nearly as many people to fit on as the shipped
    rule (fitted on all of them). One report per window."""
    people = sorted({d.participant for d in described})
    if len(people) < 2:
        raise ValueError(
            f"cross-fitting needs the trials of at least two participants, got {people}"
        )
    reports: dict[Window, LibraryReport] = {w: LibraryReport() for w in windows}
    for person in people:
        rule = fit_rule([d for d in described if d.participant != person])
        for d in described:
            if d.participant == person and d.window in reports:
                reports[d.window].trials.append(answer(rule, d))
    for window, report in reports.items():
        if not report.trials:
            raise ValueError(f"no {window} descriptions among the trials")
        _summarise_parts(report)
    return reports


def cross_fitted_report(
    described: Sequence[Described], window: Window = "trial"
) -> LibraryReport:
    """:func:`cross_fitted_reports` of one window."""
    return cross_fitted_reports(described, (window,))[window]


def fit_decision_rule(
    data: str | Path,
    out: str | Path,
    config: str | Path | None = None,
    overrides: Sequence[str] = (),
    *,
    participants: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
    described: tuple[Sequence[Described], str] | None = None,
) -> dict[str, object]:
    """Fit the library's decision rule on the Kinder-Gator trials of ``participants``
    (every participant by default; related motions left out) and write it to ``out`` as
    the library reads it (:func:`app.library.load_decision_rule`): the rule, the base
    classifier key it belongs to, and what it was fitted on. Returns that content.
    ``described``: what :func:`describe_trials` returned for this library (the trials
    and the key), else the trials are described here."""
    import datetime
    import json

    trials: Sequence[Described]
    if described is None:
        trials, key = describe_trials(
            data, config, overrides, participants=participants, progress=progress
        )
    else:
        trials, key = described
        if participants is not None:
            wanted = {str(p) for p in participants}
            trials = [d for d in trials if d.participant in wanted]
    described_trials = list(trials)
    rule = fit_rule(described_trials)
    scored = [d for d in described_trials if d.kind != "related"]
    content: dict[str, object] = {
        "base_key": key,
        "fitted_on": {
            "dataset": "Kinder-Gator (shared copy)",
            "participants": sorted({d.participant for d in scored}),
            "trials": sum(d.window == "trial" for d in scored),
            "library_trials": sum(d.truth is not None and d.window == "trial" for d in scored),
            "windows": "each trial whole and as a recording (fsm.record_seconds from "
            f"{RECORDING_START_S:g} s in)",
            "max_accept_other": FIT_MAX_ACCEPT_OTHER,
            "max_wrong_name": FIT_MAX_WRONG_NAME,
            "date": datetime.date.today().isoformat(),
            "command": "naomi eval --dataset kinder-gator --data PATH --library "
            "--fit-decision FILE",
        },
        "rule": json.loads(rule.to_json()),
    }
    Path(out).write_text(json.dumps(content, indent=1) + "\n", encoding="utf-8")
    return content


def format_library_report(
    report: LibraryReport, cross_fitted: bool = False, window: Window = "trial"
) -> str:
    """The report as text: per part (tuning, held-out) and group. ``cross_fitted``: the
    report of :func:`cross_fitted_report` (each participant answered by a rule fitted
    on the others; ``window``: what it asked about), else the shipped library's own
    answers."""
    if cross_fitted:
        asked = (
            "one trial, one window"
            if window == "trial"
            else "one recording per trial, as the daemon makes one, from "
            f"{RECORDING_START_S:g} s in"
        )
        head = (
            f"The shipped library's classifier on Kinder-Gator trials ({asked}), each "
            "participant answered by the decision rule fitted on the other participants: "
            "the rule on people it was not fitted on."
        )
    else:
        head = (
            "The shipped library (as the daemon builds and asks it, its decision rule "
            "fitted on these participants: optimistic) on Kinder-Gator trials: one trial, "
            "one window."
        )
    lines = [
        head,
        f"setup {report.setup_s:.1f} s, classify {report.classify_ms:.1f} ms per trial",
    ]
    for key, s in report.summaries.items():
        part, _ = key.split("/")
        who = "children" if s.group == "child" else "adults"
        lines.append("")
        lines.append(f"{part} participants, {who} ({s.participants} people)")
        lines.append("  library movements' performances:")
        for name, rate in s.library.items():
            lines.append(f"    {name.replace('_', ' '):26s} {rate}")
        lines.append("  clearly different movements:")
        for name, rate in s.different.items():
            lines.append(f"    {name.replace('_', ' '):26s} {rate}")
        lines.append(
            "  related movements (not scored): "
            + ", ".join(f"{d} {100 * v:.0f} %" for d, v in s.related.items())
        )
        lines.append(f"  expected calibration error {s.ece:.3f}")
    return "\n".join(lines)


def plot_reliability(trials: Sequence[Trial], out: str | Path, n_bins: int = 10) -> None:
    """A reliability diagram (accuracy against confidence, with the share of answers per
    bin) of the scored trials, written to ``out`` (PNG)."""
    from adapters.base import import_optional

    import_optional("matplotlib", "plot")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scored = [t for t in trials if t.kind != "related"]
    c = np.array([t.confidence for t in scored])
    r = np.array([t.right for t in scored], dtype=float)
    bins = np.minimum((c * n_bins).astype(int), n_bins - 1)
    centres = (np.arange(n_bins) + 0.5) / n_bins
    acc = np.array([r[bins == b].mean() if (bins == b).any() else np.nan for b in range(n_bins)])
    conf = np.array([c[bins == b].mean() if (bins == b).any() else np.nan for b in range(n_bins)])
    share = np.array([(bins == b).mean() for b in range(n_bins)])
    fig, (ax, ax2) = plt.subplots(
        2, 1, figsize=(5, 6), gridspec_kw={"height_ratios": [3, 1]}, sharex=True
    )
    ax.plot([0, 1], [0, 1], "--", color="grey", lw=1, label="perfectly calibrated")
    ax.bar(centres, acc, width=1.0 / n_bins, edgecolor="black", alpha=0.6, label="accuracy")
    ax.plot(conf, acc, "o", color="black", ms=4, label="mean confidence")
    ece = expected_calibration_error(c, r.astype(bool), n_bins)
    ax.set_ylabel("share of answers right")
    ax.set_title(f"Reliability, {len(scored)} answers (ECE {ece:.3f})")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_ylim(0, 1)
    ax2.bar(centres, share, width=1.0 / n_bins, edgecolor="black", color="tab:blue")
    ax2.set_xlabel("confidence")
    ax2.set_ylabel("share")
    ax2.set_xlim(0, 1)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
