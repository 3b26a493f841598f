"""The shipped library's evaluation on real people (app.eval_library): outcomes, rates
and the cross-fitted decision rule, on described trials made up for the test."""

from __future__ import annotations

import numpy as np
import pytest

from app import eval_library as el
from models.recognition.answer import DECISION_FEATURES


def _described(participant: str, truth: str | None, best: str, sure: float) -> el.Described:
    """A trial whose decision features say how sure the classifier is (``sure`` high:
    a confident best class, little background)."""
    f = np.zeros(len(DECISION_FEATURES))
    f[0], f[1] = sure, -sure  # p_best, p_background
    return el.Described(
        participant=participant,
        group="child" if int(participant) % 2 else "adult",
        motion="Wave-your-hand" if truth else "Punch",
        truth=truth,
        kind="library" if truth else "different",
        best=best,
        features=f,
    )


def _trials(rng: np.random.Generator) -> list[el.Described]:
    out = []
    people = [*sorted(el.KG_TUNING_PARTICIPANTS), "106", "337", "577", "734"]
    for p in people:
        for _ in range(6):
            out.append(_described(p, "goodbye", "goodbye", float(rng.normal(3.0, 1.0))))
        for _ in range(12):
            out.append(_described(p, None, "goodbye", float(rng.normal(-3.0, 1.0))))
    return out


def _spy_on_fits(monkeypatch: pytest.MonkeyPatch) -> list[list[el.Described]]:
    """What each decision rule fitted from here on was fitted on."""
    fits: list[list[el.Described]] = []
    real_fit = el.fit_rule

    def spy(described: list[el.Described]) -> object:
        fits.append(list(described))
        return real_fit(described)

    monkeypatch.setattr(el, "fit_rule", spy)
    return fits


def test_each_participant_is_answered_by_a_rule_fitted_on_the_others(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    trials = _trials(np.random.default_rng(0))
    fits = _spy_on_fits(monkeypatch)
    report = el.cross_fitted_report(trials)
    fitted_on = [{d.participant for d in fit} for fit in fits]
    people = {d.participant for d in trials}
    assert len(fitted_on) == len(people) == 12
    left_out = [people - f for f in fitted_on]  # one person each time, each person once
    assert all(len(x) == 1 for x in left_out) and set().union(*left_out) == people
    assert len(report.trials) == len(trials)
    assert set(report.summaries) == {
        f"{part}/{group}" for part in ("tuning", "held-out", "all") for group in ("child", "adult")
    }
    assert report.summaries["all/child"].participants == 6
    # well-separated trials: the performances are named, the other movements are not
    lib = [t for t in report.trials if t.truth]
    other = [t for t in report.trials if not t.truth]
    assert sum(t.decision != "unknown" for t in lib) / len(lib) > 0.9
    assert sum(t.decision != "unknown" for t in other) / len(other) < 0.05


def test_answer_is_the_rule_decision_with_the_best_movement() -> None:
    trials = _trials(np.random.default_rng(1))
    rule = el.fit_rule(trials)
    for d in trials[:30]:
        t = el.answer(rule, d)
        decision, confidence = rule.decide(d.features[None])[0]
        assert (t.decision, t.confidence, t.best) == (decision, confidence, d.best)
        assert t.movement == (d.best if decision == "known" else None)


def test_cross_fitting_one_participant_is_a_clear_error() -> None:
    trials = [d for d in _trials(np.random.default_rng(2)) if d.participant == "106"]
    with pytest.raises(ValueError, match="at least two participants"):
        el.cross_fitted_report(trials)


def test_rates_count_each_outcome() -> None:
    def trial(p: str, truth: str | None, decision: str, best: str) -> el.Trial:
        return el.Trial(
            participant=p, group="child", motion="m", truth=truth,
            kind="library" if truth else "different", decision=decision,  # type: ignore[arg-type]
            movement=best if decision == "known" else None, best=best, confidence=0.5,
        )  # fmt: skip

    ts = [
        trial("1", "goodbye", "known", "goodbye"),
        trial("1", "goodbye", "ask", "goodbye"),
        trial("2", "goodbye", "known", "airplane"),
        trial("2", "goodbye", "unknown", "goodbye"),
        trial("1", None, "unknown", "goodbye"),
        trial("2", None, "ask", "goodbye"),
    ]
    s = el.summarise(ts, "child")
    assert s.library["recognised"].value == pytest.approx(0.25)
    assert s.library["confirmed"].value == pytest.approx(0.25)
    assert s.library["wrong_name"].value == pytest.approx(0.25)
    assert s.different["accepted"].value == pytest.approx(0.5)


def test_a_recording_window_is_the_daemons_seconds_past_the_t_pose() -> None:
    times = 100.0 + np.arange(0, 7.0, 1 / 30)
    keep = el.recording_window(times, 5.0)
    t = times[keep] - times[0]
    assert t[0] == pytest.approx(el.RECORDING_START_S, abs=1 / 30)
    assert t[-1] == pytest.approx(el.RECORDING_START_S + 5.0, abs=1 / 30)
    short = 100.0 + np.arange(0, 2.5, 1 / 30)  # less than 2 s would be left: all of it
    assert el.recording_window(short, 5.0).all()


def test_recordings_join_the_fit_and_are_answered_on_their_own(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import dataclasses

    trials = _trials(np.random.default_rng(3))
    both = trials + [dataclasses.replace(d, window="recording") for d in trials]
    fits = _spy_on_fits(monkeypatch)
    report = el.cross_fitted_report(both, window="recording")
    fitted_on = [{d.window for d in fit} for fit in fits]
    assert fitted_on and all(f == {"trial", "recording"} for f in fitted_on)
    assert len(report.trials) == len(trials)  # the recordings only
    with pytest.raises(ValueError, match="no recording descriptions"):
        el.cross_fitted_report(trials, window="recording")
