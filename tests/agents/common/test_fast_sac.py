"""FastSAC against SB3's own SAC.train: same updates from the same state, and SB3's features."""

import copy

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.logger import configure

import agents.common.fast_sac as fast_sac_module
from agents.common import relu_mlp
from agents.common.bpref_sac import BPrefSACPolicy
from agents.common.cpu_kernels import bfloat16_matmul_error, fused_linear_relu_error
from agents.common.fast_sac import FastSAC, fast_step_plan

BFLOAT16_WARNING = "ignore:sac_precision='bfloat16'"
"""Filter for FastSAC's bfloat16 warning (which CPU features it names depends on the machine)."""


ACTORS = {
    "sb3": {},
    # B-Pref's SAC (agents.common.bpref_sac): tanh-bounded log-std, alpha from 0.1 with its own
    # learning rate, the target every 2 updates
    "bpref": dict(log_std_bounds=(-5, 2), ent_coef="auto_0.1", ent_coef_lr=1e-4,
                  target_update_interval=2),
}
"""The actors the fast step covers, as FastSAC keyword arguments."""


def _kwargs(**policy):
    return dict(learning_starts=60, batch_size=32, seed=0, verbose=0,
                policy_kwargs={"net_arch": [24, 24], **policy})


def _reference(actor, env, **kwargs):
    """SB3's own step: SAC for SB3's actor, FastSAC(core="sb3") (SAC.train) for B-Pref's."""
    if actor == "sb3":
        return SAC("MlpPolicy", env, **kwargs)
    ref = FastSAC("MlpPolicy", env, core="sb3", **{**ACTORS[actor], **kwargs})
    assert isinstance(ref.policy, BPrefSACPolicy) and not ref.uses_fast_step
    return ref


def _copy_state(ref, fast):
    # deep copies: load_state_dict keeps the given tensors, which would share Adam's moments
    fast.set_parameters(copy.deepcopy(ref.get_parameters()), exact_match=True)
    if ref.log_ent_coef is not None:
        fast.log_ent_coef.data.copy_(ref.log_ent_coef.data)
    fast._n_updates = ref._n_updates  # the target interval's phase
    fast.replay_buffer = copy.deepcopy(ref.replay_buffer)
    for m in (ref, fast):
        m.set_logger(configure(None, []))


def _twins(optimizer_class=th.optim.Adam, actor="sb3", **fast_kwargs):
    """SB3's step after 20 updates, and a FastSAC holding an exact copy of its whole state."""
    ref = _reference(actor, gym.make("Pendulum-v1"), **_kwargs(optimizer_class=optimizer_class))
    ref.learn(80)
    fast = FastSAC("MlpPolicy", gym.make("Pendulum-v1"), **ACTORS[actor],
                   **_kwargs(optimizer_class=optimizer_class), **fast_kwargs)
    _copy_state(ref, fast)
    return ref, fast


def _train_both(ref, fast, calls, gradient_steps=1):
    """``calls`` train calls of ``gradient_steps`` each, seeded alike for both models.

    SB3 counts the target interval within a call, FastSAC over the run: from an even update
    count, calls of ``target_update_interval`` steps move both targets on the same updates.
    """
    for call in range(calls):  # the same minibatch (numpy) and the same action noise (torch)
        for m in (ref, fast):
            np.random.seed(call)
            th.manual_seed(call)
            m.train(gradient_steps, m.batch_size)


@pytest.mark.parametrize("fused", [False, True], ids=["addmm", "fused"])
@pytest.mark.parametrize("actor", sorted(ACTORS))
@pytest.mark.parametrize("optimizer_class", [th.optim.SGD, th.optim.Adam])
def test_same_updates_as_sb3(optimizer_class, actor, fused, monkeypatch):
    """One call (SGD: the gradients themselves) and three (Adam) land on SB3's parameters.

    B-Pref's actor: calls of 2 updates, so that the target moves every 2 updates in both.
    ``fused``: float32 layers in oneDNN's fused linear + ReLU (where this CPU has it), which
    the step keeps for bfloat16 only (``relu_mlp.FUSED_DTYPES``).
    """
    if fused:
        monkeypatch.setattr(relu_mlp, "FUSED_DTYPES", frozenset({th.float32, th.bfloat16}))
    ref, fast = _twins(optimizer_class, actor)
    assert fast.uses_fast_step and fast._plan.actor.log_std_bounds == (
        ACTORS[actor].get("log_std_bounds"))
    calls = 1 if optimizer_class is th.optim.SGD else 3
    _train_both(ref, fast, calls, gradient_steps=fast.target_update_interval)
    assert fast._n_updates == ref._n_updates
    if actor == "bpref":
        assert fast.ent_coef_optimizer.param_groups[0]["lr"] == 1e-4
        assert ref.ent_coef_optimizer.param_groups[0]["lr"] == 1e-4
    for (name, a), (_, b) in zip(ref.policy.state_dict().items(),
                                 fast.policy.state_dict().items(), strict=True):
        th.testing.assert_close(b, a, rtol=1e-5, atol=1e-6, msg=name)
    th.testing.assert_close(fast.log_ent_coef, ref.log_ent_coef, rtol=1e-5, atol=1e-7)
    for key in ("train/critic_loss", "train/actor_loss", "train/ent_coef", "train/ent_coef_loss"):
        assert fast.logger.name_to_value[key] == pytest.approx(ref.logger.name_to_value[key],
                                                               rel=1e-5), key


@pytest.mark.parametrize("actor", sorted(ACTORS))
def test_same_gradients_where_the_log_std_leaves_its_range(actor):
    """A raw log-std on both sides of SB3's cap 2 (clamped: no gradient above it) or
    saturating B-Pref's tanh: one SGD update, i.e. the gradients, still SB3's.

    (Not SB3's floor -20: there std = 2e-9 vanishes beside the mean in float32, so SB3's
    log-density of ``mean + eps std`` loses its ``eps^2`` term, which the closed form keeps.)
    """
    ref, fast = _twins(th.optim.SGD, actor)
    for m in (ref, fast):
        with th.no_grad():
            m.actor.log_std.weight.mul_(400.0)
            m.actor.log_std.bias.fill_(2.0)
    with th.no_grad():
        obs = th.as_tensor(ref.replay_buffer.observations[:60, 0])
        raw = ref.actor.log_std(ref.actor.latent_pi(obs))
    assert (raw < 0).any() and (raw > 4).any()  # either side of SB3's cap and tanh saturated
    _train_both(ref, fast, 1)
    for (name, a), (_, b) in zip(ref.policy.state_dict().items(),
                                 fast.policy.state_dict().items(), strict=True):
        th.testing.assert_close(b, a, rtol=1e-5, atol=1e-6, msg=name)


@pytest.mark.parametrize("actor", sorted(ACTORS))
def test_learn_matches_sb3_end_to_end(actor):
    """The same seed, then learn(): random steps, 40 updates with fused Adam and the fast
    exploration actions draw the same numbers and end on SB3's parameters (float rounding).

    (B-Pref's with its target every update here: in learn's one-step calls SB3's interval
    counts within each call, so SB3's own step would move it every update anyway.)
    """
    every_update = {"target_update_interval": 1} if actor == "bpref" else {}
    ref = _reference(actor, gym.make("Pendulum-v1"), **_kwargs(), **every_update)
    ref.learn(100)
    fast = FastSAC("MlpPolicy", gym.make("Pendulum-v1"),
                   **{**ACTORS[actor], **every_update}, **_kwargs())
    assert fast.uses_fast_step
    fast.learn(100)
    assert fast.critic.optimizer.param_groups[0]["fused"] is True
    for (name, a), (_, b) in zip(ref.policy.state_dict().items(),
                                 fast.policy.state_dict().items(), strict=True):
        th.testing.assert_close(b, a, rtol=1e-4, atol=1e-6, msg=name)
    np.testing.assert_allclose(fast.replay_buffer.actions[:100], ref.replay_buffer.actions[:100],
                               rtol=1e-4, atol=1e-6)


def test_fixed_entropy_coefficient_and_target_interval():
    ref = SAC("MlpPolicy", gym.make("Pendulum-v1"), ent_coef=0.1, target_update_interval=2,
              **_kwargs(optimizer_class=th.optim.SGD))
    ref.learn(70)
    fast = FastSAC("MlpPolicy", gym.make("Pendulum-v1"), ent_coef=0.1, target_update_interval=2,
                   **_kwargs(optimizer_class=th.optim.SGD))
    _copy_state(ref, fast)
    for m in (ref, fast):  # two steps in one call: the target moves once (gradient_step 0)
        np.random.seed(1)
        th.manual_seed(1)
        m.train(2, m.batch_size)
    for (name, a), (_, b) in zip(ref.policy.state_dict().items(),
                                 fast.policy.state_dict().items(), strict=True):
        th.testing.assert_close(b, a, rtol=1e-5, atol=1e-6, msg=name)


@pytest.mark.filterwarnings(BFLOAT16_WARNING)
@pytest.mark.parametrize("actor", sorted(ACTORS))
def test_bfloat16_step_stays_close(actor):
    """bfloat16 products: the same update up to bfloat16 rounding (8 bits of mantissa).

    Whichever kernels this CPU has: the fused oneDNN linear + ReLU where it exists, plain
    bfloat16 addmm + ReLU where it does not (AVX2-only CPUs), float32 where bfloat16 fails.
    """
    ref, fast = _twins(th.optim.SGD, actor, precision="bfloat16")
    assert fast.step_precision == ("float32" if bfloat16_matmul_error() else "bfloat16")
    before = copy.deepcopy(ref.policy.state_dict())
    _train_both(ref, fast, 1)
    for name, a in ref.policy.state_dict().items():
        if name.startswith("critic_target"):
            continue
        step_ref = a - before[name]
        step_fast = fast.policy.state_dict()[name] - before[name]
        scale = step_ref.abs().max()
        assert (step_fast - step_ref).abs().max() <= 0.05 * scale + 1e-9, name


def test_bfloat16_falls_back_to_float32_where_its_products_fail(monkeypatch):
    """A CPU whose bfloat16 products fail: a warning with the reason, then float32's update."""
    monkeypatch.setattr(fast_sac_module, "bfloat16_matmul_error", lambda: "RuntimeError: probe")
    with pytest.warns(UserWarning, match=r"bfloat16 products fail on this CPU \(RuntimeError: "
                                         r"probe\); the fast step runs in float32"):
        ref, fast = _twins(th.optim.SGD, precision="bfloat16")
    assert fast.precision == "bfloat16" and fast.step_precision == "float32"
    _train_both(ref, fast, 1)
    for (name, a), (_, b) in zip(ref.policy.state_dict().items(),
                                 fast.policy.state_dict().items(), strict=True):
        th.testing.assert_close(b, a, rtol=1e-5, atol=1e-6, msg=name)


def test_missing_fused_kernel_runs_plain_products(monkeypatch):
    """Without oneDNN's fused linear + ReLU a layer is addmm + ReLU: the same numbers, and
    bfloat16 asked for on such a CPU says which kernel is missing."""
    x = th.randn(64, 3, generator=th.Generator().manual_seed(0))
    model = FastSAC("MlpPolicy", gym.make("Pendulum-v1"), **_kwargs())
    ws = relu_mlp.weights(model._plan.critics[0], None)
    x = th.cat([x, th.zeros(64, 1)], dim=1)
    monkeypatch.setattr(relu_mlp, "FUSED_DTYPES", frozenset({th.float32, th.bfloat16}))
    kept, _ = relu_mlp.forward(ws, x, relu_last=False)  # fused where this CPU has the kernel
    for module in (relu_mlp, fast_sac_module):
        monkeypatch.setattr(module, "fused_linear_relu_error", lambda dtype: "missing")
    plain, _ = relu_mlp.forward(ws, x, relu_last=False)
    th.testing.assert_close(plain, kept, rtol=1e-5, atol=1e-6)
    monkeypatch.setattr(fast_sac_module, "bfloat16_matmul_error", lambda: None)
    with pytest.warns(UserWarning, match=r"fused bfloat16 linear \+ ReLU kernel is missing on "
                                         r"this CPU \(missing\)"):
        bf16 = FastSAC("MlpPolicy", gym.make("Pendulum-v1"), precision="bfloat16", device="cpu",
                       **_kwargs())
    assert bf16.step_precision == "bfloat16"


@pytest.mark.parametrize("dtype", [th.float32, th.bfloat16])
def test_kernel_probes_agree_with_the_kernels(dtype):
    """The fused-kernel probe says None exactly when the kernel runs here (no CPU assumed)."""
    x, w = th.ones(2, 32, dtype=dtype), th.ones(4, 32, dtype=dtype)
    try:
        out = th.ops.mkldnn._linear_pointwise(x, w, th.zeros(4, dtype=dtype), "relu", [], "")
        runs = bool(th.all(out.float() == 32))
    except RuntimeError:
        runs = False
    assert (fused_linear_relu_error(dtype) is None) == runs


@pytest.mark.parametrize("actor", sorted(ACTORS))
def test_exploration_actions_follow_the_policy(actor):
    """After learning_starts the fast path draws SB3's action for the same noise."""
    ref, fast = _twins(actor=actor)
    obs = np.asarray([[0.3, -0.9, 1.5]], dtype=np.float32)
    for m in (ref, fast):
        m._last_obs = obs
        m.num_timesteps = 100
    th.manual_seed(5)
    a_ref, buf_ref = ref._sample_action(60)
    th.manual_seed(5)
    a_fast, buf_fast = fast._sample_action(60)
    np.testing.assert_allclose(a_fast, a_ref, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(buf_fast, buf_ref, rtol=1e-5, atol=1e-6)
    assert a_fast.shape == (1, 1) and np.abs(a_fast).max() <= 2.0  # Pendulum's torque bound


@pytest.mark.filterwarnings(BFLOAT16_WARNING)
def test_learn_save_load_and_fallbacks(tmp_path):
    env = gym.make("Pendulum-v1")
    model = FastSAC("MlpPolicy", env, precision="bfloat16", **_kwargs())
    assert model.critic.optimizer.param_groups[0]["fused"] is True
    model.learn(100)
    assert model.logger.name_to_value["train/n_updates"] == 40
    model.save(tmp_path / "fast.zip")
    loaded = FastSAC.load(tmp_path / "fast.zip", env=env)
    assert loaded.precision == "bfloat16" and loaded.uses_fast_step
    assert loaded.step_precision == model.step_precision
    obs = env.observation_space.sample()
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0],
                               model.predict(obs, deterministic=True)[0], rtol=1e-6)
    loaded.learn(20, reset_num_timesteps=False)
    # what the fast step cannot read falls back to SB3's own train
    tanh = FastSAC("MlpPolicy", env, **_kwargs(activation_fn=th.nn.Tanh))
    assert fast_step_plan(tanh) is None and not tanh.uses_fast_step
    tanh.learn(70)
    assert not FastSAC("MlpPolicy", env, core="sb3", **_kwargs()).uses_fast_step
    with pytest.raises(ValueError, match="core must be one of"):
        FastSAC("MlpPolicy", env, core="jax")
    with pytest.raises(ValueError, match="precision must be one of"):
        FastSAC("MlpPolicy", env, precision="float16")


@pytest.mark.parametrize("hardware", [True, False])
def test_bfloat16_without_hardware_support_warns(monkeypatch, hardware):
    import warnings

    monkeypatch.setattr(th.cpu, "_is_amx_tile_supported", lambda: hardware)
    monkeypatch.setattr(th.cpu, "_is_avx512_bf16_supported", lambda: False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        FastSAC("MlpPolicy", gym.make("Pendulum-v1"), precision="bfloat16", device="cpu",
                **_kwargs())
        FastSAC("MlpPolicy", gym.make("Pendulum-v1"), device="cpu", **_kwargs())  # float32
    emulated = [w for w in caught if "without AMX or AVX512-BF16" in str(w.message)]
    assert len(emulated) == (0 if hardware else 1)
