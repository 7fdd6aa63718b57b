"""The ``reward_learning`` experiment: which kind of feedback teaches a good reward, per label
and per person-minute, under each B-Pref teacher, decided before any policy is trained.

Per task a pool of segments is drawn once from a spread of behaviours
(:mod:`prefenvs.experiments.segment_pools`: random actions, SAC checkpoints trained on the
true reward, Meta-world's scripted expert with noise) and cached; a disjoint held-out pool
comes from the same behaviours. Every (task, teacher, kind, seed) then

1. asks the same scripted teacher (:class:`oracles.ScriptedTeacher` with a B-Pref preset) the
   kind's queries about segments drawn uniformly from the training pool (no active query
   selection: every kind sees the same pool): comparisons of 2, ratings of 1 in
   ``rating_classes`` stars, best-of-k choices and rankings of k (``feedback_k``);
2. for every budget of the ladder (``budgets`` answers, and ``person_minutes`` of modelled
   labelling time, :func:`prefenvs.experiments.feedback_kinds.query_seconds`) trains a fresh
   :class:`agents.common.reward_models.RewardEnsemble` on the first answers with the kind's
   likelihood (:meth:`~agents.common.reward_models.RewardEnsemble.train_feedback`);
3. scores it on the held-out pool against the true reward: **pair accuracy** (share of
   held-out segment pairs with different true returns that the predicted returns order
   right), **Spearman's rho** of predicted against true segment returns
   (:func:`scipy.stats.spearmanr`), and **EPIC** (:func:`agents.common.epic.epic_distance`; the
   coverage distribution D is the held-out transitions, D_S and D_A their states and actions;
   only on tasks whose true reward is a known function of transitions,
   :data:`~prefenvs.experiments.segment_pools.TRANSITION_REWARDS`, else empty).

The answers for the largest budget are asked once and every smaller budget takes their first
ones, so the ladder of one seed is nested, as a person's labelling session would be. The
teacher's margin (skip and equal thresholds, B-Pref: mean episode return x segment length /
episode length) is the mean true return of the training pool's segments.

Statistics (``tests.csv``): per (task, teacher, ladder, budget, metric), the seeds pair a kind
with comparisons (same seed, same ensemble initialization); a paired t-test
(:func:`scipy.stats.ttest_rel`) of each kind against comparisons, Holm's correction over every
test of the metric (all tasks, teachers and budgets), and where the corrected test finds no
difference TOST (two one-sided paired t-tests, :func:`scipy.stats.ttest_1samp`) against
+-``equivalence_bound``. No test or CI is given for n < 3.

``prefenvs run configs/reward_learning.yaml --out DIR`` writes ``config.yaml``, ``pools/``
(the cached pools, unless ``cache_dir``), ``cells/`` (one JSON per (task, teacher, kind, seed),
written when done: a re-run resumes from them), ``metrics.csv`` (one row per cell and budget),
``tests.csv``, ``table.md`` (generated from them), ``reward_quality.png`` and ``summary.md``.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from prefenvs.experiments.config import Seed, StrictModel, check_env_id
from prefenvs.experiments.feedback_kinds import KindTimes, query_seconds
from prefenvs.experiments.pebble import Preset
from prefenvs.experiments.registry import register_experiment
from prefenvs.experiments.runs import (
    map_runs,
    pyplot,
    save_figure,
    start_run_folder,
    write_csv,
    write_summary,
)
from prefenvs.experiments.segment_pools import (
    BehaviourConfig,
    PoolSettings,
    load_pool,
    make_env,
    transition_reward,
)
from prefenvs.experiments.stats import mean_ci

__all__ = ["RewardLearningConfig", "RewardTaskConfig", "holm", "paired_tests",
           "reward_learning_table", "run_reward_learning"]

Kind = Literal["comparison", "rating", "choice", "ranking"]
KINDS: tuple[str, ...] = ("comparison", "rating", "choice", "ranking")
METRICS: tuple[str, ...] = ("pair_accuracy", "spearman", "epic")
"""Reward-quality scores (EPIC is a distance: lower is better)."""
FIELDS = ["task", "teacher", "kind", "ladder", "budget", "seed", "answers", "labels",
          "person_seconds", "pair_accuracy", "spearman", "epic", "train_accuracy", "seconds"]
TEST_FIELDS = ["task", "teacher", "ladder", "budget", "metric", "kind", "n", "mean_diff",
               "ci_low", "ci_high", "p", "p_holm", "verdict", "p_tost"]


class RewardTaskConfig(StrictModel):
    """One task: its env, the behaviours of its pool, and its teacher's rating scale."""

    env_id: str
    weights: list[float] | None = None
    """Hidden weights w of a multi-objective id: the true reward is w·r."""
    env_kwargs: dict[str, Any] = {}
    env_imports: list[str] = []
    behaviours: list[BehaviourConfig] = Field(min_length=1)
    rating_range: list[float] | None = Field(None, min_length=2, max_length=2)
    """(lowest, highest) reward per step, the ends of the rating scale; None: the teacher's
    adaptive scale (the returns it has seen)."""
    seconds_per_step: float | None = Field(None, gt=0)
    """Seconds a person watches per env step; None: the env's ``dt`` (else 0.05)."""


class RewardSettings(StrictModel):
    """The reward ensemble and its training (the same for every kind)."""

    n_members: int = Field(3, ge=1)
    hidden: list[int] = [64, 64]
    lr: float = Field(3e-4, gt=0)
    batch_size: int = Field(128, ge=1)
    max_epochs: int = Field(50, ge=1)
    target_accuracy: float = Field(0.97, gt=0, le=1)
    max_minibatches: int | None = Field(300, ge=1)
    """Bound on optimizer steps per fit (None: ``max_epochs`` only), so a fit's cost does not
    grow with the budget."""


class EpicSettings(StrictModel):
    gamma: float = Field(0.99, ge=0, le=1)
    transitions: int = Field(1000, ge=2)
    """Held-out transitions drawn as the coverage distribution D."""
    mean_samples: int = Field(128, ge=1)
    """Draws of D_S and D_A per expectation."""


class RewardLearningConfig(StrictModel):
    """Tasks x teachers x kinds x budgets x seeds, one reward ensemble."""

    experiment: Literal["reward_learning"] = "reward_learning"
    tasks: list[RewardTaskConfig] = Field(min_length=1)
    kinds: list[Kind] = list(KINDS)
    teachers: list[Preset] = ["oracle", "noisy", "mistake", "skip", "myopic", "equal"]
    budgets: list[int] = Field([10, 30, 100, 300, 1000], min_length=1)
    """Answers per fit (the label ladder)."""
    person_minutes: list[float] = [2.0, 10.0, 30.0, 100.0]
    """Modelled labelling minutes per fit (the equal-time ladder); each kind gets
    floor(60 m / its seconds per answer) answers."""
    seeds: list[Seed] = Field(list(range(20)), min_length=1, max_length=1000)
    feedback_k: int = Field(4, ge=2, le=6)
    rating_classes: int = Field(5, ge=2)
    pool: PoolSettings = PoolSettings()
    reward: RewardSettings = RewardSettings()
    epic: EpicSettings = EpicSettings()
    times: KindTimes = KindTimes()
    alpha: float = Field(0.05, gt=0, lt=1)
    equivalence_bound: float = Field(0.05, gt=0)
    """TOST bound on the paired mean difference, in each metric's units (rho, accuracy,
    EPIC distance)."""
    cache_dir: str | None = None
    """Folder of the cached pools (None: ``pools/`` in the run folder)."""
    workers: int | None = Field(None, ge=1)
    torch_threads: int = Field(1, ge=1)

    @model_validator(mode="after")
    def _check(self) -> RewardLearningConfig:
        for task in self.tasks:
            if task.weights is None:
                check_env_id(task.env_id, task.env_imports)
        if any(b < 1 for b in self.budgets) or any(m <= 0 for m in self.person_minutes):
            raise ValueError("budgets must be >= 1 answers and person_minutes > 0")
        if "comparison" not in self.kinds and len(self.kinds) > 1:
            raise ValueError("kinds must include 'comparison' (every test is against it)")
        return self


# --------------------------------------------------------------------------------- scoring
def pair_accuracy(pred: np.ndarray, true: np.ndarray) -> float:
    """Share of pairs (i < j) with different true returns whose predicted order is right.

    Ties in the prediction count half.
    """
    dt = np.sign(true[:, None] - true[None, :])
    dp = np.sign(pred[:, None] - pred[None, :])
    upper = np.triu(np.ones_like(dt, dtype=bool), 1) & (dt != 0)
    if not upper.any():
        return math.nan
    agree = np.where(dp == 0, 0.5, (dp == dt).astype(float))
    return float(agree[upper].mean())


def _rows(pool: dict[str, np.ndarray]) -> np.ndarray:
    """(N, T, O + A) float32 reward-model inputs: observation and action of each step."""
    return np.concatenate([pool["obs"], pool["actions"]], axis=-1).astype(np.float32)


class _Scorer:
    """The held-out pool's scores of one reward model (EPIC's samples drawn once per task)."""

    def __init__(self, held: dict[str, np.ndarray], true_fn: Any, epic: EpicSettings,
                 seed: int) -> None:
        self.rows = _rows(held)
        self.true_returns = held["rewards"].sum(axis=1)
        self.true_fn = true_fn
        self.epic = epic
        rng = np.random.default_rng([seed, 7])
        flat = {k: held[k].reshape(-1, held[k].shape[-1]) for k in ("obs", "actions",
                                                                    "next_obs")}
        n = len(flat["obs"])
        pick = rng.choice(n, min(epic.transitions, n), replace=False)
        self.transitions = tuple(flat[k][pick] for k in ("obs", "actions", "next_obs"))
        self.mean_states = flat["obs"][rng.choice(n, epic.mean_samples)]
        self.mean_actions = flat["actions"][rng.choice(n, epic.mean_samples)]
        self.seed = seed

    def __call__(self, model: Any) -> dict[str, float]:
        from scipy.stats import spearmanr

        from agents.common.epic import epic_distance

        pred = model.segment_returns(self.rows).mean(axis=0)
        out = {"pair_accuracy": pair_accuracy(pred, self.true_returns),
               "spearman": float(spearmanr(pred, self.true_returns).statistic)
               if np.ptp(pred) > 0 else math.nan, "epic": math.nan}
        if self.true_fn is not None:
            def learned(s: np.ndarray, a: np.ndarray, s2: np.ndarray) -> np.ndarray:
                return model.predict(np.concatenate([s, a], axis=1).astype(np.float32))
            try:
                out["epic"] = epic_distance(learned, self.true_fn, *self.transitions,
                                            self.mean_states, self.mean_actions,
                                            self.epic.gamma, self.seed)
            except ValueError:  # a constant learned reward: EPIC is undefined
                pass
        return out


# ------------------------------------------------------------------------------ one cell
def _ask(teacher: Any, kind: str, pool: dict[str, np.ndarray], rows: np.ndarray, n: int,
         k: int, n_classes: int, margin: float, rng: np.random.Generator
         ) -> tuple[np.ndarray, list[Any], list[int | None]]:
    """n answers of ``kind``: (segment indices (n, S), labels, n_ranked); a skip is None."""
    from agents.common.feedback_kinds import ask_segments, segments_per_query
    from oracles.context import MARGIN_KEY, TRUE_REWARDS_KEY
    from oracles.queries import Comparison

    S = segments_per_query(kind, k)
    N = len(rows)
    idx = np.stack([rng.choice(N, S, replace=False) for _ in range(n)])
    labels: list[Any] = []
    ranked: list[int | None] = []
    for q in idx:
        true = pool["rewards"][q]
        if kind == "comparison":
            context = {TRUE_REWARDS_KEY: [true[0].tolist(), true[1].tolist()],
                       MARGIN_KEY: margin}
            labels.append(teacher.compare(Comparison(rows[q[0]], rows[q[1]],
                                                     context=context)).mu)
            ranked.append(None)
        else:
            label, m = ask_segments(teacher, kind, rows[q], {}, true=true, margin=margin,
                                    n_classes=n_classes)
            labels.append(label)
            ranked.append(m)
    return idx, labels, ranked


def _feedback(kind: str, rows: np.ndarray, idx: np.ndarray, labels: list[Any],
              ranked: list[int | None], n_classes: int) -> Any:
    """The first answers as a SegmentFeedback (skipped comparisons left out), or None."""
    from agents.common.reward_models import SegmentFeedback

    keep = [i for i, lab in enumerate(labels) if lab is not None]
    if not keep:
        return None
    segs = rows[idx[keep]]
    lab = np.asarray([labels[i] for i in keep])
    if kind == "comparison":
        lab = lab.astype(np.float32)
    return SegmentFeedback(kind, segs, lab,
                           n_ranked=np.asarray([ranked[i] for i in keep]) if kind == "ranking"
                           else None, n_classes=n_classes)


def _cell_name(task: str, teacher: str, kind: str, seed: int) -> str:
    return f"{task.replace('/', '_')}_{teacher}_{kind}_seed{seed}"


def _watch_seconds(task: RewardTaskConfig, T: int) -> float:
    if task.seconds_per_step is not None:
        return task.seconds_per_step * T
    env = make_env(task.env_id, task.weights, task.env_kwargs, task.env_imports)
    dt = float(getattr(env.unwrapped, "dt", 0.05) or 0.05)
    env.close()
    return dt * T


def ladder(config: RewardLearningConfig, kind: str, seconds_per_answer: float
           ) -> list[tuple[str, float, int]]:
    """The (ladder, budget, answers) of one kind: every label budget, then every person-minute
    budget with floor(60 m / seconds per answer) answers (>= 1)."""
    out = [("labels", float(b), int(b)) for b in config.budgets]
    for m in config.person_minutes:
        n = int(math.floor(60.0 * m / seconds_per_answer))
        if n >= 1:
            out.append(("minutes", float(m), n))
    return out


def _fit_cell(data: dict[str, Any], task_index: int, teacher_preset: str, kind: str, seed: int,
              out_dir: str, pool_path: str, watch: float) -> list[dict[str, Any]]:
    import torch as th

    from agents.common.reward_models import RewardEnsemble
    from oracles import ScriptedTeacher

    config = RewardLearningConfig.model_validate(data)
    task = config.tasks[task_index]
    path = Path(out_dir) / "cells" / (_cell_name(task.env_id, teacher_preset, kind, seed)
                                      + ".json")
    if path.is_file():
        return json.loads(path.read_text())
    th.set_num_threads(config.torch_threads)
    start = time.perf_counter()
    with np.load(pool_path) as z:
        train = {k[6:]: z[k] for k in z.files if k.startswith("train_")}
        held = {k[8:]: z[k] for k in z.files if k.startswith("heldout_")}
    rows = _rows(train)
    scorer = _Scorer(held, transition_reward(task.env_id, task.weights, task.env_kwargs),
                     config.epic, config.pool.seed)
    per = query_seconds(kind, config.feedback_k, watch, config.times)
    steps = ladder(config, kind, per)
    kind_no = KINDS.index(kind)
    teacher = ScriptedTeacher(teacher_preset, rng=np.random.default_rng([seed, kind_no, 1]),
                              rating_range=None if task.rating_range is None
                              else (task.rating_range[0], task.rating_range[1]))
    margin = float(train["rewards"].sum(axis=1).mean())
    n_max = max(n for _, _, n in steps)
    idx, labels, ranked = _ask(teacher, kind, train, rows, n_max, config.feedback_k,
                               config.rating_classes, margin,
                               np.random.default_rng([seed, kind_no, 2]))
    r = config.reward
    results = []
    for which, budget, n in steps:
        fb = _feedback(kind, rows, idx[:n], labels[:n], ranked[:n], config.rating_classes)
        scores: dict[str, float] = dict.fromkeys(METRICS, math.nan)
        train_acc = math.nan
        if fb is not None:
            model = RewardEnsemble(rows.shape[-1], n_members=r.n_members,
                                   hidden_sizes=r.hidden, lr=r.lr, precision="float32",
                                   seed=seed)
            fit = model.train_feedback([fb], batch_size=r.batch_size, max_epochs=r.max_epochs,
                                       target_accuracy=r.target_accuracy,
                                       max_minibatches=r.max_minibatches)
            scores, train_acc = scorer(model), fit.accuracy
        results.append({"task": task.env_id, "teacher": teacher_preset, "kind": kind,
                        "ladder": which, "budget": budget, "seed": seed, "answers": n,
                        "labels": 0 if fb is None else len(fb), "person_seconds": per * n,
                        **scores, "train_accuracy": train_acc,
                        "seconds": time.perf_counter() - start})
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".partial")
    tmp.write_text(json.dumps(results))
    tmp.replace(path)  # a cell is whole or absent: a crashed run redoes only unfinished ones
    return results


# ---------------------------------------------------------------------------- statistics
def holm(pvalues: list[float]) -> list[float]:
    """Holm's step-down adjusted p-values (NaN stays NaN and is not counted).

    scipy.stats has Benjamini-Hochberg (``false_discovery_control``) but no Holm, which
    controls the family-wise error rate the paired tests need.
    """
    p = np.asarray(pvalues, dtype=float)
    out = np.full_like(p, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    m = len(ok)
    order = ok[np.argsort(p[ok], kind="stable")]
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out.tolist()


def paired_tests(rows: list[dict[str, Any]], config: RewardLearningConfig
                 ) -> list[dict[str, Any]]:
    """Each kind against comparisons, paired by seed, per (task, teacher, ladder, budget,
    metric): mean difference and its 95 % CI, paired t p, Holm's p over the metric's tests,
    the verdict (``better``/``worse``: told apart; ``equivalent``: TOST p < alpha within
    +-bound; ``undecided``; ``n < 3``) and the TOST p."""
    from scipy import stats

    cells: dict[tuple[Any, ...], dict[int, dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["task"], r["teacher"], r["ladder"], r["budget"], r["kind"]),
                         {})[r["seed"]] = r
    out: list[dict[str, Any]] = []
    for (task, teacher, which, budget, kind), mine in sorted(cells.items(),
                                                             key=lambda kv: str(kv[0])):
        if kind == "comparison":
            continue
        base = cells.get((task, teacher, which, budget, "comparison"), {})
        for metric in METRICS:
            seeds = [s for s in mine if s in base and np.isfinite(mine[s][metric])
                     and np.isfinite(base[s][metric])]
            d = np.array([mine[s][metric] - base[s][metric] for s in seeds])
            row = {"task": task, "teacher": teacher, "ladder": which, "budget": budget,
                   "metric": metric, "kind": kind, "n": len(d), "mean_diff": math.nan,
                   "ci_low": math.nan, "ci_high": math.nan, "p": math.nan,
                   "p_holm": math.nan, "verdict": "n < 3", "p_tost": math.nan}
            if len(d) >= 3:
                mean, half = (float(x) for x in mean_ci(d))
                row.update(mean_diff=mean, ci_low=mean - half, ci_high=mean + half)
                if np.ptp(d) == 0:
                    row["p"] = 1.0 if mean == 0 else 0.0
                else:
                    row["p"] = float(stats.ttest_rel(d, np.zeros_like(d)).pvalue)
                    bound = config.equivalence_bound
                    lo = stats.ttest_1samp(d, -bound, alternative="greater").pvalue
                    hi = stats.ttest_1samp(d, bound, alternative="less").pvalue
                    row["p_tost"] = float(max(lo, hi))
            out.append(row)
    for metric in METRICS:
        mine = [r for r in out if r["metric"] == metric]
        for r, ph in zip(mine, holm([r["p"] for r in mine]), strict=True):
            r["p_holm"] = ph
            if r["n"] < 3:
                continue
            good = r["mean_diff"] < 0 if metric == "epic" else r["mean_diff"] > 0
            if np.isfinite(ph) and ph < config.alpha:
                r["verdict"] = "better" if good else "worse"
            elif np.isfinite(r["p_tost"]) and r["p_tost"] < config.alpha:
                r["verdict"] = "equivalent"
            else:
                r["verdict"] = "undecided"
    return out


def _cell_rows(rows: list[dict[str, Any]]) -> dict[tuple[Any, ...], list[dict[str, Any]]]:
    cells: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["task"], r["teacher"], r["ladder"], r["budget"], r["kind"]),
                         []).append(r)
    return cells


def _fmt(values: list[float], digits: int = 3) -> str:
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if len(v) == 0:
        return "-"
    if len(v) < 3:
        return f"{v.mean():.{digits}f} (n = {len(v)} < 3: no CI)"
    m, h = (float(x) for x in mean_ci(v))
    return f"{m:.{digits}f} [{m - h:.{digits}f}, {m + h:.{digits}f}]"


def reward_learning_table(rows: list[dict[str, Any]], tests: list[dict[str, Any]],
                          test_metric: str = "spearman") -> str:
    """Markdown: per task, teacher, ladder, budget and kind: n, answers, person-minutes, mean
    [95 % CI] of every metric, and the verdict against comparisons on ``test_metric``."""
    verdict = {(t["task"], t["teacher"], t["ladder"], t["budget"], t["kind"]): t
               for t in tests if t["metric"] == test_metric}
    lines = ["| task | teacher | ladder | budget | kind | n | answers | person-min | "
             "pair accuracy | Spearman rho | EPIC | vs comparison (rho, Holm) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    cells = _cell_rows(rows)
    kinds = list(KINDS)
    for key in sorted(cells, key=lambda k: (k[0], k[1], k[2], float(k[3]), kinds.index(k[4]))):
        mine = cells[key]
        task, teacher, which, budget, kind = key
        t = verdict.get(key)
        v = "-" if t is None else (t["verdict"] if t["n"] < 3 or not np.isfinite(t["p_holm"])
                                   else f"{t['verdict']} (d {t['mean_diff']:+.3f}, "
                                        f"p {t['p_holm']:.2g})")
        b = f"{int(budget)}" if which == "labels" else f"{budget:g} min"
        lines.append(
            f"| {task} | {teacher} | {which} | {b} | {kind} | {len(mine)} | "
            f"{int(np.mean([r['answers'] for r in mine]))} | "
            f"{np.mean([r['person_seconds'] for r in mine]) / 60:.1f} | "
            f"{_fmt([r['pair_accuracy'] for r in mine])} | {_fmt([r['spearman'] for r in mine])}"
            f" | {_fmt([r['epic'] for r in mine])} | {v} |")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------- figure, summary
def _figure(rows: list[dict[str, Any]], path: Path, metric: str = "spearman") -> None:
    cells = _cell_rows(rows)
    panels = sorted({(k[0], k[1]) for k in cells})
    fig, axes = pyplot().subplots(len(panels), 2, figsize=(11, 3.4 * len(panels)),
                                  squeeze=False)
    for i, (task, teacher) in enumerate(panels):
        for j, which in enumerate(("labels", "minutes")):
            ax = axes[i, j]
            for kind in KINDS:
                pts = []
                for key, mine in cells.items():
                    if key[:3] == (task, teacher, which) and key[4] == kind:
                        v = np.asarray([r[metric] for r in mine], dtype=float)
                        v = v[np.isfinite(v)]
                        if len(v) == 0:
                            continue
                        x = (np.mean([r["answers"] for r in mine]) if which == "labels"
                             else np.mean([r["person_seconds"] for r in mine]) / 60)
                        m, h = mean_ci(v) if len(v) >= 3 else (v.mean(), np.nan)
                        pts.append((x, float(m), float(h)))
                if not pts:
                    continue
                x, m, h = (np.asarray(a) for a in zip(*sorted(pts), strict=True))
                line, = ax.plot(x, m, marker="o", label=kind)
                ok = np.isfinite(h)
                ax.fill_between(x[ok], (m - h)[ok], (m + h)[ok], alpha=0.2,
                                color=line.get_color())
            ax.set_xscale("log")
            ax.set_xlabel("answers" if which == "labels" else "modelled person-minutes")
            ax.set_ylabel(f"{metric} (held-out)\n{task}, {teacher}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, title="mean of n seeds; band = 95 % CI", title_fontsize=8)
    save_figure(fig, path, dpi=90)


def conclusions(rows: list[dict[str, Any]], tests: list[dict[str, Any]],
                metric: str = "spearman", bound: float = 0.05) -> list[str]:
    """One sentence per question (per task): which kind teaches most per label, which per
    person-minute, and whether the teacher's noise changes that (from the tests on
    ``metric``)."""
    lines = []
    cells = _cell_rows(rows)
    for task in sorted({r["task"] for r in rows}):
        for which, question in (("labels", "per label"), ("minutes", "per person-minute")):
            per_teacher = []
            for teacher in sorted({r["teacher"] for r in rows if r["task"] == task}):
                means: dict[str, float] = {}
                for kind in KINDS:
                    v = [r[metric] for k, mine in cells.items()
                         if k[:3] == (task, teacher, which) and k[4] == kind for r in mine
                         if np.isfinite(r[metric])]
                    if v:
                        means[kind] = float(np.mean(v))
                if not means:
                    continue
                best = max(means, key=means.get)  # type: ignore[arg-type]
                mine_t = [t for t in tests if t["task"] == task and t["teacher"] == teacher
                          and t["ladder"] == which and t["metric"] == metric]
                counts = {v: sum(t["verdict"] == v for t in mine_t)
                          for v in ("better", "worse", "equivalent", "undecided", "n < 3")}
                per_teacher.append(
                    f"{teacher}: {best} (mean rho over budgets {means[best]:.3f}; vs "
                    f"comparisons {counts['better']} cells better, {counts['worse']} worse, "
                    f"{counts['equivalent']} equivalent within +-{bound:g}, "
                    f"{counts['undecided']} undecided"
                    + (f", {counts['n < 3']} with n < 3" if counts["n < 3"] else "") + ")")
            if per_teacher:
                lines.append(f"- **{task}, {question}**: the kind with the highest held-out "
                             f"{metric} is, per teacher, " + "; ".join(per_teacher) + ".")
    return lines


def run_reward_learning(config: RewardLearningConfig, out_dir: str | Path, verbose: int = 1
                        ) -> Path:
    """Make (or load) every task's pools, fit every cell, write the run folder; returns it."""
    out = start_run_folder(out_dir, config)
    data = config.model_dump(mode="json")
    cache = Path(config.cache_dir) if config.cache_dir else out / "pools"
    start = time.perf_counter()
    pools, watch = [], []
    for task in config.tasks:
        pools.append(str(load_pool(cache, task.env_id, task.behaviours, config.pool,
                                   weights=task.weights, env_kwargs=task.env_kwargs,
                                   env_imports=task.env_imports)[2]))
        watch.append(_watch_seconds(task, config.pool.segment_len))
    # seeds outermost: a run stopped early holds whole seeds of every cell
    jobs = [(data, ti, teacher, kind, seed, str(out), pools[ti], watch[ti])
            for seed in config.seeds for ti in range(len(config.tasks))
            for teacher in config.teachers for kind in config.kinds]
    results = map_runs(_fit_cell, jobs, config.workers,
                       progress="cells" if verbose >= 1 else None)
    rows = [r for cell in results for r in cell]
    write_csv(out / "metrics.csv", rows, FIELDS)
    tests = paired_tests(rows, config)
    write_csv(out / "tests.csv", tests, TEST_FIELDS)
    table = reward_learning_table(rows, tests)
    (out / "table.md").write_text(table)
    _figure(rows, out / "reward_quality.png")
    wall = time.perf_counter() - start
    lines = [
        "# Reward learning: held-out reward quality per label and per person-minute", "",
        f"- tasks {[t.env_id for t in config.tasks]}; teachers {config.teachers}; kinds "
        f"{config.kinds}; budgets {config.budgets} answers and {config.person_minutes} "
        f"person-minutes; seeds {config.seeds[0]}..{config.seeds[-1]} (n = {len(config.seeds)})",
        f"- pools: {config.pool.segments_per_behaviour} training and "
        f"{config.pool.heldout_per_behaviour} held-out segments of "
        f"{config.pool.segment_len} steps per behaviour: " + "; ".join(
            f"{t.env_id}: {', '.join(b.name for b in t.behaviours)}" for t in config.tasks),
        f"- tests: paired t against comparisons, Holm over each metric's "
        f"{sum(t['metric'] == 'spearman' for t in tests)} tests, alpha {config.alpha}; TOST "
        f"bound +-{config.equivalence_bound} where no difference",
        f"- wall time of this call {wall:.0f} s (cells done earlier are read back)", "",
        "## Conclusions", "", *conclusions(rows, tests, bound=config.equivalence_bound), "",
        "## Table", "", table, "",
        "Files: `config.yaml`, `metrics.csv`, `tests.csv`, `table.md`, `reward_quality.png`, "
        "`summary.md`, `cells/`.", ""]
    write_summary(out / "summary.md", lines)
    if verbose >= 1:
        print(f"reward learning: results in {out}")
    return out


def _run_config(config: RewardLearningConfig, out_dir: Path, verbose: int) -> Path:
    return run_reward_learning(config, out_dir, verbose=verbose)


register_experiment(
    "reward_learning", RewardLearningConfig, _run_config,
    "reward quality (held-out pair accuracy, Spearman, EPIC) of every feedback kind and teacher",
    resumable=True, metrics=METRICS,
)
