"""Pickles of the reward-model classes name agents.common.reward_models, as the module did.

SB3 zips (``last_reward_update``, MOSAIC's ensembles) are written with cloudpickle, and
``runtime.pkl`` and replay-buffer pickles with pickle; both record a class by its
``__module__``, so the package's classes keep the one-module path.
"""

from __future__ import annotations

import base64
import io
import pickle

import cloudpickle
import numpy as np
import pytest

from agents.common.reward_models import RewardEnsemble, SegmentFeedback, TrainResult

OLD_PATH = "agents.common.reward_models"

OLD_TRAIN_RESULT = (
    "gASV8gAAAAAAAACMG2FnZW50cy5jb21tb24ucmV3YXJkX21vZGVsc5SMC1RyYWluUmVzdWx0lJOUKYGUfZQojAZlcG9j"
    "aHOUSwOMBGxvc3OURz/gAAAAAAAAjAhhY2N1cmFjeZRHP+gAAAAAAACMC21pbmliYXRjaGVzlEsMjAx2YWxfYWNjdXJh"
    "Y3mUR3/4AAAAAAAAjAh2YWxfbG9zc5RHf/gAAAAAAACMB3N0b3BwZWSUjAp2YWxpZGF0aW9ulIwKYmVzdF9lcG9jaJRL"
    "AowMbl92YWxpZGF0aW9ulEsBjBB2YWxpZGF0aW9uX2luZGV4lEsEhZSFlHViLg=="
)
"""``pickle.dumps(TrainResult(3, 0.5, 0.75, 12, stopped="validation", best_epoch=2,
n_validation=1, validation_index=((4,),)), protocol=4)``, written by the one-module version."""


class _Recorder(pickle.Unpickler):
    """Unpickler that records every (module, name) a pickle looks up."""

    def __init__(self, data: bytes) -> None:
        super().__init__(io.BytesIO(data))
        self.found: list[tuple[str, str]] = []

    def find_class(self, module: str, name: str):
        self.found.append((module, name))
        return super().find_class(module, name)


def _load(data: bytes) -> tuple[object, list[tuple[str, str]]]:
    recorder = _Recorder(data)
    return recorder.load(), recorder.found


def _ensemble() -> RewardEnsemble:
    model = RewardEnsemble(3, n_members=2, hidden_sizes=(4,), precision="float32", seed=0,
                           input_columns=2)  # input_columns: a LeadingColumns layer inside
    rng = np.random.default_rng(0)
    seg0, seg1 = rng.normal(size=(2, 8, 5, 3)).astype(np.float32)
    model.train(seg0, seg1, (np.arange(8) % 2).astype(np.float32), max_epochs=2)
    return model


@pytest.mark.parametrize("dumps", [pickle.dumps, cloudpickle.dumps], ids=["pickle", "cloudpickle"])
def test_pickles_name_the_one_module_path_and_load(dumps):
    result = TrainResult(3, 0.5, 0.75, 12, val_accuracy=1.0, val_loss=0.25, stopped="validation",
                         best_epoch=2, n_validation=1, validation_index=((4,),))
    feedback = SegmentFeedback("choice", np.zeros((2, 3, 4, 3), np.float32), np.array([0, 2]))
    model = _ensemble()
    rows = np.random.default_rng(1).normal(size=(70, 3)).astype(np.float32)
    for obj, names in [(result, {"TrainResult"}), (feedback, {"SegmentFeedback"}),
                       (model, {"RewardEnsemble", "LeadingColumns"})]:
        loaded, found = _load(dumps(obj))
        ours = {(module, name) for module, name in found if module.startswith(OLD_PATH)}
        assert ours == {(OLD_PATH, name) for name in names}
        assert type(loaded) is type(obj)
    assert _load(dumps(result))[0] == result
    again = _load(dumps(feedback))[0]
    np.testing.assert_array_equal(again.segments, feedback.segments)
    np.testing.assert_array_equal(again.labels, feedback.labels)
    np.testing.assert_array_equal(_load(dumps(model))[0].predict(rows), model.predict(rows))


def test_a_pickle_of_the_one_module_version_loads():
    loaded, found = _load(base64.b64decode(OLD_TRAIN_RESULT))
    assert found == [(OLD_PATH, "TrainResult")]
    assert repr(loaded) == repr(TrainResult(3, 0.5, 0.75, 12, stopped="validation", best_epoch=2,
                                            n_validation=1, validation_index=((4,),)))  # NaNs
