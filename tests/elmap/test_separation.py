"""Visible differences of reproductions and thinned fronts, against brute force."""

import itertools
import warnings

import numpy as np
import pytest

from prefenvs.elmap.front import pareto_front
from prefenvs.elmap.keypoints import key_points
from prefenvs.elmap.separation import (
    demo_extent,
    farthest_point_order,
    min_pairwise_difference,
    pairwise_difference,
    thin_front,
    visible_difference,
)


def test_offset_line_differs_by_offset_over_extent():
    t = np.linspace(0, 1, 50)[:, None]
    line = t * np.array([3.0, 4.0, 0.0])  # bounding-box diagonal 5
    assert demo_extent(line) == pytest.approx(5.0)
    shifted = line + np.array([0.0, 0.0, 0.1])
    assert visible_difference(line, shifted, 5.0) == pytest.approx(0.02)
    bump = line.copy()
    bump[20] += [0.3, 0.0, 0.4]  # one node moved by 0.5
    assert visible_difference(line, bump, 5.0) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="extent must be > 0"):
        visible_difference(line, bump, 0.0)


def test_farthest_point_prefixes_are_separated_by_their_radius(rng):
    y = rng.normal(size=(25, 8, 2))
    order, radii = farthest_point_order(y, 1.0, first=3)
    assert order[0] == 3 and np.isinf(radii[0])
    assert sorted(order.tolist()) == list(range(25))
    assert np.all(np.diff(radii[1:]) <= 1e-12)  # radii never increase
    d = pairwise_difference(y, 1.0)
    for k in range(2, 25):
        sub = order[:k]
        brute = min(d[i, j] for i, j in itertools.combinations(sub, 2))
        assert brute == pytest.approx(radii[k - 1])
        # the next point is the one farthest from the prefix (brute force)
        rest = np.setdiff1d(np.arange(25), sub)
        assert d[np.ix_(rest, sub)].min(axis=1).max() == pytest.approx(radii[k])


def test_a_stopped_traversal_is_a_prefix_of_the_whole_one(rng):
    """thin_front stops at its floor; what it keeps is what the whole traversal gives."""
    y = rng.normal(size=(40, 8, 2))
    order, radii = farthest_point_order(y, 1.0, first=5)
    floor = float(radii[12])
    short, short_radii = farthest_point_order(y, 1.0, first=5, stop_below=floor * 1.001,
                                              min_taken=3)
    assert len(short) == 13 and short_radii[-1] < floor * 1.001 <= short_radii[-2]
    np.testing.assert_array_equal(short, order[:13])
    np.testing.assert_array_equal(short_radii, radii[:13])
    few, _ = farthest_point_order(y, 1.0, first=5, stop_below=np.inf, min_taken=20)
    np.testing.assert_array_equal(few, order[:20])  # min_taken wins over the floor


def test_thinned_front_keeps_min_sse_and_the_floor(small_demo, small_front):
    # start and end only: enough freedom for 3 points 0.02 apart (the paper's key points also
    # pin the extrema of this small demo, where the floor is lowered: the next test)
    front = pareto_front(small_demo, key_points=key_points(small_demo, extrema=False),
                         **small_front)
    thin = thin_front(front, 0.02, min_points=3)
    assert 3 <= len(thin) < len(front)
    extent = demo_extent(small_demo)
    floor = min_pairwise_difference(thin.reproductions(), extent)
    assert floor >= 0.02 and floor == pytest.approx(thin.min_separation)
    assert thin.objectives[:, 0].min() == front.objectives[:, 0].min()
    assert np.all(thin.preference >= 0) and np.all(thin.preference <= 1)
    # every kept point is a point of the front
    assert all(any(np.array_equal(w, v) for v in front.weights) for w in thin.weights)
    assert thin_front(front, 0.0) is front


def test_unreachable_floor_keeps_min_points_and_warns(small_demo, small_front):
    front = pareto_front(small_demo, **small_front)
    with pytest.warns(UserWarning, match="only .* front points differ"):
        thin = thin_front(front, 10.0, min_points=4)
    assert len(thin) == 4
    assert thin.min_separation == pytest.approx(
        min_pairwise_difference(thin.reproductions(), demo_extent(small_demo)))
    with pytest.raises(ValueError, match="min_points must be an integer >= 3"):
        thin_front(front, 0.02, min_points=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        thin_front(front, 0.001, min_points=3)


def test_linear_paper_box_front(small_demo, small_front):
    front = pareto_front(small_demo, weight_scale="linear", **small_front)
    assert len(front) >= 3 and np.all(np.isfinite(front.objectives))
    with pytest.raises(ValueError, match="weight_scale must be one of"):
        pareto_front(small_demo, weight_scale="cubic", **small_front)


def test_thinned_front_round_trips(tmp_path, small_demo, small_front):
    thin = thin_front(pareto_front(small_demo, **small_front), 0.02, min_points=3)
    back = type(thin).load(thin.save(tmp_path / "f.npz"))
    assert back.min_separation == thin.min_separation
