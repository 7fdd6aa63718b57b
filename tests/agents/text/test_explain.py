"""explain_weights names every objective once, with the direction its weight asks for.

mo-lunar-lander-continuous has two fuel objectives (main and side engine) that the parser's
concept table describes alike; Box2D is not installed here, so the lander's four-objective
reward is stood in for by vector rewards of the same shape and meaning (index 2 and 3: minus
the fuel burnt), which is all the teacher and the parser see of it.
"""

from __future__ import annotations

import re

import numpy as np

from agents.common.text import explain_weights, features_for_env, objective_weights, parse
from oracles import MultiObjectiveTeacher
from oracles.context import VECTOR_REWARDS_KEY
from oracles.queries import Comparison

LANDER = "mo-lunar-lander-continuous-v3"


def _parts(text: str) -> list[str]:
    """The objective phrases of an explanation, without their shares."""
    return re.findall(r"(?:about |, )([^,(]+?) \(\d+%\)", text)


def test_the_lander_s_objectives_are_named_apart_without_making_the_env():
    names = features_for_env(LANDER)  # no Box2D needed: a built-in feature set
    assert names == features_for_env("mo-lunar-lander-v3") and len(names) == 4
    assert "main engine" in names[2] and "side engine" in names[3]
    text = explain_weights([0.3, 0.14, 0.28, 0.28], names)
    parts = _parts(text)
    assert len(parts) == 4 and len(set(parts)) == 4, text
    assert "using a lot of energy" not in text, text  # the old, repeated, reversed phrase
    assert "more main engine fuel economy" in text and "more side engine fuel economy" in text


def test_names_that_share_a_description_say_the_weight_s_direction():
    names = ("landing", "shaping", "main engine fuel", "side engine fuel")
    text = explain_weights([0.3, 0.1, -0.4, -0.2], names)  # shares: |w| / sum |w|
    assert "less main engine fuel (40%)" in text and "less side engine fuel (20%)" in text, text
    assert len(set(_parts(text))) == 4
    up = explain_weights([0.3, 0.1, 0.4, 0.2], names)
    assert "more main engine fuel (40%)" in up and "more side engine fuel (20%)" in up, up


def test_a_person_who_wants_little_fuel_is_explained_so():
    """Teacher -> text -> parser -> signed weights -> explanation, on lander-shaped rewards.

    The hidden weights are positive on the fuel entries, which are minus the fuel burnt: the
    person wants little fuel. The texts the teacher writes, read back, must say so, and the
    two engines' mentions must stay apart.
    """
    names = features_for_env(LANDER)
    w = np.array([0.0, 0.0, 1.0, 0.4])
    teacher = MultiObjectiveTeacher(w, names, seed=0, max_reasons=2)
    rng = np.random.default_rng(0)
    parsed = []
    for _ in range(30):
        r = np.zeros((2, 10, 4))
        r[:, :, 2] = -rng.uniform(0, 1, (2, 10))  # main engine: minus the throttle
        r[:, :, 3] = -rng.uniform(0, 1, (2, 10))  # side engines
        q = Comparison(np.zeros((10, 2)), np.zeros((10, 2)),
                       context={VECTOR_REWARDS_KEY: r.tolist()})
        answer = teacher.compare(q)
        if answer.text:
            parsed.append(parse(answer.text, names))
    assert parsed
    signed = objective_weights(parsed, names)
    assert signed[2] > 0 and signed[3] > 0, signed  # economy wanted: little fuel burnt
    assert signed[2] > signed[3]  # the main engine matters more, as the hidden weights say
    text = explain_weights(np.abs(w) * np.sign(signed), names)
    assert "less" not in text and "more main engine fuel economy" in text, text
