"""What a person sees of a query: one y-scale per query, titles in the page's numbering, names."""

import numpy as np
from _human_queries import choice

from oracles import Choice, Comparison, Option, Ranking
from oracles.human.render import (
    DIMENSION_NAMES_KEY,
    clip_title,
    equal_options,
    plot_clips,
    plot_frames,
    position_axes,
    shared_ylim,
)

BLUE = np.array([31, 119, 180])  # matplotlib's first line colour (C0)


def _line_row(frame: np.ndarray) -> float:
    """Mean image row of the first line's pixels left of the legend (rows grow downwards)."""
    near = np.abs(frame[:, 100:350].astype(int) - BLUE).sum(axis=-1) < 90
    rows, _ = np.nonzero(near)
    assert rows.size > 100
    return float(rows.mean())


def test_the_clips_of_a_query_share_one_value_axis():
    low, high = np.zeros((10, 1)), np.full((10, 1), 10.0)
    clips = plot_clips(Comparison(low, high))
    # one scale: the 0-line sits low in its clip, the 10-line high in its own
    assert _line_row(clips["seg0"][0]) > _line_row(clips["seg1"][0]) + 100
    # each on its own scale both flat lines would sit in the middle, at the same height
    alone = [plot_frames(a)[0] for a in (low, high)]
    assert abs(_line_row(alone[0]) - _line_row(alone[1])) < 3
    assert shared_ylim([low, high]) == (-0.5, 10.5)
    assert shared_ylim([np.ones(3), np.array([np.nan])]) == (0.0, 2.0)


def test_clip_titles_number_options_as_the_cards_do():
    assert [clip_title(n) for n in ("option0", "option2", "seg0", "seg1", "rollout")] == [
        "Option 1", "Option 3", "Left segment", "Right segment", "Roll-out"]


def test_a_query_can_name_its_columns():
    seg = np.random.default_rng(0).normal(size=(8, 2))
    named = Comparison(seg, seg + 1, context={DIMENSION_NAMES_KEY: ["cos θ", "torque"]})
    unnamed = Comparison(seg, seg + 1)
    a, b = plot_clips(named)["seg0"][0], plot_clips(unnamed)["seg0"][0]
    assert a.shape == b.shape and not np.array_equal(a, b)  # the legend differs
    explicit = plot_clips(unnamed, labels=("cos θ", "torque"))["seg0"][0]
    np.testing.assert_array_equal(explicit, a)
    assert position_axes(choice(), 3) == ["x [m]", "y [m]", "z [m]"]
    assert position_axes(named, 2) == ["cos θ", "torque"]


def test_equal_options_are_found():
    base = choice().options
    same = Option(base[0].trajectory.copy(), base[0].objectives.copy())
    q = Ranking(options=(base[0], base[1], same, base[2]), complete=True, ties=True)
    assert equal_options(q) == [(0, 2)]
    assert equal_options(choice()) == []
    moved = Option(base[0].trajectory + 1e-3, base[0].objectives)
    assert equal_options(Choice((base[0], moved))) == []
