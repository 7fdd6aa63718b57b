"""Gripper channels: read from every file kind, resampled with the positions, made key points."""

import re

import h5py
import numpy as np
import pytest
import scipy.io

from oracles.errors import DemonstrationError
from prefenvs.elmap import gripper_events, load_gripper, resample_signal


@pytest.fixture
def pick(small_demo):
    """Positions (60, 3) and a gripper that closes at node 20 and opens at node 45."""
    gripper = np.zeros(60)
    gripper[20:45] = 1.0
    return small_demo, gripper


def test_every_file_kind_gives_the_same_channel(tmp_path, pick):
    demo, gripper = pick
    table = np.column_stack([demo, gripper])
    np.savetxt(tmp_path / "d.csv", table, delimiter=",", header="x,y,z,grip", comments="")
    np.save(tmp_path / "d.npy", table)
    np.savez(tmp_path / "d.npz", pos=demo, gripper=gripper)
    with h5py.File(tmp_path / "d.h5", "w") as f:
        f["demos/0/pos"] = demo
        f["demos/0/gripper"] = gripper[:, None]
    record = np.empty((2, 1), dtype=[("pos", object), ("gripper", object)])
    for i in range(2):
        record[i, 0] = (demo, gripper[:, None] * (i + 1))
    scipy.io.savemat(tmp_path / "d.mat", {"dataset": record})
    np.testing.assert_array_equal(load_gripper(tmp_path / "d.csv", "grip"), gripper)
    np.testing.assert_array_equal(load_gripper(tmp_path / "d.csv", 3), gripper)
    np.testing.assert_array_equal(load_gripper(tmp_path / "d.npy", -1), gripper)
    np.testing.assert_array_equal(load_gripper(tmp_path / "d.npz", "gripper"), gripper)
    np.testing.assert_array_equal(load_gripper(tmp_path / "d.h5", "demos/0/gripper"), gripper)
    np.testing.assert_array_equal(load_gripper(tmp_path / "d.mat", "gripper", index=1),
                                  2 * gripper)
    np.testing.assert_array_equal(load_gripper(tmp_path / "d.mat", "dataset/gripper"), gripper)


def test_missing_or_malformed_channels_are_named(tmp_path, pick):
    demo, gripper = pick
    np.savez(tmp_path / "d.npz", pos=demo, gripper=gripper, bad=np.where(gripper, np.nan, 0))
    np.savetxt(tmp_path / "d.csv", demo, delimiter=",", header="x,y,z", comments="")
    with pytest.raises(DemonstrationError, match="no array named 'grip'"):
        load_gripper(tmp_path / "d.npz", "grip")
    with pytest.raises(DemonstrationError, match="NaN or inf at point 20"):
        load_gripper(tmp_path / "d.npz", "bad")
    with pytest.raises(DemonstrationError, match=re.escape("shape (n,) or (n, 1), got (60, 3)")):
        load_gripper(tmp_path / "d.npz", "pos")
    with pytest.raises(DemonstrationError, match="no column named 'grip'"):
        load_gripper(tmp_path / "d.csv", "grip")
    with pytest.raises(TypeError, match="must name an array"):
        load_gripper(tmp_path / "d.npz", 3)


def test_resampling_keeps_the_switches_where_they_are_on_the_path(pick):
    demo, gripper = pick
    fine = resample_signal(demo, gripper, 240)
    assert set(np.unique(fine)) == {0.0, 1.0}  # zero-order hold keeps a binary signal binary
    arc = np.concatenate(([0], np.cumsum(np.linalg.norm(np.diff(demo, axis=0), axis=1))))
    placed = np.linspace(0, arc[-1], 240)  # where resample puts its points along the path
    for original, new in zip(gripper_events(gripper), gripper_events(fine), strict=True):
        # the switch lands on the first resampled point at or past the original one's place
        assert placed[new] >= arc[original] - 1e-12 > placed[new - 1]


def test_a_switch_while_the_arm_rests_is_kept(pick):
    demo, _ = pick
    rest = np.vstack([demo[:30], np.repeat(demo[30:31], 5, axis=0), demo[30:]])  # 65 nodes
    gripper = np.zeros(len(rest))
    gripper[32:] = 1.0  # closes mid-pause, when no position changes
    fine = resample_signal(rest, gripper, 60)
    assert fine[0] == 0.0 and fine[-1] == 1.0
    assert gripper_events(fine).size == 1
    with pytest.raises(ValueError, match=re.escape("one value per waypoint, shape (65,)")):
        resample_signal(rest, gripper[:-1], 60)
