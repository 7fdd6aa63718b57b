"""What every preference learner shares: its feedback settings, rounds, logger keys and saves.

:class:`PreferenceLearner` is a mixin that comes before the SB3 algorithm in a learner's bases,
as SB3's ``OffPolicyAlgorithm`` holds what every off-policy learner does::

    class PEBBLE(PreferenceLearner, FastSAC): ...   # agents/pebble.py
    class PrefPPO(PreferenceLearner, PPO): ...      # agents/prefppo.py
    class MOSAIC(PEBBLE): ...                       # agents/mosaic/learner.py

It holds one validate-and-set of the shared constructor arguments (their names, types and checks
are in :mod:`agents.common.learner_arguments`), the feedback progress (counters and labelled
data), the feedback rounds (candidate segments, query selection, asking the teacher, keeping the
answers, retraining the reward ensemble and relabelling the buffer), a round that a crash cut
short (:meth:`~PreferenceLearner.resume_round`), the ``pebble/*`` logger keys and the reward
state's save and load. A round is written as small steps (``_sample_candidates``,
``_choose_queries``, ``_make_query``, ``_keep_answers``, ``_update_reward``) that a learner with
another reward (MOSAIC) overrides one by one.

The contract: what a subclass provides
======================================
``_check_spaces(policy, env)`` (a staticmethod)
    Raise ValueError for spaces the algorithm cannot learn on. Called when a model is built (not
    when it is loaded), before anything else is.
``_setup_segment_buffer()``
    Make or check :attr:`replay_buffer`, the
    :class:`~agents.common.buffers.TrueRewardReplayBuffer` that segments are cut from (PEBBLE:
    SAC's replay buffer, with its reward hooks; PrefPPO: a buffer of its own, filled by its
    learned-reward VecEnv). Called by ``_setup_model`` once the reward ensemble exists.
``_attach_hooks()``
    Called after every round (the buffer's rewards are the learned ones from then on); the
    default checks the buffer's type.
``_reset_critic()``
    Re-initialize the value estimate; called after the first round when ``reset_critic``.
Calls to ``_round_if_due(first_step)``
    Where a round may start (PEBBLE: after every env step; PrefPPO: before every rollout).
    ``interact_count`` counts the env steps (all envs together) since the last round.
``_last_intrinsic``
    Set to the mean intrinsic (state-entropy) reward during pre-training (logged).
``query_episodes``
    An attribute: the finished episodes candidates are cut from (None: the whole buffer).

SB3 provides the rest: ``num_timesteps``, ``n_envs``, ``seed``, ``device``, ``verbose``,
``logger``, the spaces, ``_setup_model``, ``save``, ``load`` and ``dump_logs``.

Logger keys: ``pebble/feedback`` (queries asked), ``pebble/labeled_feedback`` (answers that were
not skipped), ``pebble/rounds``, ``pebble/reward_accuracy``, ``pebble/reward_loss``,
``pebble/reward_epochs``, ``pebble/intrinsic_reward`` (during pre-training) and
``pebble/true_return`` (mean true return of recent episodes; shown to the user, never to the
agent).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.type_aliases import GymEnv

from agents.common.buffers import (
    PreferenceDataset,
    SegmentPairs,
    TrueRewardReplayBuffer,
    sample_segment_pairs,
)
from agents.common.entropy import StateEntropy
from agents.common.feedback_kinds import (
    FeedbackData,
    answer_probs,
    ask_segments,
    labels_from_answered,
    sample_segment_sets,
    segments_per_query,
)
from agents.common.learner_arguments import (
    COUNTS,
    check_feedback_arguments,
    check_teacher,
    reward_input_columns,
)
from agents.common.query_selection import select_queries
from agents.common.reward_models import (
    RewardEnsemble,
    SegmentFeedback,
    TrainResult,
    relabel_replay_buffer,
)
from agents.common.ties import warn_on_ties
from oracles.context import MARGIN_KEY, TRUE_REWARDS_KEY, uses_true_reward
from oracles.protocols import ask
from oracles.queries import Comparison, ComparisonAnswer

__all__ = ["PreferenceLearner"]

SelfLearner = TypeVar("SelfLearner", bound="PreferenceLearner")


class PreferenceLearner:
    """The feedback rounds, progress, logs and reward saves of a preference learner.

    A mixin before an SB3 algorithm in the bases; the module docstring states what a subclass
    provides. It defines no ``__init__``: a subclass's ``__init__`` calls
    :meth:`_set_feedback_arguments` with its ``locals()``, then the algorithm's ``__init__``,
    then sets ``query_rng`` (``np.random.default_rng(self.seed)``) and calls ``_setup_model``.
    """

    # SB3's attributes and the subclass's, for readers (set by the algorithm and __init__)
    replay_buffer: TrueRewardReplayBuffer | None
    query_rng: np.random.Generator
    query_episodes: int | None

    # ------------------------------------------------------------------ arguments and setup
    def _set_feedback_arguments(self, policy: str | type, env: GymEnv | str | None,
                                init_setup_model: bool, arguments: Mapping[str, Any]) -> None:
        """Check and set the shared constructor arguments; start the feedback progress.

        Args:
            policy: the policy argument (for :meth:`_check_spaces`).
            env: the env argument (its spaces are checked).
            init_setup_model: True when the model is built (its spaces are checked and a
                teacher is required), False when SB3's ``load`` makes it.
            arguments: the subclass constructor's ``locals()``; every name of
                :data:`~agents.common.learner_arguments.FEEDBACK_ARGUMENTS` is read from it.

        Raises:
            ValueError, TypeError: as
                :func:`~agents.common.learner_arguments.check_feedback_arguments`.
        """
        a, schedule = check_feedback_arguments(
            arguments, type(self).__name__,
            (lambda: self._check_spaces(policy, env)) if init_setup_model else None)
        self.teacher = a.teacher
        """The teacher every query goes to (as given; not saved with the model)."""
        for name in COUNTS:
            setattr(self, name, int(getattr(a, name)))
        self.query_selection = a.query_selection
        self.unsup_steps = int(a.unsup_steps)
        self.reward_inputs = a.reward_inputs
        self.reward_hidden = tuple(int(h) for h in a.reward_hidden)
        self.reward_lr = float(a.reward_lr)
        self.reward_target_accuracy = float(a.reward_target_accuracy)
        self.reward_update = a.reward_update
        self.reward_precision = a.reward_precision
        self.reward_member_pass = a.reward_member_pass
        self.share_true_reward = a.share_true_reward
        """The argument: True, False, or None (decide from the teacher)."""
        self.shares_true_reward = bool(a.share_true_reward)
        """Whether queries carry the true rewards, for the current teacher."""
        self.reset_critic = bool(a.reset_critic)
        self.feedback_kind = a.feedback_kind if isinstance(a.feedback_kind, str) else list(
            a.feedback_kind)
        """The argument: one kind or a schedule of kinds."""
        self.feedback_schedule = schedule
        """The kinds round r asks, entry r mod its length."""
        self.feedback_k = int(a.feedback_k)
        self.rating_classes = int(a.rating_classes)
        self.rating_sharpness = float(a.rating_sharpness)
        self._init_progress(schedule)

    def _init_progress(self, schedule: Sequence[str]) -> None:
        """The feedback progress, saved with the model."""
        self.kind_data = FeedbackData()
        """Every labelled rating, choice and ranking so far (comparisons: :attr:`dataset`)."""
        self.kind_feedback: dict[str, int] = dict.fromkeys(schedule, 0)
        """Queries asked so far per kind."""
        self.feedback = 0
        """Queries asked so far (skipped ones included, as B-Pref counts)."""
        self.labeled_feedback = 0
        """Answers that were not skipped."""
        self.rounds = 0
        """Feedback rounds so far."""
        self.reward_ready = False
        """Whether pre-training is over and the buffer holds learned rewards."""
        self.interact_count = 0
        """Steps since the last feedback round."""
        self.last_reward_update: TrainResult | None = None
        """Outcome of the latest reward update."""
        self.reward_fits: list[dict[str, Any]] = []
        """One record per ensemble fit, in order (:meth:`_record_fit`): ``round``,
        ``timestep``, ``objective`` ("" for the one reward), ``answers`` (labels it was fitted
        on), ``stopped`` ("target", "validation", "max_epochs" or "max_minibatches": only the
        first two converged), ``epochs``, ``minibatches`` and training ``accuracy``. Saved with
        the model, so a resumed run keeps the fits before its checkpoint."""
        self.dataset = PreferenceDataset()
        """Every labelled pair so far."""
        self.state_entropy = StateEntropy(k=self.knn_k)
        """Intrinsic reward of pre-training."""
        self._last_intrinsic = float("nan")
        self.reward_model: RewardEnsemble | None = None
        """The reward ensemble (built in ``_setup_model``)."""

    @staticmethod
    def _check_spaces(policy: str | type, env: GymEnv | str | None) -> None:
        """Raise ValueError for spaces the algorithm cannot learn on (the subclass's)."""
        raise NotImplementedError

    def _setup_model(self) -> None:
        """The algorithm's setup, then the reward ensemble over flat (s, a) rows (D columns)."""
        super()._setup_model()  # type: ignore[misc]
        self.feedback_schedule = tuple(self.feedback_schedule)  # SB3's load gives a list
        obs_dim = spaces.flatdim(self.observation_space)
        act_dim = spaces.flatdim(self.action_space)
        self.reward_model = RewardEnsemble(
            obs_dim + act_dim, **self._ensemble_settings(), seed=self.seed,
            input_columns=reward_input_columns(self, obs_dim))
        self._setup_segment_buffer()
        self._decide_true_reward_sharing()

    def _ensemble_settings(self) -> dict[str, Any]:
        """Keywords of every reward ensemble: size, hidden widths, Adam rate, arithmetic, device.

        And how a training step runs the members (``member_pass``; models saved before the
        setting existed ran them one after another).
        """
        return {"n_members": self.reward_members, "hidden_sizes": self.reward_hidden,
                "lr": self.reward_lr, "precision": self.reward_precision, "device": self.device,
                "member_pass": getattr(self, "reward_member_pass", "sequential")}

    def _setup_segment_buffer(self) -> None:
        """Make or check :attr:`replay_buffer`, where segments are cut from (the subclass's)."""
        raise NotImplementedError

    def _attach_hooks(self) -> None:
        """Check the segment buffer; a subclass connects it to the current reward too."""
        if not isinstance(self.replay_buffer, TrueRewardReplayBuffer):
            raise ValueError(f"{type(self).__name__}'s replay buffer must be a "
                             f"TrueRewardReplayBuffer, got {type(self.replay_buffer).__name__}")

    def _reset_critic(self) -> None:
        """Re-initialize the value estimate after the first round (the subclass's)."""
        raise NotImplementedError

    def _decide_true_reward_sharing(self) -> None:
        """Decide anew for the current teacher whether its queries carry the true rewards."""
        if self.share_true_reward is None:
            self.shares_true_reward = self.teacher is not None and uses_true_reward(self.teacher)
        else:
            self.shares_true_reward = bool(self.share_true_reward)

    def _require_teacher(self) -> None:
        """Raise TypeError if feedback is still due and there is no teacher to ask."""
        if self.teacher is None and self.feedback < self.max_feedback:
            name = type(self).__name__
            raise TypeError(f"{name} has no teacher; pass one to the constructor or to "
                            f"{name}.load(path, env, teacher=...)")

    # ---------------------------------------------------------------------- feedback rounds
    def _round_if_due(self, first_step: int) -> None:
        """Hold a feedback round if one is due.

        The first at env step ``first_step`` (once the buffer holds a segment), then one each
        time ``interact_count`` reaches ``num_interact``, until ``max_feedback`` queries.
        """
        if not self.reward_ready:
            if self.num_timesteps >= first_step and self._feedback_round(first=True) \
                    and self.reset_critic:
                self._reset_critic()
        elif self.interact_count >= self.num_interact and self.feedback < self.max_feedback:
            if self._feedback_round(first=False):
                self.interact_count = 0

    def _margin(self, buf: TrueRewardReplayBuffer) -> float:
        """B-Pref's margin: the mean true return of ``segment_len`` steps of an episode."""
        if not buf.episode_returns:
            return 0.0
        return float(
            np.mean(buf.episode_returns) * self.segment_len / np.mean(buf.episode_lengths)
        )

    def _feedback_round(self, first: bool) -> bool:
        """Ask one round of queries, update the reward, relabel; False if no segments yet.

        The steps are methods a subclass (MOSAIC) overrides one by one: draw candidates, choose
        the queries, build each query, keep the answers, update the reward model.
        """
        assert self.teacher is not None
        n = min(self.reward_batch, self.max_feedback - self.feedback)
        kind = self.round_kind()
        if kind != "comparison":
            if not self._kind_round(kind, n, first):
                return False
        else:
            pairs = self._sample_candidates(self._pool_size(n, first))
            if pairs is None:
                return False
            idx = self._choose_queries(pairs, n, first)
            if self.shares_true_reward:  # a simulated teacher judges by these returns
                warn_on_ties(self, np.stack([pairs.true0[idx].sum(axis=1),
                                             pairs.true1[idx].sum(axis=1)], axis=1), self.rounds)
            margin = self._margin(self.replay_buffer)  # type: ignore[arg-type]
            answers = []
            for i in map(int, idx):
                answers.append((i, ask(self.teacher, self._make_query(pairs, i, margin))))
                self.feedback += 1
            self.kind_feedback["comparison"] = self.kind_feedback.get("comparison", 0) + n
            self.labeled_feedback += self._keep_answers(pairs, answers)
        self._finish_round(first)
        if self.verbose >= 1:
            print(self._round_summary())
        return True

    def _finish_round(self, first: bool) -> None:
        """End a feedback round: count it, retrain the reward, relabel, log."""
        self.rounds += 1
        self._update_reward(first)
        self.reward_ready = True
        self._attach_hooks()
        self._record_pebble()

    def round_kind(self, round_index: int | None = None) -> str:
        """The feedback kind round ``round_index`` asks (default: the next round)."""
        r = self.rounds if round_index is None else int(round_index)
        return self.feedback_schedule[r % len(self.feedback_schedule)]

    def _provenance(self) -> dict[str, Any]:
        """Where a query comes from: the learner, the env step and the round."""
        return {"source": type(self).__name__.lower(), "timestep": int(self.num_timesteps),
                "round": self.rounds}

    def _kind_round(self, kind: str, n: int, first: bool) -> bool:
        """Ask ``n`` rating, choice or ranking queries (:mod:`agents.common.feedback_kinds`)."""
        model = self.reward_model
        if not isinstance(model, RewardEnsemble):
            raise TypeError(f"feedback_kind {kind!r} needs a RewardEnsemble reward model, got "
                            f"{type(model).__name__}")
        size = segments_per_query(kind, self.feedback_k)
        pool = self._pool_size(n, first)
        cands = sample_segment_sets(self.replay_buffer, pool, size,  # type: ignore[arg-type]
                                    self.segment_len, self.query_rng, self.query_episodes)
        if cands is None:
            return False
        kind_data = self.kind_data
        idx = select_queries(
            "uniform" if first else self.query_selection, n, rng=self.query_rng, n_pool=pool,
            probs=lambda: answer_probs(model, kind, cands.segments, kind_data,
                                       self.rating_classes, self.rating_sharpness),
            features=cands.features,
            labelled=(lambda: kind_data.segments[kind].reshape(kind_data.count(kind), -1))
            if kind_data.count(kind) else None)
        if self.shares_true_reward and size >= 2:  # choices and rankings; a rating ties nothing
            warn_on_ties(self, cands.true[idx].sum(axis=-1), self.rounds)
        margin = self._margin(self.replay_buffer)  # type: ignore[arg-type]
        for i in map(int, idx):
            context = {**self._provenance(), "index": i, "kind": kind}
            label, n_ranked = ask_segments(
                self.teacher, kind, cands.segments[i], context, margin=margin,
                true=cands.true[i] if self.shares_true_reward else None,
                n_classes=self.rating_classes)
            self.feedback += 1
            self.kind_feedback[kind] = self.kind_feedback.get(kind, 0) + 1
            kind_data.add(kind, cands.segments[i], label, n_ranked)
            self.labeled_feedback += 1
        return True

    def resume_round(self, answered: Sequence[tuple[Any, Any]]) -> int:
        """Finish a feedback round that a crash cut short, from the answers already given.

        After :meth:`load` from the last checkpoint, the answers a teacher gave to the queries
        of the interrupted round (read back from the label store by the caller) are kept as if
        that round had ended: they count as feedback, the reward model is retrained on every
        label and the buffer is relabelled. Nobody is asked a query twice; the next round asks
        new ones. The learner itself reads no store.

        Args:
            answered: (query, answer) pairs of the interrupted round, in the order asked:
                comparisons, or the ratings, choices and rankings of another
                ``feedback_kind`` (a partial ranking is kept as a top-m ranking).

        Returns:
            How many queries were kept as labels (skipped answers count as feedback only).

        Raises:
            ValueError: if more answers are given than the feedback budget has left, or a
                query's segments do not match this model's (T, D) segment shape.
        """
        if not answered:
            return 0
        compared = [(q, a) for q, a in answered if isinstance(q, Comparison)]
        others = labels_from_answered([(q, a) for q, a in answered
                                       if not isinstance(q, Comparison)])
        if self.feedback + len(compared) + len(others) > self.max_feedback:
            raise ValueError(
                f"{len(compared) + len(others)} answers exceed the feedback budget left "
                f"({self.max_feedback - self.feedback} of max_feedback={self.max_feedback})"
            )
        if getattr(self, "_logger", None) is None:  # SB3 makes it in learn(); until then, mute
            self.set_logger(Logger(folder=None, output_formats=[]))
        first = not self.reward_ready
        kept = 0
        for kind, segments, label, n_ranked in others:  # ratings, choices, rankings
            self.kind_data.add(kind, segments, label, n_ranked)
            self.kind_feedback[kind] = self.kind_feedback.get(kind, 0) + 1
            self.feedback += 1
            kept += 1
        if compared:
            pairs = self._pairs_from_queries([q for q, _ in compared])
            self.feedback += len(compared)
            self.kind_feedback["comparison"] = self.kind_feedback.get("comparison", 0) + len(
                compared)
            kept += self._keep_answers(pairs, [(i, a) for i, (_, a) in enumerate(compared)])
        self.labeled_feedback += kept
        self._finish_round(first)
        self.interact_count = 0
        if first and self.reset_critic:
            self._reset_critic()
        return kept

    def _pairs_from_queries(self, queries: Sequence[Comparison]) -> SegmentPairs:
        """Segment pairs of stored comparisons (true rewards from their context, else 0)."""
        seg0 = np.stack([np.asarray(q.seg0, dtype=np.float32) for q in queries])
        seg1 = np.stack([np.asarray(q.seg1, dtype=np.float32) for q in queries])
        shape = (self.segment_len,
                 spaces.flatdim(self.observation_space) + spaces.flatdim(self.action_space))
        if seg0.shape[1:] != shape or seg1.shape[1:] != shape:
            raise ValueError(
                f"stored queries must hold segments of shape (T, D) = {shape}, got "
                f"{seg0.shape[1:]} and {seg1.shape[1:]}"
            )
        true = np.zeros(seg0.shape[:2], dtype=np.float32)
        rewards = [q.context.get(TRUE_REWARDS_KEY) for q in queries]
        true0 = np.array([r[0] if r else t for r, t in zip(rewards, true, strict=True)])
        true1 = np.array([r[1] if r else t for r, t in zip(rewards, true, strict=True)])
        return SegmentPairs(seg0, seg1, true0, true1)

    def _pool_size(self, n: int, first: bool) -> int:
        """Candidates drawn for ``n`` queries: n for uniform choice, else n x large_batch."""
        return n if first or self.query_selection == "uniform" else n * self.large_batch

    def _sample_candidates(self, n: int) -> SegmentPairs | None:
        """``n`` candidate segment pairs from the buffer (None while it has no segment)."""
        buf = self.replay_buffer
        assert isinstance(buf, TrueRewardReplayBuffer)
        return sample_segment_pairs(buf, n, self.segment_len, self.query_rng, self.query_episodes)

    def _choose_queries(self, pairs: SegmentPairs, n: int, first: bool) -> np.ndarray:
        """Indices of the ``n`` candidates to ask about (uniform in the first round)."""
        model = self.reward_model
        assert model is not None
        return select_queries(
            "uniform" if first else self.query_selection,
            n,
            rng=self.query_rng,
            probs=lambda: model.preference_probs(pairs.seg0, pairs.seg1),
            features=pairs.features,
            labelled=self.dataset.features() if len(self.dataset) else None,
            n_pool=len(pairs),
        )

    def _query_context(self, pairs: SegmentPairs, i: int, margin: float) -> dict[str, Any]:
        """Context of candidate ``i``'s query: provenance, and true rewards for a simulation."""
        context = self._provenance()
        if self.shares_true_reward:
            context[TRUE_REWARDS_KEY] = [pairs.true0[i].tolist(), pairs.true1[i].tolist()]
            context[MARGIN_KEY] = margin
        return context

    def _make_query(self, pairs: SegmentPairs, i: int, margin: float) -> Comparison:
        """The comparison of candidate ``i``."""
        context = self._query_context(pairs, i, margin)
        return Comparison(pairs.seg0[i], pairs.seg1[i], context=context)

    def _keep_answers(
        self, pairs: SegmentPairs, answers: list[tuple[int, ComparisonAnswer]]
    ) -> int:
        """Add the round's answers to the training data; returns how many were not skipped."""
        keep = [i for i, answer in answers if answer.mu is not None]
        if keep:
            labels = np.asarray([answer.mu for _, answer in answers if answer.mu is not None])
            self.dataset.add(pairs.seg0[keep], pairs.seg1[keep], labels)
        return len(keep)

    def _reward_fit_settings(self) -> dict[str, Any]:
        """The keywords of every reward fit: minibatch size, epochs, target and bound."""
        return {"batch_size": self.reward_batch_size, "max_epochs": self.reward_max_epochs,
                "target_accuracy": self.reward_target_accuracy,
                "max_minibatches": self.reward_minibatches
                if self.reward_update == "bounded" else None}

    def _update_reward(self, first: bool) -> None:
        """Retrain the ensemble on every label so far and relabel the buffer."""
        model = self.reward_model
        assert model is not None
        if len(self.kind_data):  # other kinds too: every likelihood together
            feedback = self.kind_data.feedback(self.rating_classes, self.rating_sharpness)
            if len(self.dataset):
                assert self.dataset.seg0 is not None and self.dataset.seg1 is not None
                feedback.append(SegmentFeedback(
                    "comparison", np.stack([self.dataset.seg0, self.dataset.seg1], axis=1),
                    self.dataset.mu))
            self.last_reward_update = model.train_feedback(feedback,
                                                           **self._reward_fit_settings())
            self._record_fit(self.last_reward_update, sum(len(f.labels) for f in feedback))
            relabel_replay_buffer(self.replay_buffer, model.predict)  # type: ignore[arg-type]
        elif len(self.dataset):
            assert self.dataset.seg0 is not None and self.dataset.seg1 is not None
            self.last_reward_update = model.train(self.dataset.seg0, self.dataset.seg1,
                                                  self.dataset.mu, **self._reward_fit_settings())
            self._record_fit(self.last_reward_update, len(self.dataset))
            relabel_replay_buffer(self.replay_buffer, model.predict)  # type: ignore[arg-type]
        elif first:
            warnings.warn(
                f"{type(self).__name__}'s first feedback round got no labels (every query was "
                "skipped); the agent goes on with an untrained reward model",
                stacklevel=3,
            )

    def _record_fit(self, result: TrainResult, answers: int, objective: str = "") -> None:
        """Append one fit's outcome to :attr:`reward_fits`."""
        self.reward_fits.append({
            "round": self.rounds, "timestep": self.num_timesteps, "objective": objective,
            "answers": int(answers), "stopped": result.stopped, "epochs": result.epochs,
            "minibatches": result.minibatches, "accuracy": float(result.accuracy)})

    def _round_summary(self) -> str:
        acc = self.last_reward_update.accuracy if self.last_reward_update else float("nan")
        return (
            f"{type(self).__name__} round {self.rounds} at step {self.num_timesteps}: feedback "
            f"{self.feedback}/{self.max_feedback}, labelled {self.labeled_feedback}, reward "
            f"accuracy {acc:.3f}"
        )

    # ------------------------------------------------------------------------------ logging
    def _record_pebble(self) -> None:
        """Record the ``pebble/`` keys (the module docstring lists them)."""
        log = self.logger
        log.record("pebble/feedback", self.feedback)
        log.record("pebble/labeled_feedback", self.labeled_feedback)
        log.record("pebble/rounds", self.rounds)
        if self.last_reward_update is not None:
            log.record("pebble/reward_accuracy", self.last_reward_update.accuracy)
            log.record("pebble/reward_loss", self.last_reward_update.loss)
            log.record("pebble/reward_epochs", self.last_reward_update.epochs)
        if not self.reward_ready and np.isfinite(self._last_intrinsic):
            log.record("pebble/intrinsic_reward", self._last_intrinsic)
        buf = self.replay_buffer
        if isinstance(buf, TrueRewardReplayBuffer) and buf.episode_returns:
            log.record("pebble/true_return", float(np.mean(buf.episode_returns)))

    def dump_logs(self, *args: Any, **kwargs: Any) -> None:
        """Record the ``pebble/`` keys, then write the logs as the SB3 algorithm does."""
        self._record_pebble()
        super().dump_logs(*args, **kwargs)  # type: ignore[misc]

    # -------------------------------------------------------------------------- persistence
    def _reward_generators(self) -> list[np.random.Generator]:
        """The generators that shuffle reward training (the ensemble's)."""
        return [] if self.reward_model is None else [self.reward_model.rng]

    def save(self, path: str | Path, exclude: Any = None, include: Any = None) -> None:
        """Save as SB3 does, with the state of the reward training's generators.

        A loaded model then shuffles its minibatches as the saved one would have.
        """
        self._reward_rng_states = [g.bit_generator.state for g in self._reward_generators()]
        super().save(path, exclude=exclude, include=include)  # type: ignore[misc]

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "teacher", "reward_model"]  # type: ignore[misc]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()  # type: ignore[misc]
        return [*state_dicts, "reward_model.members", "reward_model.optimizer"], variables

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfLearner],
        path: str | Path,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        *,
        teacher: Any = None,
        **kwargs: Any,
    ) -> SelfLearner:
        """Load a saved learner: policy, value estimate, reward ensemble, counters and labels.

        The teacher is passed again (behind a :class:`~oracles.RecordingTeacher` on the run's
        label store, to append to it). The replay (segment) buffer is saved and loaded
        separately (:meth:`save_replay_buffer` / :meth:`load_replay_buffer`), as in SB3.
        Continue with ``learn(n, reset_num_timesteps=False)``.

        Raises:
            TypeError: if ``teacher`` cannot answer the kinds of the saved ``feedback_kind``.
        """
        model = super().load(  # type: ignore[misc]
            path, env=env, device=device, custom_objects=custom_objects,
            print_system_info=print_system_info, force_reset=force_reset, teacher=teacher,
            **kwargs)
        check_teacher(teacher, model.feedback_schedule)
        model._decide_true_reward_sharing()
        saved = getattr(model, "_reward_rng_states", None)  # None: saved before they were
        for generator, state in zip(model._reward_generators(), saved or [], strict=False):
            generator.bit_generator.state = state
        return model
