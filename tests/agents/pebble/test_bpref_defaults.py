"""B-Pref's PEBBLE settings: query pool, intrinsic input, reset update, and its SAC."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import yaml

from agents.common.bpref_sac import BPREF_SAC, BPrefSACPolicy, bpref_sac_kwargs
from agents.common.buffers import TrueRewardReplayBuffer, recent_episode_mask, sample_segment_pairs
from agents.common.fast_sac import FastSAC
from agents.pebble import PEBBLE
from oracles import ScriptedTeacher
from prefenvs.experiments.pebble import PebbleConfig

ROOT = Path(__file__).resolve().parents[3]


def _buffer(lengths, running=3):
    """A buffer holding finished episodes of the given lengths, then a running one."""
    obs_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float32)
    act_space = gym.spaces.Box(-1, 1, (1,), np.float32)
    buf = TrueRewardReplayBuffer(1000, obs_space, act_space, device="cpu")
    for length in [*lengths, running]:
        for t in range(length):
            done = np.array([t == length - 1 and length != running])
            buf.add(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.ones(1), done,
                    [{}])
    return buf


def test_recent_episode_mask_keeps_the_last_finished_episodes():
    buf = _buffer([10, 10, 10, 10], running=3)  # episodes 0-3 finished, 4 running
    ids = buf.episode_ids[buf.chronological(), 0]
    mask = recent_episode_mask(buf, 2)[:, 0]
    assert set(ids[mask]) == {2, 3}
    assert mask.sum() == 20
    assert recent_episode_mask(buf, 100)[:, 0].sum() == 40  # the running one never
    with pytest.raises(ValueError, match="episodes"):
        recent_episode_mask(buf, 0)


def test_recent_episode_mask_counts_running_episodes_before_any_finishes():
    buf = _buffer([], running=30)
    assert recent_episode_mask(buf, 5).all()


def test_segments_come_only_from_recent_episodes():
    buf = _buffer([10, 10, 10, 10], running=3)
    pairs = sample_segment_pairs(buf, 200, 5, np.random.default_rng(0), recent_episodes=1)
    assert pairs is not None
    assert set(np.unique(buf.episode_ids[pairs.slots, pairs.envs])) == {3}
    everywhere = sample_segment_pairs(buf, 200, 5, np.random.default_rng(0))
    assert len(np.unique(buf.episode_ids[everywhere.slots, everywhere.envs])) == 4


@pytest.mark.parametrize("where, field", [("observation", "observations"),
                                          ("next_observation", "next_observations")])
def test_intrinsic_reward_is_computed_on_the_chosen_states(env, tiny, where, field):
    model = PEBBLE("MlpPolicy", env, ScriptedTeacher("oracle"), intrinsic_input=where, **tiny)
    with pytest.warns(UserWarning, match="before the first feedback round"):
        model.learn(150)  # before the first round: the sample hook gives the intrinsic reward
    seen = []
    raw = model.state_entropy.raw
    model.state_entropy.raw = lambda q, p: seen.append(q.clone()) or raw(q, p)
    batch = model.replay_buffer.sample(16)
    seen.clear()
    model._intrinsic_reward(batch)
    th.testing.assert_close(seen[0], getattr(batch, field).reshape(16, -1).float())


def test_intrinsic_input_is_checked(env, tiny):
    with pytest.raises(ValueError, match="intrinsic_input"):
        PEBBLE("MlpPolicy", env, ScriptedTeacher("oracle"), intrinsic_input="state", **tiny)


def test_reset_update_takes_gradient_steps_after_the_critic_reset(env, tiny):
    first_round = tiny["learning_starts"] + tiny["unsup_steps"]
    counts = {}
    for n in (0, 7):
        model = PEBBLE("MlpPolicy", gym.make("Pendulum-v1"), ScriptedTeacher("oracle"),
                       reset_update=n, **tiny)
        model.learn(first_round + 5)
        assert model.rounds == 1
        counts[n] = model._n_updates
    assert counts[7] - counts[0] == 7
    with pytest.raises(ValueError, match="reset_update"):
        PEBBLE("MlpPolicy", env, ScriptedTeacher("oracle"), reset_update=-1, **tiny)


def test_temperature_has_its_own_learning_rate_and_start(env):
    model = FastSAC("MlpPolicy", env, ent_coef="auto_0.1", ent_coef_lr=1e-4,
                    learning_rate=3e-4, learning_starts=50, batch_size=16,
                    policy_kwargs={"net_arch": [8]}, seed=0)
    assert float(model.log_ent_coef.detach().exp()) == pytest.approx(0.1)
    model.learn(60)
    assert model.ent_coef_optimizer.param_groups[0]["lr"] == 1e-4
    assert model.actor.optimizer.param_groups[0]["lr"] == 3e-4
    with pytest.raises(ValueError, match="ent_coef_lr"):
        FastSAC("MlpPolicy", env, ent_coef_lr=0.0)


def test_target_update_interval_counts_over_calls(env):
    model = FastSAC("MlpPolicy", env, target_update_interval=2, learning_starts=0,
                    batch_size=8, policy_kwargs={"net_arch": [8]}, seed=0)
    model.learn(20)  # fills the buffer
    assert model.uses_fast_step
    changed = []
    for _ in range(4):
        before = [p.clone() for p in model.critic_target.parameters()]
        n = model._n_updates
        model.train(1, batch_size=8)
        target = model.critic_target.parameters()
        moved = any(not th.equal(a, b) for a, b in zip(before, target, strict=True))
        changed.append((n % 2 == 0, moved))
    assert all(even == moved for even, moved in changed)


def test_bpref_log_std_is_tanh_squashed_into_its_bounds(env):
    model = PEBBLE("MlpPolicy", env, ScriptedTeacher("oracle"), log_std_bounds=(-5, 2),
                   policy_kwargs={"net_arch": [8]}, seed=0)
    assert isinstance(model.policy, BPrefSACPolicy) and model.uses_fast_step
    actor = model.actor
    with th.no_grad():
        actor.log_std.bias.fill_(0.0)
        actor.log_std.weight.normal_(0, 100.0)  # raw log-std far outside the bounds
        obs = th.randn(64, 3)
        _, log_std, _ = actor.get_action_dist_params(obs)
        raw = actor.log_std(actor.latent_pi(obs))
    expected = -5 + 3.5 * (np.tanh(raw.numpy()) + 1)
    np.testing.assert_allclose(log_std.numpy(), expected, rtol=1e-5, atol=1e-5)
    assert log_std.min() >= -5 and log_std.max() <= 2


def test_bpref_policy_survives_save_and_load(env, tmp_path):
    model = FastSAC("MlpPolicy", env, log_std_bounds=(-4, 1), policy_kwargs={"net_arch": [8]},
                    seed=0)
    model.save(tmp_path / "m.zip")
    again = FastSAC.load(tmp_path / "m.zip", env=env)
    assert isinstance(again.policy, BPrefSACPolicy)
    assert again.actor.log_std_bounds == (-4.0, 1.0)
    assert again.uses_fast_step and again._plan.actor.log_std_bounds == (-4.0, 1.0)
    with pytest.raises(ValueError, match="log_std_bounds"):
        FastSAC("CnnPolicy", env, log_std_bounds=(-5, 2))


@pytest.mark.parametrize("name", ["pebble_metaworld.yaml", "pebble_buttonpress_100k.yaml"])
def test_paper_configs_match_bpref_button_press(name):
    """B-Pref's scripts/button_press/{10000,20000}/*/run_PEBBLE.sh and sac_metaworld.yaml."""
    data = yaml.safe_load((ROOT / "configs" / name).read_text())
    config = PebbleConfig.model_validate(data)
    p, sac = config.pebble, config.sac
    # reward_batch is 50 with max_feedback 10000 and 100 with 20000 in B-Pref's scripts
    assert p.reward_batch == (100 if p.max_feedback >= 20000 else 50)
    assert (p.num_interact, p.segment_len, p.unsup_steps, p.large_batch) == (5000, 50, 9000, 10)
    assert p.reward_max_epochs == 10 and p.reset_update == 100
    assert p.query_episodes == 100 and p.intrinsic_input == "observation"
    want = BPREF_SAC["metaworld"]
    assert sac.net_arch == want["net_arch"]
    for key in ("learning_rate", "batch_size", "ent_coef", "ent_coef_lr",
                "target_update_interval", "tau", "gamma", "learning_starts"):
        assert getattr(sac, key) == want[key], key
    assert tuple(sac.log_std_bounds) == (-5.0, 2.0)


def test_bpref_sac_kwargs_build_a_model(env):
    kwargs = bpref_sac_kwargs("metaworld")
    kwargs["policy_kwargs"]["net_arch"] = [8]
    model = FastSAC("MlpPolicy", env, log_std_bounds=(-5, 2), **kwargs)
    assert model.target_update_interval == 2 and model.batch_size == 512
    with pytest.raises(KeyError, match="suite"):
        bpref_sac_kwargs("atari")


def test_an_epoch_is_one_pass_of_ceil_n_over_b_minibatches_as_bpref_counts():
    """B-Pref's train_reward: ceil(N / 128) minibatches per pass, reward_update passes."""
    from agents.common.reward_models import RewardEnsemble

    rng = np.random.default_rng(0)
    seg0, seg1 = rng.normal(size=(2, 50, 4, 3)).astype(np.float32)
    mu = rng.integers(0, 2, 50).astype(np.float32)
    model = RewardEnsemble(3, hidden_sizes=(4,), precision="float32", seed=0)
    result = model.train(seg0, seg1, mu, batch_size=16, max_epochs=3, target_accuracy=1.0)
    assert (result.epochs, result.minibatches) == (3, 3 * 4)
    result = model.train(seg0, seg1, mu, batch_size=128, max_epochs=10, target_accuracy=1.0)
    assert result.minibatches == 10  # 50 labels, batch 128: one Adam step per epoch


def test_committed_button_press_run_is_the_bpref_config_and_says_what_the_docs_say():
    """docs/results/pebble_buttonpress_30k came from configs/pebble_buttonpress_100k.yaml with
    only the step budget and the seeds changed, and docs/pebble.md's reading of it holds."""
    import csv

    results = ROOT / "docs" / "results" / "pebble_buttonpress_30k"
    ran = PebbleConfig.model_validate(yaml.safe_load((results / "config.yaml").read_text()))
    data = yaml.safe_load((ROOT / "configs" / "pebble_buttonpress_100k.yaml").read_text())
    data.update(total_timesteps=30000, seeds=[0])
    assert ran == PebbleConfig.model_validate(data)
    with (results / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    pebble = [r for r in rows if r["learner"] == "pebble"]
    sac = [r for r in rows if r["learner"] == "sac"]
    assert [int(r["timestep"]) for r in pebble] == list(range(5000, 30001, 5000))
    assert all(float(r["success_rate"]) == 0.0 for r in pebble)  # "has not started"
    assert max(float(r["eval_return"]) for r in pebble) < 120
    assert float(sac[-1]["success_rate"]) == 1.0 and float(sac[2]["success_rate"]) == 0.8
