"""The MOSAIC learner: PEBBLE whose feedback round trains one reward model per objective."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.type_aliases import GymEnv

from agents.common.buffers import SegmentPairs
from agents.common.query_selection import select_queries
from agents.common.reward_models import TrainResult, relabel_replay_buffer
from agents.common.text import (
    TextParser,
    explain_weights,
    get_parser,
    labels_from_records,
    objective_weights,
    omega_from_feedback,
)
from agents.common.text.records import ParsedFeedback
from agents.mosaic.buffers import VectorRewardReplayBuffer, VectorSegmentPairs
from agents.mosaic.reward import MultiObjectiveReward, ObjectiveData, train_with_highlights
from agents.pebble import PEBBLE
from oracles.context import VECTOR_REWARDS_KEY
from oracles.errors import ObjectiveMismatchError
from oracles.queries import Comparison, ComparisonAnswer

__all__ = ["MOSAIC", "QUERY_SAMPLING"]

QUERY_SAMPLING: tuple[str, ...] = ("weighted_variance", "variance",
                                   "weighted_preference_variance", "literal_weighted_variance",
                                   "uniform")
"""MOSAIC's query sampling after the first (uniform) round: the paper's weighted ensemble
variance taken over each objective's members (default; our reading, as it measures
uncertainty), the same with uniform weights, the older preference-probability form, the
paper's formula read literally (the weighted spread of the n objective estimates around their
mean, :meth:`~agents.mosaic.reward.MultiObjectiveReward.literal_segment_variance`), or uniform."""


class MOSAIC(PEBBLE):
    """PEBBLE with one reward ensemble per objective (see the module docstring).

    Args:
        policy, env, teacher: as for :class:`agents.PEBBLE`; ``env`` must give the objective
            vector in ``info["vector_reward"]`` (:func:`make_mosaic_env`).
        features: the k objective names, in vector-reward order (shown to the teacher as
            ``Comparison.features``).
        weights: "language" (default: Ω_w from all the teacher's text, the paper's
            LLM_weights; by the parser's ``weights`` method where it has one, an LLM, else the
            offline vote :func:`agents.common.text.omega_from_feedback`; uniform until there
            is text), "uniform", or k fixed weights >= 0.
        query_sampling: one of :data:`QUERY_SAMPLING` (default "weighted_variance", the
            paper's Sec. IV-A).
        use_highlights: train with the highlight term (False: MOSAIC without highlights).
        text_highlights: also make highlights from the text with the search functions g_i
            (:func:`agents.mosaic.reward.search_highlights`).
        inherit_mu: objectives an answer gives no label for inherit its overall preference μ
            (the paper, Sec. IV-B); False leaves them unlabelled.
        use_text: read the answers' text (labels where ``per_objective`` is missing,
            highlights, ``weights="language"``).
        highlight_lambda: the paper's λ in [0, 1], the discount backward from a highlight's end.
        highlight_weight: multiplies the highlight term (1: the paper's equation).
        highlight_len: length of a highlight found from text (steps; clipped to the segment).
        parser: text parser (default :func:`agents.common.text.get_parser`: offline unless an LLM is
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
        weights: str | Sequence[float] = "language",
        query_sampling: str = "weighted_variance",
        use_highlights: bool = True,
        text_highlights: bool = True,
        inherit_mu: bool = True,
        use_text: bool = True,
        highlight_lambda: float = 0.9,
        highlight_weight: float = 1.0,
        highlight_len: int = 10,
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
        if query_sampling not in QUERY_SAMPLING:
            raise ValueError(f"query_sampling must be one of {QUERY_SAMPLING}, got "
                             f"{query_sampling!r}")
        if not 0.0 <= highlight_lambda <= 1.0:
            raise ValueError(f"highlight_lambda must be in [0, 1], got {highlight_lambda}")
        if highlight_weight < 0 or highlight_len < 1:
            raise ValueError(f"highlight_weight must be >= 0 and highlight_len >= 1, got "
                             f"{highlight_weight} and {highlight_len}")
        self.query_sampling = query_sampling
        self.use_highlights = bool(use_highlights)
        self.text_highlights = bool(text_highlights)
        self.inherit_mu = bool(inherit_mu)
        self.use_text = bool(use_text)
        self.highlight_lambda = float(highlight_lambda)
        self.highlight_weight = float(highlight_weight)
        self.highlight_len = int(highlight_len)
        self.parser = parser
        self.texts: list[str] = []
        """Every text the teacher wrote (the paper's prompts P)."""
        self.objective_data = [ObjectiveData() for _ in self.features]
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
            **self._ensemble_settings(),
        )
        self._attach_hooks()

    # ------------------------------------------------------------------ one feedback round
    def _answer_labels(
        self, answer: ComparisonAnswer
    ) -> tuple[tuple[float | None, ...], ParsedFeedback | None]:
        """Per-objective labels of an answer and its parsed text.

        Labels are the given ones, else those read from the text; missing ones inherit μ when
        ``inherit_mu`` (μ, else the text's overall preference).
        """
        per = answer.per_objective
        parsed = None
        if self.use_text and answer.text:
            if self.parser is None:
                self.parser = get_parser()
            parsed = self.parser.parse(answer.text, self.features)
            self.parsed_texts.append(parsed)
            self.texts.append(answer.text)
        if per is None and parsed is not None:
            per = labels_from_records(parsed.records, self.features)
        labels = per if per is not None else (None,) * len(self.features)
        mu = answer.mu if answer.mu is not None else (
            parsed.preference if parsed is not None else None)
        if self.inherit_mu and mu is not None:
            labels = tuple(mu if label is None else label for label in labels)
        return labels, parsed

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
        """Uniform in the first round, then the top ``n`` by ``query_sampling``."""
        if first or self.query_sampling == "uniform":
            return select_queries("uniform", n, rng=self.query_rng, n_pool=len(pairs))
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        if self.query_sampling == "weighted_variance":
            score = model.weighted_variance(pairs.seg0, pairs.seg1)
        elif self.query_sampling == "variance":
            k = model.n_objectives
            score = model.weighted_variance(pairs.seg0, pairs.seg1, [1.0 / k] * k)
        elif self.query_sampling == "literal_weighted_variance":
            score = model.weighted_variance(pairs.seg0, pairs.seg1, literal=True)
        else:
            score = model.weighted_preference_variance(pairs.seg0, pairs.seg1)
        return np.argsort(-score, kind="stable")[:n]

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
            labels, parsed = self._answer_labels(answer)
            for j, label in enumerate(labels):
                if label is None:
                    continue
                hl = [(h.segment, h.start, h.stop, h.best) for h in answer.highlights
                      if h.objective in (j, self.features[j])]
                cues = [(r.alternative, r.sentiment > 0, r.when, float(r.intensity))
                        for r in (parsed.records if parsed is not None else ())
                        if r.feature == self.features[j]]
                self.objective_data[j].add(pairs.seg0[i], pairs.seg1[i], label, hl, cues)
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
            seg0, seg1, mu = data.arrays()
            settings = self._reward_fit_settings()
            mask = counts = None
            if self.use_highlights:
                # g_i searches with the model as it was before this round (None at first)
                trained = self.objective_updates[j] is not None
                mask, counts = data.masks(self.highlight_lambda, self.highlight_len,
                                          ens if trained else None,
                                          use_text=self.text_highlights)
            if mask is not None and counts is not None and counts.any():
                result = train_with_highlights(ens, seg0, seg1, mu, mask, counts,
                                               weight=self.highlight_weight, **settings)
            else:
                result = ens.train(seg0, seg1, mu, **settings)
            self.objective_updates[j] = result
            self._record_fit(result, len(data), self.features[j])
        done = [u for u in self.objective_updates if u is not None]
        if done:
            self.last_reward_update = TrainResult(
                max(u.epochs for u in done), float(np.mean([u.loss for u in done])),
                float(np.mean([u.accuracy for u in done])))

    def _update_weights(self) -> None:
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        if self.weights_mode == "language" and self.texts:
            llm_weights = getattr(self.parser, "weights", None)
            if callable(llm_weights):  # the paper's LLM_weights(P, Ω)
                w = np.asarray(llm_weights(self.texts, self.features), dtype=float)
            else:  # the offline vote (magnitudes: each r_i measures goodness on objective i)
                w = omega_from_feedback(self.parsed_texts, self.features)
            model.set_weights(w)
        self.omega = [float(x) for x in model.weights]

    def explain(self) -> str:
        """Step D: the learned Ω_w in plain words (:func:`agents.common.text.explain_weights`).

        The paper asks an LLM for the explanation from all prompts and Ω_w; this is the
        offline template: objectives by importance with their share.
        """
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        # Ω_w are importances; the text's net vote says which way each objective is wanted
        signs = np.sign(objective_weights(self.parsed_texts, self.features)) if (
            self.parsed_texts) else np.ones(len(self.features))
        return explain_weights(model.weights * np.where(signs == 0, 1.0, signs), self.features)

    def _record_mosaic(self) -> None:
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        for name, w, u in zip(self.features, model.weights, self.objective_updates, strict=True):
            self.logger.record(f"mosaic/weight_{name}", float(w))
            if u is not None:
                self.logger.record(f"mosaic/accuracy_{name}", u.accuracy)
        self.logger.record("mosaic/texts", len(self.parsed_texts))

    def _reward_generators(self) -> list[np.random.Generator]:
        """The generators that shuffle reward training: each objective's ensemble's."""
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        return [e.rng for e in model.ensembles]

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "parser"]  # an LLM parser holds a key

    # ------------------------------------------------------------------ evaluation helper
    def objective_rewards(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Learned per-objective rewards of (obs (N, ...), actions (N, a)), shape (k, N)."""
        model = self.reward_model
        assert isinstance(model, MultiObjectiveReward)
        rows = np.concatenate([obs.reshape(obs.shape[0], -1), actions], axis=1)
        return model.objective_rewards(rows.astype(np.float32))

