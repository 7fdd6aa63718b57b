"""One cell of ``mosaic_rewards``: ask the explaining teacher once, fit every condition, score.

A cell is one (task, teacher, seed). The teacher answers comparisons of uniformly drawn pairs of
the training pool (overall label, per-objective labels, highlights, text); at every budget each
condition is fitted on a prefix of those answers and scored on the held-out pool.

MOSAIC's conditions are fitted by :class:`agents.MOSAIC`'s own steps, called on pool segments
rather than on its replay buffer: ``_keep_answers`` (per-objective labels: given, else read
from the text, else μ inherited; highlights and text cues), ``_train_objectives`` (every
objective's ensemble, with the highlight term where on) and ``_update_weights`` (Ω_w from all
texts, the offline vote). The learner is built on a stand-in env of the pool's observation and
action spaces (:class:`PoolEnv`), so nothing is re-implemented; one fit per budget from fresh
ensembles (the learner retrains the same ensembles every round, and its text cues without a
"when" find a highlight only from the second round on: here only the teacher's highlights and
"start"/"middle"/"end" cues make highlights).
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from prefenvs.experiments.common.person_time import query_seconds
from prefenvs.experiments.common.pool_cells import cell_file, read_pool
from prefenvs.experiments.common.reward_scores import Scorer, segment_rows
from prefenvs.experiments.mosaic_rewards.config import (
    TEACHERS,
    MosaicRewardsConfig,
    MosaicTaskConfig,
)
from prefenvs.experiments.runs import write_text

__all__ = ["CombinedReward", "ParsedTexts", "PoolEnv", "fit_cell", "fit_record", "importance",
           "ladder", "mu_weights", "omega_angle"]

_MOSAIC_VARIANTS = {"mosaic_no_highlights": (False, True), "mosaic": (True, True),
                    "no_inheritance": (False, False)}
"""Condition -> (use_highlights, inherit_mu) of the MOSAIC learner that fits it."""


def importance(weights: Any) -> np.ndarray:
    """The true Ω_w in the models' coordinates: |w| / Σ|w| (each r_i measures goodness)."""
    w = np.abs(np.asarray(weights, dtype=float))
    return w / w.sum()


def omega_angle(omega: Any, weights: Any) -> float:
    """Angle in degrees between Ω_w and the true importances |w| (0: the same direction)."""
    a, b = np.asarray(omega, dtype=float), importance(weights)
    cos = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


class CombinedReward:
    """Σ_i Ω_wi r_i of a :class:`~agents.mosaic.reward.MultiObjectiveReward`'s ensembles.

    With the scorer's interface (``predict`` of rows (N, D), ``segment_returns`` of segments
    (N, T, D) -> (1, N)), for any Ω_w without changing the model's own weights.
    """

    def __init__(self, model: Any, weights: Any) -> None:
        self.model = model
        self.weights = np.asarray(weights, dtype=float)

    def predict(self, rows: np.ndarray) -> np.ndarray:
        """Σ_i Ω_wi r_i(row) of rows (N, D), shape (N,), float32."""
        return (self.weights @ self.model.objective_rewards(rows)).astype(np.float32)

    def segment_returns(self, segments: np.ndarray) -> np.ndarray:
        """Predicted returns of segments (N, T, D), shape (1, N) (one "member")."""
        N, T, D = segments.shape
        return self.predict(segments.reshape(N * T, D)).reshape(1, N, T).sum(axis=-1)


class ParsedTexts:
    """A text parser that returns parses made beforehand (one batched pass per cell).

    :meth:`agents.common.text.OfflineParser.parse_many` reads every answer's text once;
    each MOSAIC learner of the cell then gets the same parses through ``parse``, as from the
    offline parser itself (``parse_many`` is tested equal to ``parse``). It has no
    ``weights`` method, so the learner's Ω_w is the offline vote, as with the offline parser.
    """

    def __init__(self, texts: list[str], features: tuple[str, ...], parser: Any) -> None:
        unique = list(dict.fromkeys(texts))
        self.features = features
        self.parsed = dict(zip(unique, parser.parse_many(unique, features), strict=True))

    def parse(self, text: str, features: Any) -> Any:
        """The parse of ``text`` (one of the texts given); raises KeyError for another."""
        if tuple(features) != self.features:
            raise ValueError(f"features {tuple(features)} differ from {self.features}")
        return self.parsed[text]


class PoolEnv(gym.Env):
    """A stand-in env with a pool's spaces, so that :class:`agents.MOSAIC` can be built.

    Never stepped by a cell: the learner's feedback steps are called on pool segments.

    Args:
        obs_dim: observation width O.
        act_dim: action width A (actions in [-1, 1]).
        reward_dim: k, the objectives.
    """

    def __init__(self, obs_dim: int, act_dim: int, reward_dim: int) -> None:
        self.observation_space = spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (act_dim,), np.float32)
        self.reward_space = spaces.Box(-np.inf, np.inf, (reward_dim,), np.float32)
        self.reward_dim = reward_dim

    def reset(self, *, seed: int | None = None, options: Any = None) -> Any:  # noqa: D102
        super().reset(seed=seed)
        return np.zeros(self.observation_space.shape, np.float32), {}

    def step(self, action: Any) -> Any:  # noqa: D102
        r = np.zeros(self.reward_dim, np.float32)
        return (np.zeros(self.observation_space.shape, np.float32), 0.0, True, False,
                {"vector_reward": r})


def ladder(config: MosaicRewardsConfig, click_s: float, text_s: float
           ) -> list[tuple[str, float, int, int]]:
    """(ladder, budget, Preference's answers, MOSAIC's answers) of every rung.

    The label ladder gives both the same answers; a rung of m person-minutes gives each
    floor(60 m / its seconds per answer) (left out where either gets none).
    """
    out = [("labels", float(b), int(b), int(b)) for b in config.budgets]
    for m in config.person_minutes:
        n_click, n_text = (int(math.floor(60.0 * m / s)) for s in (click_s, text_s))
        if min(n_click, n_text) >= 1:
            out.append(("minutes", float(m), n_click, n_text))
    return out


def _mosaic(config: MosaicRewardsConfig, features: tuple[str, ...], dims: tuple[int, int],
            seed: int, use_highlights: bool, inherit_mu: bool, parser: Any, teacher: Any
            ) -> Any:
    """A MOSAIC learner on a :class:`PoolEnv` with the config's ensembles and fit.

    ``teacher`` is the cell's (the learner checks its protocol; it is never asked: the
    answers are given to the feedback steps).
    """
    from agents import MOSAIC

    f, m = config.fit, config.mosaic
    return MOSAIC(
        "MlpPolicy", PoolEnv(dims[0], dims[1], len(features)), teacher, features=features,
        weights="language", use_highlights=use_highlights, inherit_mu=inherit_mu,
        highlight_lambda=m.highlight_lambda, highlight_len=m.highlight_len,
        highlight_weight=m.highlight_weight, parser=parser, seed=seed, device="cpu",
        reward_members=f.n_members, reward_hidden=tuple(f.hidden), reward_lr=f.lr,
        reward_batch_size=f.batch_size, reward_max_epochs=f.max_epochs,
        reward_target_accuracy=f.target_accuracy, reward_update="bounded",
        reward_minibatches=f.max_minibatches, reward_precision="float32",
        buffer_size=16, learning_starts=0, policy_kwargs={"net_arch": [8]}, verbose=0)


def _fit_mosaic(learner: Any, rows: np.ndarray, idx: np.ndarray, answers: list[Any]) -> Any:
    """MOSAIC's feedback steps on the first answers: labels, per-objective fits, Ω_w."""
    from agents.common.buffers import SegmentPairs

    n = len(answers)
    zeros = np.zeros((n, rows.shape[1]), np.float32)
    pairs = SegmentPairs(rows[idx[:n, 0]], rows[idx[:n, 1]], zeros, zeros)
    learner._keep_answers(pairs, list(enumerate(answers)))
    learner._train_objectives()
    learner._update_weights()
    return learner.reward_model


def fit_record(results: list[Any]) -> dict[str, str]:
    """``fit_stopped`` and ``fit_minibatches`` of a condition's fits, one entry per ensemble.

    Preference has one ensemble, a MOSAIC condition one per objective (";"-joined, in the
    features' order). A :class:`~agents.common.reward_models.TrainResult`'s ``stopped``
    ("target", "max_epochs", "max_minibatches") and its optimizer steps; "none" and 0 for
    an ensemble that had no labels to fit.
    """
    return {"fit_stopped": ";".join(r.stopped if r is not None else "none" for r in results),
            "fit_minibatches": ";".join(str(r.minibatches if r is not None else 0)
                                        for r in results)}


def _fitted_weights(model: Any, rows: np.ndarray, true_returns: np.ndarray) -> np.ndarray:
    """Non-negative least squares of the training pool's true returns on the objectives'.

    Per-objective predicted segment returns (centred) against the true w·r returns
    (centred): the best Σ_i c_i r_i, c >= 0, in the sense of squared error on the pool.
    """
    from scipy.optimize import nnls

    N, T, D = rows.shape
    per = model.objective_rewards(rows.reshape(N * T, D)).reshape(-1, N, T).sum(-1).T  # (N, k)
    c, _ = nnls(per - per.mean(0), true_returns - true_returns.mean())
    return c / c.sum() if c.sum() > 0 else np.full(per.shape[1], 1.0 / per.shape[1])


def mu_weights(model: Any, seg0: np.ndarray, seg1: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Ω_w >= 0 maximizing the Bradley-Terry likelihood of the overall labels μ.

    P(σ¹ ≻ σ⁰) = σ(Σ_i c_i (R̂_i(σ¹) − R̂_i(σ⁰))) with R̂_i objective i's predicted segment
    return; c >= 0 by L-BFGS-B from c = 1/k, returned normalized to sum 1 (uniform when all
    c are 0).

    Args:
        model: a :class:`~agents.mosaic.reward.MultiObjectiveReward`.
        seg0: first segments, shape (n, T, D).
        seg1: second segments, shape (n, T, D).
        mu: labels in [0, 1], shape (n,) (1: the second preferred).
    """
    from scipy.optimize import minimize

    n, T, D = seg0.shape
    k = model.n_objectives

    def returns(segs: np.ndarray) -> np.ndarray:
        return model.objective_rewards(segs.reshape(n * T, D)).reshape(k, n, T).sum(-1).T

    d = returns(seg1) - returns(seg0)  # (n, k)

    def nll(c: np.ndarray) -> tuple[float, np.ndarray]:
        z = d @ c
        p = 1.0 / (1.0 + np.exp(-np.clip(z, -50, 50)))
        loss = float(np.sum(np.logaddexp(0.0, z) - mu * z))
        return loss, d.T @ (p - mu)

    c = minimize(nll, np.full(k, 1.0 / k), jac=True, method="L-BFGS-B",
                 bounds=[(0.0, None)] * k).x
    return c / c.sum() if c.sum() > 0 else np.full(k, 1.0 / k)


def _objective_spearman(model: Any, rows: np.ndarray, goodness: np.ndarray) -> list[float]:
    """Held-out Spearman of each objective's predicted returns against its true goodness."""
    from scipy.stats import spearmanr

    N, T, D = rows.shape
    per = model.objective_rewards(rows.reshape(N * T, D)).reshape(-1, N, T).sum(-1)
    return [float(spearmanr(p, g).statistic) if np.ptp(p) > 0 and np.ptp(g) > 0 else math.nan
            for p, g in zip(per, goodness.T, strict=True)]


def _mu_of(model: Any, rows: np.ndarray, idx: np.ndarray, answers: list[Any]) -> np.ndarray:
    """:func:`mu_weights` on the answered pairs (skipped answers left out)."""
    keep = [i for i, a in enumerate(answers) if a.mu is not None]
    if not keep:
        return np.full(model.n_objectives, 1.0 / model.n_objectives)
    return mu_weights(model, rows[idx[keep, 0]], rows[idx[keep, 1]],
                      np.asarray([answers[i].mu for i in keep], dtype=float))


def fit_cell(data: dict[str, Any], task_index: int, teacher_name: str, seed: int, out_dir: str,
             pool_path: str, watch: float) -> list[dict[str, Any]]:
    """Ask, fit every condition at every rung and score one (task, teacher, seed).

    Args:
        data: the config as JSON (validated again here: the call may run in a worker).
        task_index: the task's index in ``data["tasks"]``.
        teacher_name: one of :data:`~prefenvs.experiments.mosaic_rewards.config.TEACHERS`.
        seed: the cell's seed (pairs asked, the teacher's draws, every ensemble's init).
        out_dir: the run folder; the cell is written to ``cells/<name>.json`` when done and
            read back from there by a re-run.
        pool_path: the ``.npz`` of the seed's pool.
        watch: seconds a person watches one segment.

    Returns:
        One ``metrics.csv`` row per (rung, condition).
    """
    import torch as th

    from agents.common.reward_models import RewardEnsemble
    from agents.common.text import features_for_env, get_parser
    from oracles import MultiObjectiveTeacher
    from oracles.context import VECTOR_REWARDS_KEY
    from oracles.queries import Comparison

    config = MosaicRewardsConfig.model_validate(data)
    task: MosaicTaskConfig = config.tasks[task_index]
    path = cell_file(out_dir, task.env_id, teacher_name, seed)
    if path.is_file():
        return json.loads(path.read_text())
    th.set_num_threads(config.torch_threads)
    start = time.perf_counter()
    train, held = read_pool(pool_path)
    rows, held_rows = segment_rows(train), segment_rows(held)
    features = features_for_env(task.env_id)
    pool_seed = config.pool_of(seed)
    scorer = Scorer(held, None, _NoEpic, pool_seed)
    sign = np.sign(np.asarray(task.weights, dtype=float))
    goodness = held["vector_rewards"].sum(axis=1) * sign  # (N, k)
    t = config.teacher
    teacher = MultiObjectiveTeacher(
        task.weights, features, **TEACHERS[teacher_name], highlight_len=t.highlight_len,
        highlight_fraction=t.highlight_fraction, max_reasons=t.max_reasons,
        seed=int(np.random.SeedSequence([seed, 1]).generate_state(1)[0]))
    click_s = query_seconds("comparison", 2, watch, config.times)
    text_s = query_seconds("text", 2, watch, config.times)
    steps = ladder(config, click_s, text_s)
    n_max = max(max(a, b) for _, _, a, b in steps)
    rng = np.random.default_rng([seed, 2])
    idx = np.stack([rng.choice(len(rows), 2, replace=False) for _ in range(n_max)])
    answers = [teacher.compare(Comparison(
        rows[i], rows[j], features=features,
        context={VECTOR_REWARDS_KEY: train["vector_rewards"][[i, j]].tolist()}))
        for i, j in idx]
    ask_s = time.perf_counter() - start
    parser = ParsedTexts([a.text for a in answers if a.text], features, get_parser("offline"))
    f = config.fit
    dims = (train["obs"].shape[-1], train["actions"].shape[-1])
    true_train = train["rewards"].sum(axis=1)
    results: list[dict[str, Any]] = []

    def row(which: str, budget: float, cond: str, n: int, per_answer: float,
            scores: dict[str, float], omega: Any, fit_s: float, extra: dict[str, Any]
            ) -> dict[str, Any]:
        return {"task": task.env_id, "teacher": teacher_name, "ladder": which,
                "budget": budget, "condition": cond, "seed": seed, "pool_seed": pool_seed,
                "answers": n, "person_seconds": per_answer * n, **scores,
                "omega_angle": math.nan if omega is None else omega_angle(omega, task.weights),
                "omega": "" if omega is None else ";".join(f"{x:.4f}" for x in omega),
                "fit_seconds": fit_s, "ask_seconds": ask_s, **extra}

    for which, budget, n_click, n_text in steps:
        if "preference" in config.conditions:
            t0 = time.perf_counter()
            keep = [i for i, a in enumerate(answers[:n_click]) if a.mu is not None]
            model = RewardEnsemble(rows.shape[-1], n_members=f.n_members, hidden_sizes=f.hidden,
                                   lr=f.lr, precision="float32", seed=seed,
                                   member_pass=f.member_pass)
            fit = None
            if keep:
                fit = model.train(rows[idx[keep, 0]], rows[idx[keep, 1]],
                                  np.asarray([answers[i].mu for i in keep], np.float32),
                                  batch_size=f.batch_size, max_epochs=f.max_epochs,
                                  target_accuracy=f.target_accuracy,
                                  max_minibatches=f.max_minibatches)
            results.append(row(which, budget, "preference", n_click, click_s, scorer(model),
                               None, time.perf_counter() - t0,
                               {"objective_spearman": "", **fit_record([fit])}))
        for cond, (highlights, inherit) in _MOSAIC_VARIANTS.items():
            if cond not in config.conditions or (
                    cond == "no_inheritance" and teacher.mention == "all"):
                continue  # a teacher labelling every objective leaves nothing to inherit
            t0 = time.perf_counter()
            learner = _mosaic(config, features, dims, seed, highlights, inherit, parser,
                              teacher)
            mo = _fit_mosaic(learner, rows, idx, answers[:n_text])
            fit_s = time.perf_counter() - t0
            per = ";".join(f"{x:.4f}" for x in _objective_spearman(mo, held_rows, goodness))
            extra = {"objective_spearman": per, **fit_record(learner.objective_updates)}
            combos = [(cond, mo.weights)]
            if cond == "mosaic_no_highlights":
                k = len(features)
                combos += [(c, w) for c, w in (
                    ("oracle_weights", importance(task.weights)),
                    ("uniform_weights", np.full(k, 1.0 / k)),
                    ("fitted_weights", _fitted_weights(mo, rows, true_train)
                     if "fitted_weights" in config.conditions else None),
                    ("mu_weights", _mu_of(mo, rows, idx, answers[:n_text])
                     if "mu_weights" in config.conditions else None))
                    if c in config.conditions]
            for c, w in combos:
                results.append(row(which, budget, c, n_text, text_s,
                                   scorer(CombinedReward(mo, w)), w, fit_s, extra))
    write_text(path, json.dumps(results))  # whole or absent: a crashed run redoes the rest
    return results


class _NoEpic:
    """EPIC's settings for a scorer without a closed-form true reward (never used)."""

    transitions = 2
    mean_samples = 1
    gamma = 0.99
