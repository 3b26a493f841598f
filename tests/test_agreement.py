"""The demonstration-agreement measure (:mod:`models.agreement`) on synthetic people.

A skeleton fit's shoulder width wanders by several per cent within seconds (Kinect: 4-8
%; two 3-s takes of one punch in the scenario tests read widths up to 15 % apart). The
demonstrations of one lesson are one person's, so they are scaled by one width: a take
whose shoulders are read narrower is still the same movement."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from models import agreement
from models.human import Body, perform

Frames = np.ndarray[Any, Any]


def take(movement: str, rep: int, style: int) -> Frames:
    """A 3-s demonstration (T, 15, 3) by one child (1.2 m), its own sensor noise."""
    _, frames = perform(
        movement, Body.from_height(1.2), duration_s=3.0, style=style, rng=100 + rep
    )
    return frames


def shoulders_read(frames: Frames, factor: float) -> Frames:
    """The same frames with the shoulders placed ``factor`` times as far apart (about
    their midpoint), as a skeleton fit's error would; no other joint changes."""
    out = frames.copy()
    mid = 0.5 * (out[:, 3] + out[:, 6])
    out[:, 3] = mid + factor * (out[:, 3] - mid)
    out[:, 6] = mid + factor * (out[:, 6] - mid)
    return out


def test_a_take_whose_shoulders_are_read_narrower_still_agrees() -> None:
    a, b = take("punch", 0, 7), take("punch", 1, 7)
    narrow = shoulders_read(b, 0.88)
    plain = agreement.dissimilarity(a, b)
    assert plain < agreement.BODY_THRESHOLD
    # a width measured on each take alone rescaled the whole body by 1/0.88: 0.74
    assert agreement.dissimilarity(a, narrow) == pytest.approx(plain, abs=0.05)
    assert agreement.outlier([a, narrow]) is None
    # … and another movement is still told apart
    odd = take("raise_arms", 2, 3)
    assert agreement.outlier([a, narrow, shoulders_read(odd, 1.1)]) == 2
    assert agreement.dissimilarity(narrow, odd) > 1.5 * agreement.BODY_THRESHOLD


@pytest.mark.parametrize(("movement", "style"), [("punch", 7), ("goodbye", 3)])
def test_more_repetitions_or_a_demonstration_cut_short_still_agree(
    movement: str, style: int
) -> None:
    """Where a child says "start" and "stop" decides how many repetitions a
    demonstration holds: one twice as long as the others, or one cut short at 60 %,
    still shows the same movement (the 70th percentile of the matched frames'
    distances scored the cut punch 1.54, docs/agreement.md)."""
    a, b = take(movement, 0, style), take(movement, 1, style)
    _, longer = perform(
        movement, Body.from_height(1.2), duration_s=6.0, style=style, rng=102
    )
    cut = b[: int(0.6 * len(b))]
    for other in (longer, cut):
        assert agreement.dissimilarity(a, other) < agreement.BODY_THRESHOLD
    assert agreement.outlier([a, b, longer]) is None
    assert agreement.outlier([a, longer, cut]) is None
    assert agreement.outlier([a, cut]) is None


def test_a_quantile_outside_zero_to_one_is_refused_by_name() -> None:
    a, b = take("punch", 0, 7), take("punch", 1, 7)
    with pytest.raises(ValueError, match="quantile"):
        agreement.dissimilarity(a, b, quantile=1.5)


def test_the_demonstrations_compared_share_one_shoulder_width() -> None:
    demos = [take("punch", 0, 7), shoulders_read(take("punch", 1, 7), 0.9),
             take("raise_arms", 2, 3)]
    width = agreement.shoulder_width(*demos)
    every = np.concatenate([np.linalg.norm(d[:, 3] - d[:, 6], axis=1) for d in demos])
    assert width == pytest.approx(float(np.median(every)))
    matrix = agreement.dissimilarities(demos)
    assert matrix[0, 1] == pytest.approx(
        agreement.dissimilarity(demos[0], demos[1], width=width)
    )
    assert matrix[1, 2] == pytest.approx(
        agreement.dissimilarity(demos[1], demos[2], width=width)
    )
    assert np.allclose(matrix, matrix.T) and np.all(np.diag(matrix) == 0.0)
    # a pair on its own: the width of both
    assert agreement.dissimilarity(demos[0], demos[1]) == pytest.approx(
        agreement.dissimilarity(
            demos[0], demos[1], width=agreement.shoulder_width(demos[0], demos[1])
        )
    )


def test_body_points_scale_by_the_width_given_and_reject_bad_input() -> None:
    a = take("punch", 0, 7)
    own = agreement.body_points(a)
    assert own.shape == (len(a), 45)
    w = agreement.shoulder_width(a)
    assert np.allclose(agreement.body_points(a, 2.0 * w), own / 2.0)
    with pytest.raises(ValueError, match="width must be a positive number"):
        agreement.body_points(a, 0.0)
    with pytest.raises(ValueError, match="width must be a positive number"):
        agreement.body_points(a, float("nan"))
    with pytest.raises(ValueError, match=r"shape \(T, 15, 3\)"):
        agreement.body_points(a[:, :14], 0.3)
    blind = a.copy()
    blind[:, 3] = np.nan
    with pytest.raises(ValueError, match="shoulders are never both tracked"):
        agreement.shoulder_width(blind)
    with pytest.raises(ValueError, match="shoulders are never both tracked"):
        agreement.body_points(blind)
    # with the lesson's width, a take whose shoulders were never seen is still compared
    assert np.isfinite(agreement.dissimilarity(a, blind, width=w))


def loose(n: int, apart: float) -> Frames:
    """A dissimilarity matrix of ``n`` demonstrations all ``apart`` from each other."""
    d = np.full((n, n), apart)
    np.fill_diagonal(d, 0.0)
    return d


def test_three_demonstrations_as_unlike_each_other_all_agree() -> None:
    """A child whose every demonstration differs from the others about as much as they
    differ among themselves (real children's repeats score about 1.0, above the
    threshold, docs/agreement.md) is not asked again and again: with three or more,
    the odd one must also stand out from how the others differ."""
    t = agreement.BODY_THRESHOLD
    d = loose(3, 1.0)
    d[0, 2] = d[2, 0] = 1.1
    assert agreement.odd_one(d, t) is None
    assert agreement.odd_one(loose(4, 1.2), t) is None
    # two demonstrations cannot tell how unlike this child's repeats are: still judged
    assert agreement.odd_one(loose(2, 1.0), t) == 1


def test_the_one_that_stands_out_is_still_the_odd_one() -> None:
    t = agreement.BODY_THRESHOLD
    # the others close together: the absolute threshold decides, as before
    d = loose(3, 0.3)
    d[0, 2] = d[2, 0] = d[1, 2] = d[2, 1] = 0.95
    assert agreement.odd_one(d, t) == 2
    # a loose child's other movement, well beyond how their repeats differ
    d = loose(3, 1.0)
    d[0, 1] = d[1, 0] = d[0, 2] = d[2, 0] = agreement.RELATIVE * 1.0 + 0.2
    assert agreement.odd_one(d, t) == 0
    # under the threshold nothing is odd, however it stands out
    d = loose(3, 0.1)
    d[1, 2] = d[2, 1] = d[0, 1] = d[1, 0] = 0.8
    assert agreement.odd_one(d, t) is None
    # one of four
    d = loose(4, 1.0)
    for j in (0, 1, 2):
        d[3, j] = d[j, 3] = 1.6
    assert agreement.odd_one(d, t) == 3


def test_a_dissimilarity_matrix_that_is_not_square_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="square"):
        agreement.odd_one(np.zeros((2, 3)), agreement.BODY_THRESHOLD)
