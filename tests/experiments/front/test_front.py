"""The front experiment with a gripper channel and generalizations, from a YAML config."""

import numpy as np
import pytest

from prefenvs.elmap import ParetoFront
from prefenvs.experiments.config import ConfigError, load_config
from prefenvs.experiments.front import run_front_experiment


def test_gripper_events_and_generalizations_from_a_config(tmp_path, small_demo):
    gripper = np.zeros(len(small_demo))
    gripper[15:35] = 1.0
    np.savetxt(tmp_path / "pick.csv", np.column_stack([small_demo, gripper]), delimiter=",",
               header="x,y,z,gripper", comments="")
    (tmp_path / "front.yaml").write_text(
        "experiment: front\n"
        "demo: {source: pick.csv, n: null, gripper: gripper}\n"
        "optimizer: {n_evals: 200, pop_size: 50}\n"
        "generalize:\n"
        "  - {start_shift: [0.1, 0.0, 0.0], end: [0.2, 0.3, 0.1]}\n"
        "  - {end_shift: [0.0, 0.0, -0.1]}\n"
    )
    run = run_front_experiment(load_config(tmp_path / "front.yaml"), tmp_path / "run")
    front = ParetoFront.load(run.out_dir / "front.npz")
    np.testing.assert_array_equal(front.gripper_key_points, [15, 35])
    extrema = np.r_[small_demo.argmin(axis=0), small_demo.argmax(axis=0)]  # the paper's set
    np.testing.assert_array_equal(front.key_points,
                                  np.unique(np.r_[0, 15, 35, len(small_demo) - 1, extrema]))
    assert front.demo.shape == small_demo.shape
    for i in range(2):
        assert (run.out_dir / f"generalization-{i}.png").stat().st_size > 10_000
    assert "2 of them gripper events" in (run.out_dir / "summary.md").read_text()


@pytest.mark.parametrize("entry, message", [
    ("{}", "moves the start or the end"),
    ("{start: [0, 0, 0], start_shift: [0, 0, 0]}", "start or start_shift, not both"),
    ("{end: [0, .nan, 0]}", "finite number"),
])
def test_bad_generalizations_are_config_errors(tmp_path, entry, message):
    (tmp_path / "bad.yaml").write_text(f"experiment: front\ngeneralize: [{entry}]\n")
    with pytest.raises(ConfigError, match=message):
        load_config(tmp_path / "bad.yaml")


def test_a_gripper_needs_a_file(tmp_path):
    (tmp_path / "bad.yaml").write_text("experiment: front\ndemo: {gripper: 3}\n")
    with pytest.raises(ConfigError, match="gripper names a channel of a file"):
        load_config(tmp_path / "bad.yaml")


def test_key_point_set_ends_is_selectable_from_a_config(tmp_path, small_demo):
    np.save(tmp_path / "demo.npy", small_demo)
    (tmp_path / "front.yaml").write_text(
        "experiment: front\ndemo: {source: demo.npy, n: null}\nkey_point_set: ends\n"
        "key_points: [30]\noptimizer: {n_evals: 100, pop_size: 20}\n")
    run = run_front_experiment(load_config(tmp_path / "front.yaml"), tmp_path / "run")
    front = ParetoFront.load(run.out_dir / "front.npz")
    np.testing.assert_array_equal(front.key_points, [0, 30, len(small_demo) - 1])
