"""MOSAIC (Marta, Holk, Leite): one reward ensemble per objective; r_Ω = Σ w_i r_i.

Each objective's ensemble learns from preferences augmented with per-objective labels,
highlights and the teacher's words.

Built on :class:`agents.PEBBLE` (SB3 SAC, unsupervised pre-training, relabelling, label store,
save/load), replacing only the feedback round. Every choice the paper leaves open, as made here:

- **Environment.** The env returns the scalarized true reward and the objective vector in
  ``info["vector_reward"]`` (MO-Gymnasium's ``LinearReward`` wrapper does both;
  :func:`make_mosaic_env` applies it with the teacher's hidden weights, which only a simulated
  teacher and the evaluation see). :class:`VectorRewardReplayBuffer` keeps the vectors apart
  from the learner, like the scalar true rewards.
- **Per-objective models.** Objective i has its own :class:`~agents.reward_models.RewardEnsemble`
  r_i, trained on the pairs for which the answer has a label for objective i: the teacher's
  ``per_objective`` label, else one read from its text (:func:`oracles.text.labels_from_records`).
  A label says which segment is *better* on that objective, so r_i estimates goodness on i.
- **Highlights.** A highlight (segment, [start, stop), best/worst) of objective i adds
  ``∓ λ Σ_t γ^(t - start) r_i(s_t, a_t) / L`` to r_i's cross-entropy: best stretches are pushed
  up, worst ones down (λ = ``highlight_lambda`` = 0.1, γ = ``highlight_gamma`` = 0.9, L the
  stretch's length).
- **Weights Ω_w.** ``weights="uniform"``: w_i = 1/k (MOSAIC). ``weights="language"``: the
  magnitudes of :func:`oracles.text.objective_weights` over every text so far, with a uniform
  prior worth one record, re-estimated after each round (Weighted MOSAIC). A sequence fixes
  them. Since each r_i already measures goodness, w_i >= 0 says how much objective i matters.
- **Query selection.** Weighted ensemble variance: score = Σ_i w_i Var_m P_i^m(seg1 ≻ seg0)
  over the ensemble members m, top ``reward_batch`` of a pool of ``reward_batch x large_batch``
  pairs; the first round is uniform, as in PEBBLE.
- **Reward.** The buffer holds r_Ω(s, a) = Σ_i w_i mean_m r_i^m(s, a), relabelled after every
  round.

Logger keys: ``mosaic/weight_<objective>``, ``mosaic/accuracy_<objective>``, ``mosaic/texts``,
plus PEBBLE's ``pebble/*``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from mo_gymnasium.wrappers import LinearReward
from stable_baselines3.common.type_aliases import GymEnv
from torch import nn

from agents.pebble import PEBBLE
from agents.query_selection import disagreement_scores, select_queries
from agents.reward_models import (
    RewardEnsemble,
    TrainResult,
    relabel_replay_buffer,
)
from agents.segments import SegmentPairs, TrueRewardReplayBuffer
from oracles.queries import Comparison, ComparisonAnswer
from oracles.text import TextParser, get_parser, labels_from_records, objective_weights
from oracles.text.records import ParsedFeedback
from prefenvs.errors import PrefenvsError

__all__ = [
    "MOSAIC",
    "MultiObjectiveReward",
    "VectorRewardReplayBuffer",
    "ObjectiveMismatchError",
    "make_mosaic_env",
    "train_with_highlights",
    "VECTOR_REWARDS_KEY",
]

VECTOR_REWARDS_KEY = "vector_rewards"
"""Query context key of the per-step vector rewards, shape (2, T, k) (simulated teachers)."""


class ObjectiveMismatchError(PrefenvsError, ValueError):
    """The objectives given do not match the environment's reward dimension."""


def make_mosaic_env(env_id: str, weights: Sequence[float], **kwargs: Any) -> gym.Env:
    """Make a multi-objective env that returns w·r as reward and r in ``info["vector_reward"]``.

    Args:
        env_id: a registered multi-objective id (``prefenvs/SocialNav-v0``, ``mo-hopper-v5``...).
        weights: the hidden weights w, shape (k,) with k the env's reward dimension.
        **kwargs: passed to :func:`gymnasium.make`.

    Raises:
        ObjectiveMismatchError: if ``len(weights)`` differs from the env's ``reward_dim``.
    """
    env = gym.make(env_id, **kwargs)
    space = getattr(env.unwrapped, "reward_space", None)
    if space is None:
        raise ObjectiveMismatchError(f"env {env_id!r} has no reward_space (not multi-objective)")
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != space.shape:
        env.close()
        raise ObjectiveMismatchError(
            f"weights must have the env's reward shape {space.shape} ({env_id}), got {w.shape}"
        )
    return LinearReward(env, weight=w)


class VectorRewardReplayBuffer(TrueRewardReplayBuffer):
    """:class:`~agents.segments.TrueRewardReplayBuffer` that also keeps the objective vectors.

    ``true_vectors`` has shape (buffer_size, n_envs, reward_dim) and is filled from each
    transition's ``info["vector_reward"]``; like ``true_rewards`` only a simulated teacher and
    the evaluation read it.

    Args:
        reward_dim: k, the number of objectives; the other arguments are those of
            :class:`~agents.segments.TrueRewardReplayBuffer`.
    """

    def __init__(self, *args: Any, reward_dim: int = 1, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if reward_dim < 1:
            raise ValueError(f"reward_dim must be >= 1, got {reward_dim}")
        self.reward_dim = int(reward_dim)
        self.true_vectors = np.zeros(
            (self.buffer_size, self.n_envs, self.reward_dim), dtype=np.float32
        )
        """Objective vectors, shape (buffer_size, n_envs, reward_dim)."""

    def add(self, obs, next_obs, action, reward, done, infos) -> None:  # noqa: D102
        vectors = []
        for i, info in enumerate(infos):
            v = np.asarray(info.get("vector_reward", ()), dtype=np.float32).reshape(-1)
            if v.shape != (self.reward_dim,):
                raise ObjectiveMismatchError(
                    f"info['vector_reward'] of env {i} must have shape ({self.reward_dim},) "
                    f"(one entry per objective), got {v.shape}; wrap the env with "
                    "agents.mosaic.make_mosaic_env or mo_gymnasium.wrappers.LinearReward"
                )
            vectors.append(v)
        self.true_vectors[self.pos] = np.stack(vectors)
        super().add(obs, next_obs, action, reward, done, infos)


class _Optimizers:
    """The Adam optimizers of several ensembles behind one state_dict (for SB3's save)."""

    def __init__(self, optimizers: list[th.optim.Optimizer]) -> None:
        self.optimizers = optimizers

    def state_dict(self) -> dict[str, Any]:
        return {str(i): opt.state_dict() for i, opt in enumerate(self.optimizers)}

    def load_state_dict(self, state: dict[str, Any], strict: bool = True) -> None:
        for i, opt in enumerate(self.optimizers):
            opt.load_state_dict(state[str(i)])


@dataclass(frozen=True)
class VectorSegmentPairs(SegmentPairs):
    """Segment pairs with the true vector rewards of their steps (simulated teachers only)."""

    vec0: np.ndarray | None = None
    """Vector rewards along the first segments, shape (N, T, k)."""
    vec1: np.ndarray | None = None
    """Vector rewards along the second segments, shape (N, T, k)."""


class MultiObjectiveReward:
    """One :class:`~agents.reward_models.RewardEnsemble` per objective and the weights Ω_w.

    Args:
        input_dim: width D of an (s, a) row.
        n_objectives: k.
        weights: initial Ω_w, shape (k,), >= 0 (default uniform).
        seed: seed of ensemble i is ``seed + i`` (None: unseeded).
        **ensemble_kwargs: passed to every :class:`RewardEnsemble`.
    """

    def __init__(
        self,
        input_dim: int,
        n_objectives: int,
        weights: Sequence[float] | None = None,
        *,
        seed: int | None = None,
        **ensemble_kwargs: Any,
    ) -> None:
        if n_objectives < 1:
            raise ValueError(f"n_objectives must be >= 1, got {n_objectives}")
        self.ensembles = [
            RewardEnsemble(input_dim, seed=None if seed is None else seed + i, **ensemble_kwargs)
            for i in range(n_objectives)
        ]
        self.members = nn.ModuleList([e.members for e in self.ensembles])
        """All ensembles' networks (one state_dict for saving)."""
        self.optimizer = _Optimizers([e.optimizer for e in self.ensembles])
        """All ensembles' optimizers (one state_dict for saving)."""
        self.weights = np.full(n_objectives, 1.0 / n_objectives)
        if weights is not None:
            self.set_weights(weights)

    @property
    def n_objectives(self) -> int:
        """The number of objectives k."""
        return len(self.ensembles)

    def set_weights(self, weights: Sequence[float]) -> None:
        """Set Ω_w (shape (k,), finite, >= 0, not all 0); they are normalized to sum 1."""
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (self.n_objectives,) or not np.isfinite(w).all() or (w < 0).any():
            raise ValueError(
                f"weights must be {self.n_objectives} finite values >= 0, got {w.tolist()}"
            )
        if w.sum() <= 0:
            raise ValueError(f"weights must not all be 0, got {w.tolist()}")
        self.weights = w / w.sum()

    def objective_rewards(self, rows: np.ndarray) -> np.ndarray:
        """Per-objective predicted rewards (member means), shape (k, N) for rows (N, D)."""
        return np.stack([e.predict(rows) for e in self.ensembles])

    def predict(self, rows: np.ndarray) -> np.ndarray:
        """r_Ω of rows (N, D): Σ_i w_i r_i, shape (N,), float32."""
        return (self.weights @ self.objective_rewards(rows)).astype(np.float32)

    __call__ = predict

    def weighted_variance(self, seg0: np.ndarray, seg1: np.ndarray) -> np.ndarray:
        """Σ_i w_i Var_m P_i^m(seg1 ≻ seg0) for pairs (B, T, D); shape (B,)."""
        score = np.zeros(seg0.shape[0])
        for w, e in zip(self.weights, self.ensembles, strict=True):
            if w > 0:
                score += w * disagreement_scores(e.preference_probs(seg0, seg1)) ** 2
        return score


def highlight_mask(
    highlights: Sequence[tuple[int, int, int, bool]], T: int, gamma: float
) -> np.ndarray:
    """Mask of one pair's highlights for one objective, shape (2, T).

    Entry (segment, t) is ``+γ^(t - start) / L`` inside a best stretch and ``-γ^(t - start) / L``
    inside a worst one (L = stop - start), 0 elsewhere; overlapping stretches add.

    Args:
        highlights: (segment, start, stop, best) per highlight.
        T: segment length.
        gamma: discount along a stretch, in (0, 1].
    """
    mask = np.zeros((2, T), dtype=np.float32)
    for seg, start, stop, best in highlights:
        L = stop - start
        mask[seg, start:stop] += (1.0 if best else -1.0) * gamma ** np.arange(L) / L
    return mask


def train_with_highlights(
    ensemble: RewardEnsemble,
    seg0: np.ndarray,
    seg1: np.ndarray,
    mu: np.ndarray,
    mask: np.ndarray,
    *,
    lam: float = 0.1,
    batch_size: int = 128,
    max_epochs: int = 50,
    target_accuracy: float = 0.97,
) -> TrainResult:
    """Fit an ensemble on preferences plus the highlight term (module docstring).

    loss = Σ_m [ BT(R0^m, R1^m; mu) - λ mean_b Σ_{s, t} mask_b[s, t] r^m(seg_s[b, t]) ]

    :meth:`RewardEnsemble.train` with the highlight term as its ``extra_loss``: each member
    sees its own minibatch order, and training stops after the first epoch whose accuracy
    exceeds ``target_accuracy`` or after ``max_epochs``.

    Args:
        ensemble: the ensemble to train (its optimizer and rng are used).
        seg0: first segments, shape (N, T, D).
        seg1: second segments, shape (N, T, D).
        mu: labels, shape (N,), in {0, 0.5, 1}.
        mask: highlight masks, shape (N, 2, T) (:func:`highlight_mask`; zeros: no highlight).
        lam: λ >= 0.
        batch_size: pairs per minibatch.
        max_epochs: most passes over the data.
        target_accuracy: stop after an epoch above this training accuracy.

    Returns:
        A :class:`~agents.reward_models.TrainResult` (loss without the highlight term).
    """
    n = seg0.shape[0]
    if mask.shape != (n, 2, seg0.shape[1]):
        raise ValueError(f"mask must have shape ({n}, 2, {seg0.shape[1]}), got {mask.shape}")
    if lam < 0:
        raise ValueError(f"lam must be >= 0, got {lam}")
    tmask = th.as_tensor(mask, dtype=th.float32, device=ensemble.device)

    def highlight_term(index: th.Tensor, rewards0: th.Tensor, rewards1: th.Tensor) -> th.Tensor:
        pushed = tmask[index, 0] * rewards0 + tmask[index, 1] * rewards1
        return -lam * pushed.sum(-1).mean()

    return ensemble.train(seg0, seg1, mu, batch_size=batch_size, max_epochs=max_epochs,
                          target_accuracy=target_accuracy, extra_loss=highlight_term)


class _ObjectiveData:
    """Labelled pairs of one objective: segments, labels and highlight masks (grown by rows)."""

    def __init__(self) -> None:
        self.seg0: list[np.ndarray] = []
        self.seg1: list[np.ndarray] = []
        self.mu: list[float] = []
        self.mask: list[np.ndarray] = []

    def __len__(self) -> int:
        return len(self.mu)

    def add(self, seg0: np.ndarray, seg1: np.ndarray, mu: float, mask: np.ndarray) -> None:
        self.seg0.append(seg0)
        self.seg1.append(seg1)
        self.mu.append(float(mu))
        self.mask.append(mask)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return (np.stack(self.seg0).astype(np.float32), np.stack(self.seg1).astype(np.float32),
                np.asarray(self.mu, dtype=np.float32), np.stack(self.mask))


class MOSAIC(PEBBLE):
    """PEBBLE with one reward ensemble per objective (see the module docstring).

    Args:
        policy, env, teacher: as for :class:`agents.PEBBLE`; ``env`` must give the objective
            vector in ``info["vector_reward"]`` (:func:`make_mosaic_env`).
        features: the k objective names, in vector-reward order (shown to the teacher as
            ``Comparison.features``).
        weights: "uniform", "language" (Ω_w from the teacher's text), or k fixed weights >= 0.
        use_highlights: train with the highlight term (False: MOSAIC without highlights).
        use_text: read the answers' text (for labels where ``per_objective`` is missing, and
            for ``weights="language"``).
        highlight_lambda, highlight_gamma: λ and γ of the highlight term.
        parser: text parser (default :func:`oracles.text.get_parser`: offline unless an LLM is
            configured).
        **kwargs: every other :class:`agents.PEBBLE` argument (``max_feedback``,
            ``reward_batch``, ``segment_len``, ``unsup_steps``, ``reward_hidden`` ...).

    Raises:
        ObjectiveMismatchError: if ``features`` (or fixed ``weights``) do not match the env's
            reward dimension.
        ValueError: for an unknown ``weights`` mode.
    """

    def __init__(
        self,
        policy: str | type,
        env: GymEnv | str | None,
        teacher: Any = None,
        *,
        features: Sequence[str] = (),
        weights: str | Sequence[float] = "uniform",
        use_highlights: bool = True,
        use_text: bool = True,
        highlight_lambda: float = 0.1,
        highlight_gamma: float = 0.9,
        parser: TextParser | None = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        self.features = tuple(features)
        if _init_setup_model and not self.features:
            raise ObjectiveMismatchError("features must name the env's objectives, got none")
        if isinstance(weights, str):
            if weights not in ("uniform", "language"):
                raise ValueError(
                    f"weights must be 'uniform', 'language' or a sequence, got {weights!r}"
                )
            self.weights_mode: str | None = weights
            self._fixed_weights: list[float] | None = None
        else:
            self.weights_mode = None
            self._fixed_weights = [float(w) for w in weights]
            if len(self._fixed_weights) != len(self.features):
                raise ObjectiveMismatchError(
                    f"weights must have one entry per feature ({len(self.features)}: "
                    f"{list(self.features)}), got {len(self._fixed_weights)}"
                )
        self.use_highlights = bool(use_highlights)
        self.use_text = bool(use_text)
        self.highlight_lambda = float(highlight_lambda)
        self.highlight_gamma = float(highlight_gamma)
        self.parser = parser
        self.objective_data = [_ObjectiveData() for _ in self.features]
        """Labelled pairs per objective."""
        self.parsed_texts: list[ParsedFeedback] = []
        """Every text read so far."""
        self.objective_updates: list[TrainResult | None] = [None] * len(self.features)
        self.omega: list[float] | None = None
        """Current Ω_w (saved with the model; None until the first round)."""
        kwargs.setdefault("replay_buffer_class", VectorRewardReplayBuffer)
        rb_kwargs = dict(kwargs.pop("replay_buffer_kwargs", None) or {})
        rb_kwargs.setdefault("reward_dim", max(1, len(self.features)))
        super().__init__(
            policy, env, teacher, replay_buffer_kwargs=rb_kwargs,
            _init_setup_model=_init_setup_model, **kwargs,
        )

    def _check_objectives(self) -> None:
        try:
            dims = self.env.get_attr("reward_dim") if self.env is not None else []
        except AttributeError:
            dims = []
        for d in dims:
            if int(d) != len(self.features):
                raise ObjectiveMismatchError(
                    f"features name {len(self.features)} objectives {list(self.features)} but "
                    f"the env's reward_dim is {d}"
                )

    def _setup_model(self) -> None:
        self.features = tuple(self.features)  # SB3's load gives back a list
        super()._setup_model()
        self._check_objectives()
        if not isinstance(self.replay_buffer, VectorRewardReplayBuffer):
            raise ValueError(
                f"MOSAIC's replay buffer must be a VectorRewardReplayBuffer, got "
                f"{type(self.replay_buffer).__name__}"
            )
        base = self.reward_model
        assert base is not None
        self.reward_model = MultiObjectiveReward(  # type: ignore[assignment]
            base.input_dim,
            len(self.features),
            self.omega or self._fixed_weights,
            seed=self.seed,
            n_members=self.reward_members,
            hidden_sizes=self.reward_hidden,
            lr=self.reward_lr,
            precision=self.reward_precision,
            device=self.device,
        )
        self._attach_hooks()

    # ------------------------------------------------------------------ one feedback round
    def _answer_labels(self, answer: ComparisonAnswer) -> tuple[float | None, ...]:
        per = answer.per_objective
        parsed = None
        if self.use_text and answer.text:
            if self.parser is None:
                self.parser = get_parser()
            parsed = self.parser.parse(answer.text, self.features)
            self.parsed_texts.append(parsed)
        if per is None and parsed is not None:
            per = labels_from_records(parsed.records, self.features)
        return per if per is not None else (None,) * len(self.features)

    def _pool_size(self, n: int, first: bool) -> int:
        """N candidates in the first (uniform) round, then n x large_batch."""
        return n if first else n * self.large_batch

    def _sample_candidates(self, n: int) -> VectorSegmentPairs | None:
        """Segment pairs with the true vector rewards of their steps (read by slot)."""
        pairs = super()._sample_candidates(n)
        if pairs is None:
            return None
        buf = self.replay_buffer
        assert isinstance(buf, VectorRewardReplayBuffer) and pairs.slots is not None
        vec = buf.true_vectors[pairs.slots, pairs.envs]
        return VectorSegmentPairs(**vars(pairs), vec0=vec[0], vec1=vec[1])

    def _choose_queries(self, pairs: SegmentPairs, n: int, first: bool) -> np.ndarray:
        """Uniform in the first round, then the top ``n`` by weighted ensemble variance."""
        if first:
            return select_queries("uniform", n, rng=self.query_rng, n_pool=len(pairs))
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        return np.argsort(-model.weighted_variance(pairs.seg0, pairs.seg1), kind="stable")[:n]

    def _make_query(self, pairs: SegmentPairs, i: int, margin: float) -> Comparison:
        """The comparison of candidate ``i``, naming the objectives (and vector rewards)."""
        context = self._query_context(pairs, i, margin)
        if self.shares_true_reward:
            assert isinstance(pairs, VectorSegmentPairs)
            context[VECTOR_REWARDS_KEY] = [pairs.vec0[i].tolist(), pairs.vec1[i].tolist()]
        return Comparison(pairs.seg0[i], pairs.seg1[i], features=self.features, context=context)

    def _keep_answers(
        self, pairs: SegmentPairs, answers: list[tuple[int, ComparisonAnswer]]
    ) -> int:
        """Per-objective labels (given or read from the text) and highlight masks."""
        kept = 0
        for i, answer in answers:
            if answer.mu is None and answer.per_objective is None and not answer.text:
                continue
            kept += 1
            for j, label in enumerate(self._answer_labels(answer)):
                if label is None:
                    continue
                hl = [(h.segment, h.start, h.stop, h.best) for h in answer.highlights
                      if h.objective in (j, self.features[j])] if self.use_highlights else []
                mask = highlight_mask(hl, self.segment_len, self.highlight_gamma)
                self.objective_data[j].add(pairs.seg0[i], pairs.seg1[i], label, mask)
        return kept

    def _update_reward(self, first: bool) -> None:
        """Train every objective's ensemble, update Ω_w, relabel the buffer with r_Ω."""
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        self._train_objectives()
        self._update_weights()
        relabel_replay_buffer(self.replay_buffer, model.predict)  # type: ignore[arg-type]
        self._record_mosaic()

    def _round_summary(self) -> str:
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        accs = [u.accuracy if u else float("nan") for u in self.objective_updates]
        return (f"MOSAIC round {self.rounds} at step {self.num_timesteps}: feedback "
                f"{self.feedback}/{self.max_feedback}, weights {np.round(model.weights, 3)}, "
                f"accuracy per objective {np.round(accs, 3)}")

    def _train_objectives(self) -> None:
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        for j, (data, ens) in enumerate(zip(self.objective_data, model.ensembles, strict=True)):
            if not len(data):
                continue
            seg0, seg1, mu, mask = data.arrays()
            settings = {"batch_size": self.reward_batch_size, "max_epochs": self.reward_max_epochs,
                        "target_accuracy": self.reward_target_accuracy}
            if self.use_highlights and mask.any():
                result = train_with_highlights(ens, seg0, seg1, mu, mask,
                                               lam=self.highlight_lambda, **settings)
            else:
                result = ens.train(seg0, seg1, mu, **settings)
            self.objective_updates[j] = result
        done = [u for u in self.objective_updates if u is not None]
        if done:
            self.last_reward_update = TrainResult(
                max(u.epochs for u in done), float(np.mean([u.loss for u in done])),
                float(np.mean([u.accuracy for u in done])))

    def _update_weights(self) -> None:
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        if self.weights_mode == "language" and self.parsed_texts:
            # magnitudes only: each r_i already measures goodness on objective i
            k = len(self.features)
            w = objective_weights(self.parsed_texts, self.features, prior=[1.0 / k] * k,
                                  prior_strength=1.0)
            model.set_weights(np.abs(w))
        self.omega = [float(x) for x in model.weights]

    def _record_mosaic(self) -> None:
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        for name, w, u in zip(self.features, model.weights, self.objective_updates, strict=True):
            self.logger.record(f"mosaic/weight_{name}", float(w))
            if u is not None:
                self.logger.record(f"mosaic/accuracy_{name}", u.accuracy)
        self.logger.record("mosaic/texts", len(self.parsed_texts))

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "parser"]  # an LLM parser holds a key

    # ------------------------------------------------------------------ evaluation helper
    def objective_rewards(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Learned per-objective rewards of (obs (N, ...), actions (N, a)), shape (k, N)."""
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        rows = np.concatenate([obs.reshape(obs.shape[0], -1), actions], axis=1)
        return model.objective_rewards(rows.astype(np.float32))

