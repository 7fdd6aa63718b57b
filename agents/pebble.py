"""PEBBLE (Lee, Smith & Abbeel 2021) on stable-baselines3: SAC learning its reward from a teacher.

The agent never sees the environment's reward. Its replay buffer
(:class:`~agents.common.buffers.TrueRewardReplayBuffer`) stores predicted rewards and keeps the true
ones apart, to be shown only to a simulated teacher. Training runs in three phases:

1. ``learning_starts`` random seed steps (SAC's warm-up; default 1000);
2. ``unsup_steps`` of unsupervised pre-training (default 9000): SAC maximizes the k-NN state
   entropy (:class:`~agents.common.entropy.StateEntropy`) of sampled observations (B-Pref's;
   ``intrinsic_input="next_observation"`` selects our earlier rule);
3. preference learning: every ``num_interact`` steps (and once at the end of pre-training)
   ``reward_batch`` segment pairs are chosen from a candidate pool cut from the
   ``query_episodes`` (100) most recent finished episodes, as B-Pref's reward model keeps
   them (None: the whole buffer), and asked of the teacher
   (any :class:`~oracles.ComparisonTeacher`; PEBBLE never touches a label store: pass the
   teacher behind a :class:`~oracles.RecordingTeacher` so that every answer is in the store
   before the learner sees it), the reward ensemble is trained on all labels, and the whole
   buffer is relabelled. At the end of pre-training the critic is reset, as in the paper, and
   ``reset_update`` (100) SAC gradient steps follow at once, as in B-Pref.

B-Pref's SAC settings (initial temperature, its learning rate, the target update every 2 steps,
the log-std bounds, batch sizes and learning rates per suite) are in
:mod:`agents.common.bpref_sac`; the differences left are listed in ``docs/learners.md``.

Feedback stops after ``max_feedback`` queries. Logger keys: ``pebble/feedback`` (queries asked),
``pebble/labeled_feedback`` (answers that were not skipped), ``pebble/rounds``,
``pebble/reward_accuracy``, ``pebble/reward_loss``, ``pebble/reward_epochs``,
``pebble/intrinsic_reward`` (during pre-training) and ``pebble/true_return`` (mean true return of
recent episodes; shown to the user, never to the agent).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, ReplayBufferSamples

from agents.common.buffers import (
    PreferenceDataset,
    SegmentPairs,
    TrueRewardReplayBuffer,
    sample_segment_pairs,
)
from agents.common.entropy import StateEntropy
from agents.common.fast_sac import SAC_CORES, SAC_PRECISIONS, FastSAC, SACCore, SACPrecision
from agents.common.feedback_kinds import (
    FeedbackData,
    answer_probs,
    ask_segments,
    labels_from_answered,
    sample_segment_sets,
    segments_per_query,
)
from agents.common.query_selection import QUERY_SELECTORS, select_queries
from agents.common.reward_models import (
    FEEDBACK_KINDS,
    PRECISIONS,
    RATING_SHARPNESS,
    Precision,
    RewardEnsemble,
    SegmentFeedback,
    TrainResult,
    relabel_replay_buffer,
)
from agents.common.ties import warn_on_ties
from oracles.context import MARGIN_KEY, TRUE_REWARDS_KEY, uses_true_reward
from oracles.protocols import METHODS, ComparisonTeacher, ask
from oracles.queries import Comparison, ComparisonAnswer

__all__ = ["PEBBLE", "FEEDBACK_KINDS", "INTRINSIC_INPUTS", "IntrinsicInput", "REWARD_UPDATES",
           "RewardUpdate"]

RewardUpdate = Literal["full", "bounded"]
"""The type of PEBBLE's ``reward_update`` argument."""

REWARD_UPDATES: tuple[str, ...] = get_args(RewardUpdate)
"""Accepted ``reward_update`` values."""

IntrinsicInput = Literal["observation", "next_observation"]
"""The type of PEBBLE's ``intrinsic_input`` argument."""

INTRINSIC_INPUTS: tuple[str, ...] = get_args(IntrinsicInput)
"""Accepted ``intrinsic_input`` values: B-Pref's (the observation) first."""

RewardInputs = Literal["observation_action", "observation"]
"""The type of the ``reward_inputs`` argument of PEBBLE and PrefPPO."""

REWARD_INPUTS: tuple[str, ...] = get_args(RewardInputs)
"""Accepted ``reward_inputs`` values: B-Pref's r(s, a) first."""

SelfPEBBLE = TypeVar("SelfPEBBLE", bound="PEBBLE")


def _check_reward_inputs(reward_inputs: str) -> None:
    if reward_inputs not in REWARD_INPUTS:
        raise ValueError(f"reward_inputs must be one of {REWARD_INPUTS}, got {reward_inputs!r}")


def reward_input_columns(model: Any, obs_dim: int) -> int | None:
    """The ensemble's ``input_columns`` for ``model.reward_inputs``.

    Models saved before the setting existed read (s, a).
    """
    return obs_dim if getattr(model, "reward_inputs", "observation_action") == "observation" \
        else None


def _spaces_of(env: GymEnv | str | None) -> tuple[spaces.Space | None, spaces.Space | None]:
    if env is None:
        return None, None
    if isinstance(env, str):
        made = gym.make(env)
        try:
            return made.observation_space, made.action_space
        finally:
            made.close()
    return getattr(env, "observation_space", None), getattr(env, "action_space", None)


def _check_teacher(teacher: object, kinds: Sequence[str] = ("comparison",)) -> None:
    """Raise TypeError unless ``teacher`` is None or answers every feedback kind in ``kinds``."""
    if teacher is None:
        return
    for kind in dict.fromkeys(kinds):
        method, protocol = METHODS[kind]  # each kind is asked with its namesake method
        if not isinstance(teacher, protocol):
            raise TypeError(
                f"teacher must implement oracles.{protocol.__name__} (a {method}(query) method) "
                f"for feedback_kind {kind!r}, got {type(teacher).__name__}"
            )


def _feedback_schedule(feedback_kind: str | Sequence[str]) -> tuple[str, ...]:
    """The kinds round r asks, cyclically: ``feedback_kind`` as a tuple, checked."""
    kinds = (feedback_kind,) if isinstance(feedback_kind, str) else tuple(feedback_kind)
    if not kinds or any(k not in FEEDBACK_KINDS for k in kinds):
        raise ValueError(
            f"feedback_kind must be one of {FEEDBACK_KINDS} or a non-empty sequence of them "
            f"(a schedule, round r asking entry r mod its length), got {feedback_kind!r}"
        )
    return kinds


class PEBBLE(FastSAC):
    """Preference-based SAC with unsupervised pre-training and relabelling.

    Args:
        policy: SAC policy ("MlpPolicy", or a class).
        env: a Box-action environment, VecEnv or registered id.
        teacher: answers :class:`~oracles.Comparison` queries (``compare``); a simulated one
            (:func:`oracles.context.uses_true_reward`, e.g. :class:`~oracles.ScriptedTeacher`)
            gets the true per-step rewards and B-Pref's margin in the query context, a human
            gets neither. To keep every answer durably, pass the teacher behind a
            :class:`~oracles.RecordingTeacher`: PEBBLE asks whatever teacher it gets and never
            touches a label store itself. None only for loading or prediction.
        max_feedback: most queries in total (>= reward_batch).
        reward_batch: queries per feedback round.
        num_interact: env steps between feedback rounds after pre-training.
        segment_len: steps per queried segment (default 50).
        query_selection: one of :data:`agents.common.query_selection.QUERY_SELECTORS`; the
            first round
            is always uniform.
        large_batch: candidate pool = reward_batch x large_batch pairs (default 10).
        query_episodes: candidates are cut from the this many most recent finished episodes
            (default 100, B-Pref's reward-model ``max_size``, a FIFO of episodes apart from the
            replay buffer); None cuts them from the whole replay buffer (our earlier rule, a
            departure).
        unsup_steps: steps of state-entropy pre-training after ``learning_starts`` (default 9000).
        knn_k: neighbour rank of the state entropy (default 5).
        intrinsic_input: what the state entropy of pre-training is computed on:
            "observation" (default, B-Pref's ``compute_state_entropy(obs, ...)``) or
            "next_observation" (our earlier rule, a departure: the state the action reached).
        reward_inputs: what the learned reward reads: "observation_action" (default, B-Pref's
            r(s, a)) or "observation" (r(s), a departure; as imitation's reward nets with
            ``use_action=False``): the members ignore the action columns of each row, so the
            reward cannot prefer one action where the action does not matter.
        reward_members: ensemble size (default 3).
        reward_hidden: hidden layer widths of each member (default (256, 256, 256)).
        reward_lr: Adam learning rate of the ensemble (default 3e-4).
        reward_batch_size: pairs per minibatch of reward training (default 128).
        reward_max_epochs: most epochs per reward update (default 50, the ``reward_update`` of
            the PEBBLE scripts for DeepMind Control; their Meta-world runs use 10, and B-Pref's
            config file default of 200 is overridden by every published script).
        reward_target_accuracy: stop a reward update above this training accuracy (0.97).
        reward_update: "full" (default, the paper's: every round retrains for up to
            ``reward_max_epochs`` epochs over all labels, so its cost grows with them) or
            "bounded" (every round takes at most ``reward_minibatches`` minibatches drawn from
            all labels, warm-started from the last round; a departure, measured in
            ``bench/pebble_labels.py --reward-update full bounded``).
        reward_minibatches: the bound of a "bounded" round (default 100).
        reward_precision: arithmetic of reward training, "auto" (default: bfloat16 products on
            hardware with fast bfloat16, float32 elsewhere), "float32" or "bfloat16" (see
            :class:`~agents.common.reward_models.RewardEnsemble`).
        share_true_reward: put true rewards into the queries; None decides from the teacher
            (:func:`oracles.context.uses_true_reward`).
        reset_critic: re-initialize the critic at the end of pre-training (default True).
        reset_update: SAC gradient steps (critic, actor and temperature) right after that
            reset, on the relabelled buffer (default 100, B-Pref's ``reset_update``; 0 skips).
        learning_starts: random seed steps (default 1000).
        sac_core: "fast" (default: :class:`~agents.common.fast_sac.FastSAC`'s gradient step, the
            same updates as SB3's within float rounding, 1.2-1.5x its steps/s here) or
            "sb3" (SB3's own ``SAC.train``).
        sac_precision: "float32" (default) or "bfloat16" (the fast core's hidden-layer products
            in bfloat16 on AMX CPUs; see ``bench/sac_equivalence.py``).
        replay_buffer_class: must be :class:`TrueRewardReplayBuffer` or a subclass (default).
        feedback_kind: what a round asks (:mod:`agents.common.feedback_kinds`): "comparison"
            (default, the paper's pairs), "rating" (one segment, stars 1..``rating_classes``,
            RbRL's loss), "choice" (best of ``feedback_k`` segments, Luce's), "ranking" (of
            ``feedback_k`` segments, a :class:`~oracles.Ranking`, Plackett-Luce's), or a
            sequence of them, a schedule: round
            r asks entry r mod its length. A query of any kind counts once against
            ``max_feedback``; the ensemble trains on every answer of every kind together.
        feedback_k: segments per choice or ranking (default 4).
        rating_classes: rating classes n (default 5: stars 1-5).
        rating_sharpness: RbRL's k (default :data:`agents.common.reward_models.RATING_SHARPNESS`).
        **kwargs: passed to :class:`stable_baselines3.SAC`.

    Raises:
        ValueError: for a non-Box action space, a dict or image observation with an MLP policy,
            or inconsistent feedback settings (e.g. ``max_feedback < reward_batch``).
        TypeError: if ``teacher`` cannot answer a kind ``feedback_kind`` asks (``compare``,
            ``rate``, ``choose``).
    """

    def __init__(
        self,
        policy: str | type,
        env: GymEnv | str | None,
        teacher: ComparisonTeacher | None = None,
        *,
        max_feedback: int = 1400,
        reward_batch: int = 50,
        num_interact: int = 5000,
        segment_len: int = 50,
        query_selection: str = "disagreement",
        large_batch: int = 10,
        query_episodes: int | None = 100,
        unsup_steps: int = 9000,
        knn_k: int = 5,
        intrinsic_input: IntrinsicInput = "observation",
        reward_inputs: RewardInputs = "observation_action",
        reward_members: int = 3,
        reward_hidden: Sequence[int] = (256, 256, 256),
        reward_lr: float = 3e-4,
        reward_batch_size: int = 128,
        reward_max_epochs: int = 50,
        reward_target_accuracy: float = 0.97,
        reward_update: RewardUpdate = "full",
        reward_minibatches: int = 100,
        reward_precision: Precision = "auto",
        share_true_reward: bool | None = None,
        reset_critic: bool = True,
        reset_update: int = 100,
        learning_starts: int = 1000,
        sac_core: SACCore = "fast",
        sac_precision: SACPrecision = "float32",
        replay_buffer_class: type[TrueRewardReplayBuffer] | None = None,
        feedback_kind: str | Sequence[str] = "comparison",
        feedback_k: int = 4,
        rating_classes: int = 5,
        rating_sharpness: float = RATING_SHARPNESS,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        schedule = _feedback_schedule(feedback_kind)
        if int(feedback_k) < 2 or int(rating_classes) < 2 or not rating_sharpness > 0:
            raise ValueError(
                f"feedback_k and rating_classes must be >= 2 and rating_sharpness > 0, got "
                f"{feedback_k}, {rating_classes} and {rating_sharpness}"
            )
        if _init_setup_model:
            self._check_spaces(policy, env)
            if teacher is None:
                raise TypeError(
                    "teacher must answer Comparison queries (oracles.ComparisonTeacher), got "
                    "None; PEBBLE.load(path, env, teacher=...) passes it again when resuming"
                )
        _check_teacher(teacher, schedule)
        for name, value in {
            "max_feedback": max_feedback,
            "reward_batch": reward_batch,
            "num_interact": num_interact,
            "segment_len": segment_len,
            "large_batch": large_batch,
            "knn_k": knn_k,
            "reward_members": reward_members,
            "reward_batch_size": reward_batch_size,
            "reward_max_epochs": reward_max_epochs,
            "reward_minibatches": reward_minibatches,
        }.items():
            if int(value) < 1:
                raise ValueError(f"{name} must be >= 1, got {value}")
        if max_feedback < reward_batch:
            raise ValueError(
                f"max_feedback must be >= reward_batch (one full round), got max_feedback="
                f"{max_feedback} < reward_batch={reward_batch}"
            )
        if query_selection not in QUERY_SELECTORS:
            raise ValueError(
                f"query_selection must be one of {QUERY_SELECTORS}, got {query_selection!r}"
            )
        if reward_precision not in PRECISIONS:
            raise ValueError(
                f"reward_precision must be one of {PRECISIONS}, got {reward_precision!r}"
            )
        if unsup_steps < 0 or reset_update < 0:
            raise ValueError(f"unsup_steps and reset_update must be >= 0, got {unsup_steps} and "
                             f"{reset_update}")
        if query_episodes is not None and int(query_episodes) < 1:
            raise ValueError(f"query_episodes must be >= 1 or None, got {query_episodes}")
        if intrinsic_input not in INTRINSIC_INPUTS:
            raise ValueError(
                f"intrinsic_input must be one of {INTRINSIC_INPUTS}, got {intrinsic_input!r}")
        _check_reward_inputs(reward_inputs)
        if reward_update not in REWARD_UPDATES:
            raise ValueError(
                f"reward_update must be one of {REWARD_UPDATES}, got {reward_update!r}"
            )
        if sac_core not in SAC_CORES:
            raise ValueError(f"sac_core must be one of {SAC_CORES}, got {sac_core!r}")
        if sac_precision not in SAC_PRECISIONS:
            raise ValueError(
                f"sac_precision must be one of {SAC_PRECISIONS}, got {sac_precision!r}"
            )
        if replay_buffer_class is None:
            replay_buffer_class = TrueRewardReplayBuffer
        if not (isinstance(replay_buffer_class, type)
                and issubclass(replay_buffer_class, TrueRewardReplayBuffer)):
            raise ValueError(
                f"replay_buffer_class must be TrueRewardReplayBuffer or a subclass (it keeps the "
                f"true rewards apart), got {replay_buffer_class!r}"
            )
        self.teacher = teacher
        """The teacher every query goes to (as given; not saved with the model)."""
        self.max_feedback = int(max_feedback)
        self.reward_batch = int(reward_batch)
        self.num_interact = int(num_interact)
        self.segment_len = int(segment_len)
        self.query_selection = query_selection
        self.large_batch = int(large_batch)
        self.query_episodes = None if query_episodes is None else int(query_episodes)
        self.unsup_steps = int(unsup_steps)
        self.knn_k = int(knn_k)
        self.intrinsic_input = intrinsic_input
        self.reward_inputs = reward_inputs
        self.reward_members = int(reward_members)
        self.reward_hidden = tuple(int(h) for h in reward_hidden)
        self.reward_lr = float(reward_lr)
        self.reward_batch_size = int(reward_batch_size)
        self.reward_max_epochs = int(reward_max_epochs)
        self.reward_target_accuracy = float(reward_target_accuracy)
        self.reward_update = reward_update
        self.reward_minibatches = int(reward_minibatches)
        self.reward_precision = reward_precision
        self.share_true_reward = share_true_reward
        """The argument: True, False, or None (decide from the teacher)."""
        self.shares_true_reward = bool(share_true_reward)
        """Whether queries carry the true rewards, for the current teacher."""
        self.reset_critic = bool(reset_critic)
        self.reset_update = int(reset_update)
        self.feedback_kind = feedback_kind if isinstance(feedback_kind, str) else list(
            feedback_kind)
        """The argument: one kind or a schedule of kinds."""
        self.feedback_schedule = schedule
        """The kinds round r asks, entry r mod its length."""
        self.feedback_k = int(feedback_k)
        self.rating_classes = int(rating_classes)
        self.rating_sharpness = float(rating_sharpness)
        self._init_progress(schedule)
        super().__init__(
            policy,
            env,  # type: ignore[arg-type]
            learning_starts=learning_starts,
            replay_buffer_class=replay_buffer_class,
            core=sac_core,
            precision=sac_precision,
            _init_setup_model=False,
            **kwargs,
        )
        self.query_rng = np.random.default_rng(self.seed)
        """Draws candidate segments and uniform queries."""
        if _init_setup_model:
            self._setup_model()

    # --------------------------------------------------------------------------- checks / setup
    @staticmethod
    def _check_spaces(policy: str | type, env: GymEnv | str | None) -> None:
        obs_space, act_space = _spaces_of(env)
        if act_space is not None and not isinstance(act_space, spaces.Box):
            raise ValueError(
                f"env's action space must be a gymnasium.spaces.Box (PEBBLE is built on SAC), "
                f"got {act_space}"
            )
        if isinstance(obs_space, (spaces.Dict, spaces.Tuple)):
            raise ValueError(
                f"env's observation space must be a Box (the reward model reads flat "
                f"(s, a) rows), got {type(obs_space).__name__}; flatten it with "
                "gymnasium.wrappers.FlattenObservation"
            )
        if obs_space is not None and is_image_space(obs_space) and policy == "MlpPolicy":
            raise ValueError(
                f"env's observation space {obs_space} is an image, which policy='MlpPolicy' "
                "cannot read well; pass policy='CnnPolicy' or wrap the env to give feature "
                "vectors"
            )

    def _init_progress(self, schedule: Sequence[str]) -> None:
        """The feedback progress, saved with the model (PrefPPO shares it)."""
        self.kind_data = FeedbackData()
        """Every labelled rating, choice and ranking so far (comparisons: :attr:`dataset`)."""
        self.kind_feedback: dict[str, int] = dict.fromkeys(schedule, 0)
        """Queries asked so far per kind."""
        # progress, saved with the model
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
        self.dataset = PreferenceDataset()
        """Every labelled pair so far."""
        self.state_entropy = StateEntropy(k=self.knn_k)
        """Intrinsic reward of pre-training."""
        self._last_intrinsic = float("nan")
        self.reward_model: RewardEnsemble | None = None
        """The reward ensemble (built in ``_setup_model``)."""

    def _setup_model(self) -> None:
        super()._setup_model()
        self.feedback_schedule = tuple(self.feedback_schedule)  # SB3's load gives a list
        obs_dim = spaces.flatdim(self.observation_space)
        act_dim = spaces.flatdim(self.action_space)
        self.reward_model = RewardEnsemble(
            obs_dim + act_dim,
            n_members=self.reward_members,
            hidden_sizes=self.reward_hidden,
            lr=self.reward_lr,
            precision=self.reward_precision,
            device=self.device,
            seed=self.seed,
            input_columns=reward_input_columns(self, obs_dim),
        )
        self._attach_hooks()
        self._decide_true_reward_sharing()

    def _decide_true_reward_sharing(self) -> None:
        """Decide anew for the current teacher whether its queries carry the true rewards."""
        if self.share_true_reward is None:
            self.shares_true_reward = self.teacher is not None and uses_true_reward(self.teacher)
        else:
            self.shares_true_reward = bool(self.share_true_reward)

    def _attach_hooks(self) -> None:
        buf = self.replay_buffer
        if not isinstance(buf, TrueRewardReplayBuffer):
            raise ValueError(
                f"PEBBLE's replay buffer must be a TrueRewardReplayBuffer, got {type(buf).__name__}"
            )
        buf.reward_hook = self._transition_reward if self.reward_ready else None
        buf.sample_hook = None if self.reward_ready else self._intrinsic_reward

    def _transition_reward(self, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
        assert self.reward_model is not None
        rows = np.concatenate([obs.reshape(obs.shape[0], -1), action], axis=1)
        return self.reward_model.predict(rows)

    def _intrinsic_reward(self, batch: ReplayBufferSamples) -> th.Tensor:
        buf = self.replay_buffer
        assert isinstance(buf, TrueRewardReplayBuffer)
        points = th.as_tensor(buf.flat_observations(), device=self.device).float()
        states = (batch.observations if self.intrinsic_input == "observation"
                  else batch.next_observations)
        reward = self.state_entropy(states.reshape(states.shape[0], -1).float(), points)
        self._last_intrinsic = float(reward.mean())
        return reward

    # ------------------------------------------------------------------------------- the loop
    def learn(
        self: SelfPEBBLE,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "PEBBLE",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfPEBBLE:
        """Train for ``total_timesteps`` env steps (SB3's meaning of every argument).

        Warns:
            UserWarning: if the budget ends before the first feedback round (at env step
                ``learning_starts + unsup_steps``), naming the settings to lower.
            oracles.errors.TiedSegmentsWarning: once per learner, when most queries of a
                round given to a teacher that reads the true reward tie in true return
                (:func:`agents.common.ties.warn_on_ties`).

        Raises:
            TypeError: if the model has no teacher while feedback is still due.
        """
        if self.teacher is None and self.feedback < self.max_feedback:
            raise TypeError(
                "PEBBLE has no teacher; pass one to the constructor or to "
                "PEBBLE.load(path, env, teacher=...)"
            )
        end = total_timesteps + (0 if reset_num_timesteps else self.num_timesteps)
        first_round = self.learning_starts + self.unsup_steps
        if not self.reward_ready and self.feedback < self.max_feedback and end < first_round:
            warnings.warn(
                f"{type(self).__name__}.learn ends at env step {end}, before the first feedback "
                f"round at learning_starts + unsup_steps = {self.learning_starts} + "
                f"{self.unsup_steps} = {first_round}: no query will be asked and the reward "
                "stays untrained; lower unsup_steps or learning_starts, or raise "
                "total_timesteps",
                UserWarning,
                stacklevel=2,
            )
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    def _on_step(self) -> None:
        super()._on_step()
        if not self.reward_ready:
            if self.num_timesteps >= self.learning_starts + self.unsup_steps:
                if self._feedback_round(first=True) and self.reset_critic:
                    self._reset_critic()
            return
        self.interact_count += self.n_envs
        if self.interact_count >= self.num_interact and self.feedback < self.max_feedback:
            if self._feedback_round(first=False):
                self.interact_count = 0

    def _margin(self, buf: TrueRewardReplayBuffer) -> float:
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
            context = {"source": type(self).__name__.lower(), "timestep": int(self.num_timesteps),
                       "round": self.rounds, "index": i, "kind": kind}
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
        context: dict[str, Any] = {
            "source": type(self).__name__.lower(),
            "timestep": int(self.num_timesteps),
            "round": self.rounds,
        }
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
            self.last_reward_update = model.train_feedback(
                feedback, batch_size=self.reward_batch_size, max_epochs=self.reward_max_epochs,
                target_accuracy=self.reward_target_accuracy,
                max_minibatches=(
                    self.reward_minibatches if self.reward_update == "bounded" else None
                ))
            relabel_replay_buffer(self.replay_buffer, model.predict)  # type: ignore[arg-type]
        elif len(self.dataset):
            assert self.dataset.seg0 is not None and self.dataset.seg1 is not None
            self.last_reward_update = model.train(
                self.dataset.seg0,
                self.dataset.seg1,
                self.dataset.mu,
                batch_size=self.reward_batch_size,
                max_epochs=self.reward_max_epochs,
                target_accuracy=self.reward_target_accuracy,
                max_minibatches=(
                    self.reward_minibatches if self.reward_update == "bounded" else None
                ),
            )
            relabel_replay_buffer(self.replay_buffer, model.predict)  # type: ignore[arg-type]
        elif first:
            warnings.warn(
                "PEBBLE's first feedback round got no labels (every query was skipped); the "
                "agent goes on with an untrained reward model",
                stacklevel=3,
            )

    def _round_summary(self) -> str:
        acc = self.last_reward_update.accuracy if self.last_reward_update else float("nan")
        return (
            f"{type(self).__name__} round {self.rounds} at step {self.num_timesteps}: feedback "
            f"{self.feedback}/{self.max_feedback}, labelled {self.labeled_feedback}, reward "
            f"accuracy {acc:.3f}"
        )

    def _reset_critic(self) -> None:
        """Re-initialize the critic and its target and restart the critic's optimizer.

        Then ``reset_update`` SAC gradient steps follow (B-Pref's ``reset_critic`` and
        ``update_after_reset``).
        """
        for module in self.critic.modules():
            if isinstance(module, th.nn.Linear):
                module.reset_parameters()
        self.critic_target.load_state_dict(self.critic.state_dict())
        if self.policy.share_features_extractor:
            params = [p for n, p in self.critic.named_parameters() if "features_extractor" not in n]
        else:
            params = list(self.critic.parameters())
        self.critic.optimizer = self.policy.optimizer_class(
            params,
            lr=self.lr_schedule(self._current_progress_remaining),
            **self.policy.optimizer_kwargs,
        )
        if self.reset_update and self.replay_buffer is not None and self.replay_buffer.size():
            self.train(gradient_steps=self.reset_update, batch_size=self.batch_size)

    # -------------------------------------------------------------------------------- logging
    def _record_pebble(self) -> None:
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

    def dump_logs(self) -> None:
        """Record the ``pebble/`` keys, then write the logs as SB3 does."""
        self._record_pebble()
        super().dump_logs()

    # --------------------------------------------------------------------------- persistence
    def _reward_generators(self) -> list[np.random.Generator]:
        """The generators that shuffle reward training.

        The ensemble's, or each of a model's ``ensembles`` (MOSAIC's, one per objective).
        """
        model = self.reward_model
        return [e.rng for e in getattr(model, "ensembles", None) or [model] if e is not None]

    def save(self, path: str | Path, exclude: Any = None, include: Any = None) -> None:
        """Save as SB3 does, with the state of the reward training's generators.

        A loaded model then shuffles its minibatches as the saved one would have.
        """
        self._reward_rng_states = [g.bit_generator.state for g in self._reward_generators()]
        super().save(path, exclude=exclude, include=include)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "teacher", "reward_model"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        return [*state_dicts, "reward_model.members", "reward_model.optimizer"], variables

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfPEBBLE],
        path: str | Path,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        *,
        teacher: ComparisonTeacher | None = None,
        **kwargs: Any,
    ) -> SelfPEBBLE:
        """Load a saved PEBBLE: policy, critic, reward ensemble, counters and labelled pairs.

        The teacher is passed again (behind a :class:`~oracles.RecordingTeacher` on the run's
        label store, to append to it). The replay buffer is saved and loaded separately
        (:meth:`save_replay_buffer` / :meth:`load_replay_buffer`), as in SB3. Continue with
        ``learn(n, reset_num_timesteps=False)``.

        Raises:
            TypeError: if ``teacher`` cannot answer the kinds of the saved ``feedback_kind``.
        """
        _check_teacher(teacher, ())  # the kinds are known once loaded
        model = super().load(
            path,
            env=env,
            device=device,
            custom_objects=custom_objects,
            print_system_info=print_system_info,
            force_reset=force_reset,
            teacher=teacher,
            **kwargs,
        )
        _check_teacher(teacher, model.feedback_schedule)
        saved = getattr(model, "_reward_rng_states", None)  # None: saved before they were
        for generator, state in zip(model._reward_generators(), saved or [], strict=False):
            generator.bit_generator.state = state
        return model

    def load_replay_buffer(self, path: str | Path, truncate_last_traj: bool = True) -> None:
        """Load a buffer saved by :meth:`save_replay_buffer` and reattach the reward hooks."""
        super().load_replay_buffer(path, truncate_last_traj=truncate_last_traj)
        self._attach_hooks()
