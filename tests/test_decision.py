"""The three-way decision rule and its calibrated confidence (models.decision)."""

from __future__ import annotations

import numpy as np
import pytest

from models.recognition.decision import DecisionRule, choose_thresholds

NAMES = ("p_best", "novelty")


def _windows(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Features of windows of the recogniser's movements (right or wrong best class) and
    of other movements: the right ones sure and familiar, the others not."""
    g = np.random.default_rng(seed)
    kind = g.choice(3, n, p=[0.45, 0.15, 0.40])  # 0 right, 1 mine but wrong, 2 other
    p_best = np.where(kind == 0, g.normal(2.0, 1.0, n), g.normal(0.0, 1.0, n))
    novelty = np.where(kind == 2, g.normal(2.0, 1.0, n), g.normal(0.0, 1.0, n))
    groups = g.integers(0, 10, n)
    return np.stack([p_best, novelty], 1), kind == 0, kind < 2, groups


def test_thresholds_keep_the_promised_rates_on_new_windows() -> None:
    F, right, mine, groups = _windows(3000, 0)
    rule = DecisionRule.fit(F, right, mine, NAMES, groups=groups, max_accept_other=0.05,
                            max_wrong_name=0.02)
    F2, right2, mine2, _ = _windows(4000, 1)
    answers = rule.decide(F2)
    dec = np.array([d for d, _ in answers])
    other = ~mine2
    accepted_other = np.isin(dec[other], ["known", "ask"]).mean()
    wrong_named = ((dec == "known") & ~right2 & mine2).sum() / mine2.sum()
    assert accepted_other <= 0.08  # chosen at 5 % on other windows
    assert wrong_named <= 0.04
    # and it still answers most right windows by name or by a question
    assert np.isin(dec[right2], ["known", "ask"]).mean() > 0.5
    assert rule.ask_at <= rule.known_at


def test_confidence_is_calibrated() -> None:
    F, right, mine, groups = _windows(3000, 2)
    rule = DecisionRule.fit(F, right, mine, NAMES, groups=groups)
    F2, right2, mine2, _ = _windows(6000, 3)
    answers = rule.decide(F2)
    conf = np.array([c for _, c in answers])
    ok = np.array([(r if d != "unknown" else not m)
                   for (d, _), r, m in zip(answers, right2, mine2, strict=True)])
    bins = np.minimum((conf * 10).astype(int), 9)
    ece = sum((bins == b).mean() * abs(ok[bins == b].mean() - conf[bins == b].mean())
              for b in range(10) if (bins == b).any())
    assert ece < 0.05


def test_the_rule_survives_json() -> None:
    F, right, mine, groups = _windows(500, 4)
    rule = DecisionRule.fit(F, right, mine, NAMES, groups=groups)
    again = DecisionRule.from_json(rule.to_json())
    assert again.decide(F[:50]) == rule.decide(F[:50])
    with pytest.raises(ValueError, match="not a rule"):
        DecisionRule.from_json('{"names": ["a"]}')


def test_bad_input_is_refused_with_what_is_wrong() -> None:
    F, right, mine, groups = _windows(200, 5)
    with pytest.raises(ValueError, match="imply mine"):
        DecisionRule.fit(F, right | ~mine, mine, NAMES)
    with pytest.raises(ValueError, match=r"features must be \(n, 2\)"):
        DecisionRule.fit(F[:, :1], right, mine, NAMES)
    rule = DecisionRule.fit(F, right, mine, NAMES, groups=groups)
    with pytest.raises(ValueError, match="p_best, novelty"):
        rule.decide(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="ask_at"):
        DecisionRule(NAMES, np.zeros(2), np.ones(2), np.zeros(2), 0.0, np.zeros(2), 0.0,
                     known_at=0.3, ask_at=0.6)


def test_choose_thresholds_on_a_small_example() -> None:
    p = np.array([0.95, 0.9, 0.8, 0.6, 0.5, 0.4, 0.3, 0.2])
    right = np.array([True, True, False, True, False, False, False, False])
    mine = np.array([True, True, True, True, False, True, False, False])
    ask_at, known_at = choose_thresholds(p, right, mine, max_accept_other=0.0, max_wrong_name=0.0)
    # no other movement (0.5, 0.3, 0.2) may be accepted: ask from above 0.5
    assert 0.5 < ask_at <= 0.6
    # nothing named wrongly: the wrong 0.8 must stay below the naming threshold
    assert 0.8 < known_at <= 0.9
