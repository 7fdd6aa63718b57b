import re

import numpy as np
import pytest

from prefenvs.elmap import gripper_events, key_points
from prefenvs.elmap.keypoints import DEFAULT_KEY_POINTS, named_key_points


def test_the_default_is_the_papers_set_start_end_and_axis_extrema():
    """Sec. 2.1: (i) start and end, (ii) per-axis max and min, (iii) gripper events."""
    x = np.array([[0.0, 5], [3, 1], [1, 9], [-2, 4], [0.5, 5]])
    # x-axis: argmin 3, argmax 1; y-axis: argmin 1, argmax 2
    np.testing.assert_array_equal(key_points(x), [0, 1, 2, 3, 4])
    assert DEFAULT_KEY_POINTS == "paper"
    np.testing.assert_array_equal(named_key_points(x, "paper"), [0, 1, 2, 3, 4])
    np.testing.assert_array_equal(named_key_points(x, "extrema"), [0, 1, 2, 3, 4])
    # our departure, selectable: start and end only
    np.testing.assert_array_equal(key_points(x, extrema=False), [0, 4])
    np.testing.assert_array_equal(named_key_points(x, "ends"), [0, 4])
    np.testing.assert_array_equal(named_key_points(x, [3, -1]), [3, 4])
    with pytest.raises(ValueError, match="key points must be one of"):
        named_key_points(x, "corners")
    flat = np.stack([np.linspace(0, 1, 9), np.zeros(9)], axis=1)
    np.testing.assert_array_equal(key_points(flat), [0, 8])
    grip = np.r_[np.zeros(3), np.ones(2)]  # closes at node 3
    np.testing.assert_array_equal(named_key_points(x, "ends", gripper=grip), [0, 3, 4])


def test_gripper_and_extra_indices_sorted_unique():
    t = np.linspace(0, 1, 20)
    x = np.stack([t, t], axis=1)  # extrema at the ends
    gripper = np.where((t > 0.3) & (t < 0.7), 0.0, 0.08)  # closes at 6, opens at 14
    np.testing.assert_array_equal(gripper_events(gripper), [6, 14])
    np.testing.assert_array_equal(key_points(x, gripper=gripper, extra=[10, -1, 6]),
                                  [0, 6, 10, 14, 19])


def test_bad_inputs():
    x = np.zeros((10, 2))
    with pytest.raises(ValueError, match=re.escape("gripper must have one value per demo point")):
        key_points(x, gripper=np.zeros(9))
    with pytest.raises(ValueError, match=re.escape("key point 10 is out of range")):
        key_points(x, extra=[10])
    with pytest.raises(ValueError, match=re.escape("key points must be integers")):
        key_points(x, extra=[1.5])
