"""Generalizing front weights to a new start and end, checked against the dense KKT solve."""

import re

import numpy as np
import pytest

from prefenvs.elmap import generalization_targets, key_points, pareto_front
from prefenvs.elmap.reference import reproduce_dense_kkt


def test_targets_move_the_ends_and_blend_interior_points_by_arc_length():
    # a straight line of unit steps: node i sits at arc fraction i / 10
    demo = np.column_stack([np.arange(11.0), np.zeros(11)])
    keys = np.array([0, 4, 10])
    start, end = np.array([0.0, 2.0]), np.array([10.0, -1.0])
    t = generalization_targets(demo, keys, start, end)
    np.testing.assert_array_equal(t[0], start)
    np.testing.assert_array_equal(t[-1], end)
    # interior: 0.6 of the start's move (0, 2) plus 0.4 of the end's move (0, -1)
    np.testing.assert_allclose(t[1], [4.0, 0.6 * 2.0 + 0.4 * -1.0])


def test_unset_ends_stay_and_equal_moves_translate_the_key_points(small_demo):
    keys = key_points(small_demo, extra=[20, 40])
    np.testing.assert_array_equal(generalization_targets(small_demo, keys), small_demo[keys])
    v = np.array([0.05, -0.02, 0.1])
    t = generalization_targets(small_demo, keys, small_demo[0] + v, small_demo[-1] + v)
    np.testing.assert_allclose(t, small_demo[keys] + v, atol=1e-15)
    only_end = generalization_targets(small_demo, keys, end=small_demo[-1] + v)
    np.testing.assert_array_equal(only_end[0], small_demo[0])


def test_bad_points_are_refused(small_demo):
    keys = key_points(small_demo)
    with pytest.raises(ValueError, match=re.escape("start must be a point of shape (3,)")):
        generalization_targets(small_demo, keys, start=[0.0, 1.0])
    with pytest.raises(ValueError, match="end must be finite"):
        generalization_targets(small_demo, keys, end=[0.0, np.nan, 1.0])
    with pytest.raises(ValueError, match="must include the start"):
        generalization_targets(small_demo, np.array([5, 59]), start=small_demo[0])


def test_front_weights_on_moved_key_points_match_the_dense_solve(small_demo, small_front):
    keys = key_points(small_demo, extra=[30])
    front = pareto_front(small_demo, key_points=keys, **small_front)
    targets = generalization_targets(small_demo, keys, small_demo[0] + [0.1, 0.0, -0.05],
                                     small_demo[-1] + [-0.05, 0.2, 0.0])
    picks = list(front.extremes().values())
    moved = front.reproductions(picks, targets)
    for i, y in zip(picks, moved, strict=True):
        dense = reproduce_dense_kkt(small_demo, front.weights[i], keys, targets)
        assert np.abs(y - dense).max() < 1e-8 * np.abs(dense).max()
        np.testing.assert_allclose(y[keys], targets, atol=1e-12)
        np.testing.assert_allclose(front.reproduction(i, targets), y, atol=1e-12)
    # the demonstration's reproductions are untouched by a generalized call
    here = front.reproductions(picks)
    for i, y in zip(picks, here, strict=True):
        dense = reproduce_dense_kkt(small_demo, front.weights[i], keys)
        assert np.abs(y - dense).max() < 1e-8 * np.abs(dense).max()
