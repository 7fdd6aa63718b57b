import numpy as np
import pytest

from agents import PIBB, RandomOptimization
from agents.blackbox import (
    DEFAULT_DECAY_ON,
    DEFAULT_SIGMA0,
    VARIANCE_READING_SIGMA0,
    InteractionTimes,
    pibb_weights,
)
from oracles.queries import ComparisonAnswer, RatingAnswer
from oracles.simulated.cup_and_ball import CAMERA_SCALE, CameraCostRater


class QuadraticEnv:
    """Stand-in for the cup: cost = distance to a target, hit when within `radius`."""

    def __init__(self, target, start, radius=0.05):
        self.target, self.w0, self.radius = np.asarray(target), np.asarray(start), radius
        self.rolled = []

    @property
    def unwrapped(self):
        return self

    def reset(self, seed=None):
        return self.w0.astype(np.float32), {}

    def rollout_batch(self, actions):
        infos = []
        for a in actions:
            self.rolled.append(np.array(a))
            c = float(np.linalg.norm(a - self.target))
            infos.append({"cost": c, "hit": c < self.radius,
                          "rollout": np.tile(a[:3], (4, 1)).astype(np.float32)})
        return infos


class CostRater:
    def __init__(self):
        self.asked = []

    def rate(self, q):
        self.asked.append(q)
        return RatingAnswer(int(np.clip(5 - 10 * q.context["cost"], 1, 5)))


class CostComparer:
    def __init__(self):
        self.asked = []

    def compare(self, q):
        self.asked.append(q)
        c0, c1 = q.context["first"]["cost"], q.context["second"]["cost"]
        return ComparisonAnswer(0.0 if c0 < c1 else 1.0)


def test_pibb_weights_closed_form():
    c = np.array([3.0, 1.0, 2.0])
    w = pibb_weights(c, h=10)
    raw = np.exp(-10 * (c - 1) / 2)
    np.testing.assert_allclose(w, raw / raw.sum())
    np.testing.assert_allclose(pibb_weights(np.ones(4)), 0.25)


def test_pibb_mean_is_weighted_average_and_sigma_decays():
    env = QuadraticEnv(np.zeros(6), np.full(6, 0.3))
    teacher = CostRater()
    agent = PIBB(env, teacher, sigma0=0.1, decay_on="variance", seed=0, max_rollouts=20,
                 stop_hits=100)
    agent.learn()
    first = np.array(env.rolled[:10])
    stars = np.array([a.stars for a in _answers(teacher, agent)[:10]], dtype=float)
    expected = pibb_weights(-stars) @ first
    # after the first batch the mean is that average; the second batch is drawn around it
    second = np.array(env.rolled[10:20])
    assert np.linalg.norm(second.mean(0) - expected) < 3 * 0.1 * np.sqrt(0.77378)
    # the variance reading: the decay multiplies the variance
    np.testing.assert_allclose(np.square(agent.result.sigmas), [0.01, 0.01 * 0.77378])
    assert agent.result.rollouts == 20 and agent.result.queries == 20


def _answers(teacher, agent):
    return [RatingAnswer(int(np.clip(5 - 10 * q.context["cost"], 1, 5))) for q in teacher.asked]


def test_stop_rule_five_consecutive_hits():
    env = QuadraticEnv(np.zeros(4), np.zeros(4), radius=1.0)  # everything hits
    agent = PIBB(env, CostRater(), sigma0=0.01, seed=0).learn()
    r = agent.result
    assert r.success and r.rollouts == 5 and r.first_hit == 1 and r.hit_ratio == 1.0
    ro = RandomOptimization(env, CostComparer(), sigma0=0.01, seed=0).learn()
    assert ro.result.success and ro.result.rollouts == 5


def test_budget_and_metrics_when_nothing_hits():
    env = QuadraticEnv(np.full(4, 10.0), np.zeros(4))
    times = InteractionTimes(rollout=10, rating=4, comparison=6, replays_per_rating=0,
                             replays_per_comparison=0)
    r = PIBB(env, CostRater(), sigma0=0.05, seed=1, times=times).learn().result
    assert not r.success and r.rollouts == 80 and r.first_hit is None and r.hit_ratio == 0
    assert r.interaction_time == pytest.approx(80 * 10 + 80 * 4)
    r2 = RandomOptimization(env, CostComparer(), sigma0=0.05, seed=1, times=times).learn().result
    assert r2.rollouts == 80 and r2.queries == 39  # the 40th pair ends the budget unasked
    assert r2.interaction_time == pytest.approx(80 * 10 + 39 * 6)


def test_random_optimization_moves_to_the_preferred_and_decays():
    env = QuadraticEnv(np.zeros(5), np.full(5, 0.5), radius=0.0)
    teacher = CostComparer()
    agent = RandomOptimization(env, teacher, sigma0=0.1, decay_on="variance", seed=3,
                               max_rollouts=10).learn()
    rolled = np.array(env.rolled)
    mean = np.full(5, 0.5)
    for k in range(4):  # the mirrored pair is symmetric about the mean; the better one wins
        a, b = rolled[2 * k], rolled[2 * k + 1]
        np.testing.assert_allclose((a + b) / 2, mean, atol=1e-12)
        mean = a if np.linalg.norm(a) < np.linalg.norm(b) else b
    np.testing.assert_allclose(np.square(agent.result.sigmas), 0.01 * 0.95 ** np.arange(5))
    assert np.linalg.norm(mean) < np.linalg.norm(np.full(5, 0.5))


def test_exploration_default_is_the_rate_as_an_sd_and_the_variance_reading_stays_selectable():
    env = QuadraticEnv(np.zeros(3), np.full(3, 0.5), radius=0.0)
    # Table I's exploration rate 0.01 read as a standard deviation, decayed as one
    assert (DEFAULT_SIGMA0, DEFAULT_DECAY_ON) == (0.01, "sigma")
    pibb = PIBB(env, CostRater(), seed=0, max_rollouts=80).learn().result
    ro = RandomOptimization(env, CostComparer(), seed=0, max_rollouts=80).learn().result
    # after 8 batches and after 40 pairs the SD is 0.01 c with c = 0.77378^8 = 0.95^40
    np.testing.assert_allclose(pibb.sigmas, 0.01 * 0.77378 ** np.arange(8))
    np.testing.assert_allclose(ro.sigmas, 0.01 * 0.95 ** np.arange(40))
    assert 0.77378 ** 8 == pytest.approx(0.95 ** 40, rel=1e-4)
    # the other reading: the rate is the variance, the decay multiplies the variance
    assert VARIANCE_READING_SIGMA0 ** 2 == pytest.approx(0.01)
    var = PIBB(env, CostRater(), seed=0, sigma0=VARIANCE_READING_SIGMA0, decay_on="variance",
               max_rollouts=20)
    np.testing.assert_allclose(np.square(var.learn().result.sigmas), [0.01, 0.01 * 0.77378])
    with pytest.raises(ValueError, match="decay_on must be 'variance' or 'sigma'"):
        RandomOptimization(env, CostComparer(), decay_on="sd")


def test_pibb_with_camera_costs_weights_the_distances():
    """The camera teacher's answers give PIBB the weights of the distances themselves."""
    env = QuadraticEnv(np.zeros(4), np.full(4, 0.3), radius=0.0)
    agent = PIBB(env, CameraCostRater(), scale=CAMERA_SCALE, seed=2, max_rollouts=20,
                 stop_hits=100).learn()
    first = np.array(env.rolled[:10])
    dist = np.linalg.norm(first, axis=1)
    second = np.array(env.rolled[10:20])
    expected_mean = pibb_weights(dist) @ first
    # the second batch is drawn around the new mean: its residuals are the exploration noise
    eps = (second - expected_mean) / agent.result.sigmas[1]
    assert np.abs(eps).max() < 5
    with pytest.raises(ValueError, match=r"Rating.scale must be \(-10000, 0\)"):
        PIBB(env, CameraCostRater(), seed=0, max_rollouts=10).learn()


def test_modelled_replays_enter_the_interaction_time():
    env = QuadraticEnv(np.full(4, 10.0), np.zeros(4))
    times = InteractionTimes(rollout=10, rating=4, comparison=6, replay=10,
                             replays_per_rating=0.5, replays_per_comparison=1.0)
    r = PIBB(env, CostRater(), seed=1, times=times, max_rollouts=20).learn().result
    assert r.replays == pytest.approx(10) and r.replays_per_query == pytest.approx(0.5)
    assert r.interaction_time == pytest.approx(20 * 10 + 20 * 4 + 10 * 10)
    r = RandomOptimization(env, CostComparer(), seed=1, times=times, max_rollouts=20).learn()
    assert r.result.replays_per_query == pytest.approx(1.0)
    assert r.result.interaction_time == pytest.approx(20 * 10 + 9 * 6 + 9 * 10)


def test_more_than_80_rollouts_needs_saying_so():
    env = QuadraticEnv(np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="max_rollouts must be <= 80"):
        PIBB(env, CostRater(), max_rollouts=81)
    PIBB(env, CostRater(), max_rollouts=81, allow_more_rollouts=True)
    with pytest.raises(ValueError, match="sigma0 must be a positive"):
        RandomOptimization(env, CostComparer(), sigma0=0.0)
