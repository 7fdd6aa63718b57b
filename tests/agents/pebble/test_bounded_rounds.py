"""PEBBLE's bounded reward updates: a fixed number of minibatches per feedback round."""

import pytest
import torch

from agents import PEBBLE
from oracles import ScriptedTeacher


def test_pebble_bounded_rounds(env, tiny):
    torch.manual_seed(0)
    model = PEBBLE("MlpPolicy", env, ScriptedTeacher("oracle", rng=0), reward_update="bounded",
                   reward_minibatches=3, reward_target_accuracy=1.0, **tiny)
    model.learn(500)
    assert model.rounds >= 2
    assert model.last_reward_update is not None
    assert model.last_reward_update.minibatches == 3
    # every round's fit is recorded, and each ended at the bound, not at its target
    assert [f["round"] for f in model.reward_fits] == list(range(1, model.rounds + 1))
    assert all(f["stopped"] == "max_minibatches" and f["minibatches"] == 3
               for f in model.reward_fits)
    answers = [f["answers"] for f in model.reward_fits]
    assert answers == sorted(answers) and answers[-1] == model.labeled_feedback
    with pytest.raises(ValueError, match="reward_update must be one of"):
        PEBBLE("MlpPolicy", env, ScriptedTeacher(), reward_update="some", **tiny)
