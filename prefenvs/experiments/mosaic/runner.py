"""The ``mosaic_ablation`` experiment kind: the paper's four conditions on several tasks.

Conditions, as the paper's Table I defines them (Sec. V): ``preference`` (single-preference
PEBBLE, the rational scripted teacher on the hidden utility w·r), ``mosaic_no_highlights``
(per-objective ensembles and labels, no highlight term), ``mosaic`` (with the highlight term,
"reward regularization") and ``weighted_mosaic`` (with the weighted variance as the query
sampling). All MOSAIC conditions combine the objectives with Ω_w read from the teacher's text
(the paper's LLM_weights, here the offline vote); the two without "weighted" sample queries by
the *unweighted* ensemble variance (``query_sampling="variance"``). Two extra conditions, off
by default: ``weighted_mosaic_preference_variance`` (the older Σ_i w_i Var P_i query score) and
``mosaic_uniform_weights`` (Ω_w fixed to 1/k instead of the text's),
``weighted_mosaic_literal_variance`` (the paper's variance formula read literally, the spread of
the objective estimates) and ``weighted_mosaic_no_inheritance`` (unlabelled objectives dropped
instead of inheriting μ; with ``teacher.mention: reasons`` the inheritance ablation) and
``mosaic_oracle_weights`` (MOSAIC w/o highlights with Ω_w fixed to the true |w| / Σ|w|, the
teacher's weights in the objectives' goodness coordinates: a bound on what a better weight
estimate could add, not one of the paper's conditions). The MOSAIC conditions ask
:class:`oracles.MultiObjectiveTeacher` with the same hidden weights. Every (task, condition,
seed) trains in its own process; the evaluation runs the deterministic policy and sums the
objective vector of each episode.

``prefenvs run configs/mosaic_ablation.yaml --out DIR`` writes ``config.yaml``,
``labels.sqlite``, ``metrics.csv`` (long format: task, condition, seed, timestep, labels,
objective, value; objective ``total`` is the paper's Total, the plain sum of the per-objective
returns, ``weighted_total`` the hidden-weight sum w·R), ``table.md`` (final evaluation, mean ±
95 % CI over seeds), ``learning_curves.png`` (Total, mean and its 95 % CI band) and
``summary.md`` (with every MOSAIC run's learned Ω_w in words, Step D).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from oracles.errors import ConfigError
from prefenvs.experiments.common.learning import (
    learner_kwargs,
    mean_return,
    open_run,
    recording_teacher,
    run_learner,
)
from prefenvs.experiments.common.settings import PebbleSettings, SacSettings
from prefenvs.experiments.config import Seed, StrictModel, check_env_id
from prefenvs.experiments.plotting import band_note, mean_band
from prefenvs.experiments.runs import (
    map_runs,
    pyplot,
    save_figure,
    start_run_folder,
    write_csv,
    write_summary,
    write_text,
)
from prefenvs.experiments.stats import mean_ci, with_ci

__all__ = ["MosaicAblationConfig", "TaskConfig", "MultiObjectiveTeacherConfig",
           "run_mosaic_ablation", "CONDITIONS", "evaluation_rows", "evaluation_seed",
           "plot_seed_curves", "task_envs"]

Condition = Literal["preference", "mosaic_no_highlights", "mosaic", "weighted_mosaic",
                    "weighted_mosaic_preference_variance", "mosaic_uniform_weights",
                    "weighted_mosaic_literal_variance", "weighted_mosaic_no_inheritance",
                    "mosaic_oracle_weights"]
CONDITIONS: tuple[str, ...] = ("preference", "mosaic_no_highlights", "mosaic", "weighted_mosaic")
"""The paper's four conditions (Table I), the default."""
ORACLE_WEIGHTS = "oracle"
"""``CONDITION_SETTINGS``' stand-in for the true |w| / Σ|w| (a task's, so not a constant)."""
CONDITION_SETTINGS: dict[str, dict[str, Any]] = {
    "mosaic_no_highlights": {"use_highlights": False, "query_sampling": "variance"},
    "mosaic": {"use_highlights": True, "query_sampling": "variance"},
    "weighted_mosaic": {"use_highlights": True, "query_sampling": "weighted_variance"},
    "weighted_mosaic_preference_variance": {
        "use_highlights": True, "query_sampling": "weighted_preference_variance"},
    "mosaic_uniform_weights": {"use_highlights": True, "query_sampling": "variance",
                               "weights": "uniform"},
    "weighted_mosaic_literal_variance": {
        "use_highlights": True, "query_sampling": "literal_weighted_variance"},
    "weighted_mosaic_no_inheritance": {
        "use_highlights": True, "query_sampling": "weighted_variance", "inherit_mu": False},
    "mosaic_oracle_weights": {"use_highlights": False, "query_sampling": "variance",
                              "weights": ORACLE_WEIGHTS},
}
""":class:`agents.MOSAIC` arguments of each MOSAIC condition (``weights`` default "language";
:data:`ORACLE_WEIGHTS` stands for the task's |w| / Σ|w|, :func:`condition_settings`)."""


def condition_settings(condition: str, weights: Sequence[float]) -> dict[str, Any]:
    """:class:`agents.MOSAIC`'s arguments of a MOSAIC ``condition`` on a task of ``weights``.

    The text's Ω_w (``weights="language"``) unless the condition fixes it; the oracle's is
    |w| / Σ|w| (each objective's model measures goodness sign(w_i) r_i, so the true
    combination has the magnitudes as weights).
    """
    settings: dict[str, Any] = {"weights": "language", **CONDITION_SETTINGS[condition]}
    if settings["weights"] == ORACLE_WEIGHTS:
        w = np.abs(np.asarray(weights, dtype=float))
        settings["weights"] = (w / w.sum()).tolist()
    return settings


class TaskConfig(StrictModel):
    """One multi-objective task and the teacher's hidden weights on it."""

    env_id: str
    """A multi-objective id: ``prefenvs/SocialNav-v0``, ``prefenvs/MO-ButtonPress-v0``,
    ``mo-hopper-v5`` ..."""
    weights: list[float] = Field(min_length=1)
    """Hidden weights w, one per objective (negative: less is better)."""
    env_kwargs: dict[str, Any] = {}
    """Keyword arguments of ``gymnasium.make`` (e.g. ``max_episode_steps``)."""
    objectives: list[str] | None = None
    """Names of the vector reward's entries, in order, for the teacher's texts and the parser
    (any words: "fuel", "time_penalty"); None: the built-in names of the id, else the env's
    own ``objectives``, else "objective 1" ... "objective k"."""

    def objective_names(self, k: int) -> tuple[str, ...]:
        """The ``k`` objective names of this task (see ``objectives``)."""
        from agents.common.text import features_for_env

        if self.objectives is not None:
            return tuple(self.objectives)
        try:
            return features_for_env(self.env_id)
        except KeyError:  # an env that names none: numbered names the texts can still use
            return tuple(f"objective {i + 1}" for i in range(k))


class MultiObjectiveTeacherConfig(StrictModel):
    """The multi-objective scripted teacher (:class:`oracles.MultiObjectiveTeacher`)."""

    beta: float | None = Field(None, gt=0)
    highlight_len: int = Field(10, ge=1)
    highlight_fraction: float = Field(0.25, ge=0, le=1)
    max_reasons: int = Field(2, ge=1)
    mention: Literal["all", "reasons"] = "all"
    """Which objectives an answer labels: every weighted one, or only those its reasons name
    (``oracles.MultiObjectiveTeacher``'s ``mention``)."""


class MosaicSettings(StrictModel):
    """MOSAIC's own arguments, with :class:`agents.MOSAIC`'s defaults.

    ``tests/experiments/common/test_config_defaults.py`` keeps the defaults equal.
    """

    highlight_lambda: float = Field(0.9, ge=0, le=1)
    highlight_weight: float = Field(1.0, ge=0)
    highlight_len: int = Field(10, ge=1)
    inherit_mu: bool = True
    text_highlights: bool = True


class MosaicAblationConfig(StrictModel):
    """The ablation: tasks x conditions x seeds at one budget."""

    experiment: Literal["mosaic_ablation"] = "mosaic_ablation"
    tasks: list[TaskConfig] = Field(min_length=1)
    conditions: list[Condition] = list(CONDITIONS)
    seeds: list[Seed] = Field([0, 1, 2], min_length=1, max_length=1000)
    total_timesteps: int = Field(3000, ge=1)
    teacher: MultiObjectiveTeacherConfig = MultiObjectiveTeacherConfig()
    mosaic: MosaicSettings = MosaicSettings()
    pebble: PebbleSettings = PebbleSettings()
    sac: SacSettings = SacSettings()
    eval_freq: int = Field(1000, ge=1)
    eval_episodes: int = Field(3, ge=1)
    eval_episode_seeds: Literal["shared", "disjoint"] = "shared"
    """How the seeds' evaluation episodes are drawn (:func:`evaluation_seed`): "shared" (this
    kind's runs so far, consecutive seeds sharing episodes) or "disjoint" (``mosaic_policies``,
    whose tests pair seeds)."""
    workers: int | None = Field(None, ge=1)
    torch_threads: int = Field(1, ge=1)
    checkpoint_rounds: int = Field(1, ge=1)
    """Feedback rounds between checkpoints; a re-run into the same folder resumes each run
    from its last one (``prefenvs.experiments.checkpoints``)."""

    @model_validator(mode="after")
    def _check_tasks(self) -> MosaicAblationConfig:
        from agents.common.text.lexicon import FEATURE_SETS

        for i, task in enumerate(self.tasks):
            check_env_id(task.env_id)
            names = task.objectives or FEATURE_SETS.get(task.env_id)
            if names is not None and len(task.weights) != len(names):
                raise ValueError(
                    f"tasks.{i}.weights must have {len(names)} entries (objectives "
                    f"{list(names)}), got {len(task.weights)}"
                )
        return self


def check_mosaic_tasks(config: MosaicAblationConfig) -> None:
    """Raise ConfigError, before any run starts, for a task MOSAIC cannot train on.

    MOSAIC needs a vector reward of as many entries as ``weights`` (and ``objectives``) and
    a Box action space (its SAC).
    """
    import gymnasium as gym

    from prefenvs.experiments.env_checks import (
        check_box_actions,
        register_env_ids,
        reward_shape,
    )

    register_env_ids()
    for i, task in enumerate(config.tasks):
        env = gym.make(task.env_id, **{"disable_env_checker": True, **task.env_kwargs})
        try:
            shape = reward_shape(env)
            if len(shape) != 1:
                raise ConfigError(
                    f"tasks.{i}.env_id {task.env_id!r} has a scalar reward; MOSAIC needs a "
                    "vector reward (an env with a reward_space, e.g. the mo-* ids): use the "
                    "pebble kind for this env")
            if len(task.weights) != shape[0] or len(task.objective_names(shape[0])) != shape[0]:
                raise ConfigError(
                    f"tasks.{i}: env_id {task.env_id!r} has {shape[0]} objectives; weights has "
                    f"{len(task.weights)} and objectives "
                    f"{list(task.objective_names(shape[0]))}")
            check_box_actions(env, task.env_id, "MOSAIC")
        finally:
            env.close()


def evaluation_seed(seed: int, episodes: int, episode_seeds: str) -> int:
    """The reset seed of a run's first evaluation episode (the e-th is this + e).

    ``"shared"`` (the ablation's, kept so its committed runs reproduce): ``10_000 + seed``, so
    runs of consecutive seeds share all but one of their episodes; ``"disjoint"``:
    ``10_000 + seed * episodes``, so no two seeds meet the same episode (what a test paired by
    seed needs: independent pairs). Every condition and baseline of one seed meets the same
    episodes either way.
    """
    if episode_seeds == "shared":
        return 10_000 + seed
    if episode_seeds == "disjoint":
        return 10_000 + seed * episodes
    raise ValueError(f"episode_seeds must be 'shared' or 'disjoint', got {episode_seeds!r}")


def evaluation_rows(policy: Any, eval_env: Any, episodes: int, seed: int, w: np.ndarray,
                    features: tuple[str, ...], base: dict[str, Any],
                    episode_seeds: str = "shared") -> list[dict[str, Any]]:
    """One evaluation of ``policy`` as rows of ``objective``, ``value``: Total, w·R, each objective.

    Args:
        policy: ``policy(obs) -> action``.
        eval_env: a :func:`~prefenvs.envs.multi_objective.make_mosaic_env` env.
        episodes: episodes to average, the e-th reset with seed
            ``evaluation_seed(seed, episodes, episode_seeds) + e``.
        seed: the run's seed.
        w: the hidden weights, shape (k,).
        features: the k objective names.
        base: the columns every row repeats (task, condition, seed, timestep, labels).
        episode_seeds: ``"shared"`` or ``"disjoint"`` (:func:`evaluation_seed`).

    Returns:
        ``k + 2`` rows with ``objective`` "total" (the plain sum of the objective returns, the
        paper's Total), "weighted_total" (w·R) and each feature, and their ``value``.
    """
    R = mean_return(policy, eval_env, episodes, evaluation_seed(seed, episodes, episode_seeds),
                    lambda _, info: np.asarray(info["vector_reward"], dtype=float))
    rows = [{**base, "objective": "total", "value": float(R.sum())},
            {**base, "objective": "weighted_total", "value": float(w @ R)}]
    rows.extend({**base, "objective": f, "value": float(v)} for f, v in zip(features, R,
                                                                              strict=True))
    return rows


def task_envs(task: TaskConfig, seed: int) -> tuple[np.ndarray, tuple[str, ...], Any, Any]:
    """A run's hidden weights, objective names, training env and evaluation env.

    Returns:
        ``(w, features, env, eval_env)``: w of shape (k,), the k objective names, and two
        :func:`~prefenvs.envs.multi_objective.make_mosaic_env` envs, the first reset with
        ``seed``.
    """
    import prefenvs  # noqa: F401  (registers the ids)
    from prefenvs.envs.multi_objective import make_mosaic_env

    w = np.asarray(task.weights, dtype=float)
    env = make_mosaic_env(task.env_id, w, **task.env_kwargs)
    env.reset(seed=seed)
    eval_env = make_mosaic_env(task.env_id, w, **task.env_kwargs)
    return w, task.objective_names(len(w)), env, eval_env


def plot_seed_curves(ax: Any, rows: list[dict[str, Any]], label: str) -> int | None:
    """Plot ``rows`` (``seed``, ``timestep``, ``value``) as their mean over seeds with its CI band.

    Only the steps every seed reached are drawn. Returns the number of seeds, None (nothing
    drawn) for no rows.
    """
    steps = sorted({int(r["timestep"]) for r in rows})
    if not steps:
        return None
    seeds = sorted({int(r["seed"]) for r in rows})
    grid = np.full((len(seeds), len(steps)), np.nan)
    for r in rows:
        grid[seeds.index(int(r["seed"])), steps.index(int(r["timestep"]))] = r["value"]
    full = np.isfinite(grid).all(axis=0)  # steps every seed reached
    mean_band(ax, np.array(steps)[full], grid[:, full], label, marker=".")
    return len(seeds)


def _train_one(data: dict[str, Any], task_index: int, condition: str, seed: int,
               out_dir: str, verbose: int) -> dict[str, Any]:
    from stable_baselines3.common.callbacks import BaseCallback

    import prefenvs  # noqa: F401  (registers the ids)
    from agents.mosaic import MOSAIC
    from agents.pebble import PEBBLE
    from oracles import MultiObjectiveTeacher, ScriptedTeacher

    config = MosaicAblationConfig.model_validate(data)
    task = config.tasks[task_index]
    run_name = f"{task.env_id.replace('/', '_')}_{condition}_seed{seed}"
    checkpoint, finished = open_run(Path(out_dir) / "checkpoints" / run_name, config.torch_threads)
    if finished is not None:
        return finished
    w, features, env, eval_env = task_envs(task, seed)
    session = f"{task.env_id}/{condition}/seed-{seed}"
    if condition == "preference":
        teacher: Any = ScriptedTeacher("oracle", rng=seed)
    else:
        t = config.teacher
        teacher = MultiObjectiveTeacher(
            w, features, beta=t.beta, highlight_len=t.highlight_len,
            highlight_fraction=t.highlight_fraction, max_reasons=t.max_reasons,
            mention=t.mention, seed=seed,
        )
    recorder = recording_teacher(teacher, Path(out_dir) / "labels.sqlite", session)
    common = learner_kwargs(config.pebble.model_dump(), config.sac, seed, verbose)
    learner: Any = PEBBLE if condition == "preference" else MOSAIC

    def build() -> Any:
        if learner is PEBBLE:
            return PEBBLE("MlpPolicy", env, recorder, **common)
        settings = {**config.mosaic.model_dump(), **condition_settings(condition, w)}
        return MOSAIC("MlpPolicy", env, recorder, features=features, **settings, **common)

    def evaluate(model: Any, rows: list[dict[str, Any]], step: int) -> None:
        rows.extend(evaluation_rows(
            lambda o: model.predict(o, deterministic=True)[0], eval_env,
            config.eval_episodes, seed, w, features,
            {"task": task.env_id, "condition": condition, "seed": seed, "timestep": step,
             "labels": model.labeled_feedback}, config.eval_episode_seeds))

    def evaluations(rows: list[dict[str, Any]]) -> list[Any]:
        class Evaluate(BaseCallback):
            def _on_step(self) -> bool:
                if self.num_timesteps % config.eval_freq == 0:
                    evaluate(self.model, rows, self.num_timesteps)
                return True

        return [Evaluate()]

    run = run_learner(checkpoint, learner, env, recorder, build,
                      total_timesteps=config.total_timesteps,
                      logs=Path(out_dir) / "logs" / run_name, verbose=verbose,
                      every_rounds=config.checkpoint_rounds, evaluations=evaluations,
                      device=config.sac.device)
    model, rows = run.model, run.rows
    if not rows or rows[-1]["timestep"] != config.total_timesteps:
        evaluate(model, rows, config.total_timesteps)
    weights = list(getattr(model, "omega", None) or [])
    explanation = model.explain() if isinstance(model, MOSAIC) else ""
    recorder.close()
    result = {"task": task.env_id, "condition": condition, "seed": seed, "rows": rows,
              "seconds": run.seconds, "labels": model.labeled_feedback, "omega": weights,
              "explanation": explanation, "reward_fits": list(model.reward_fits)}
    checkpoint.finish(result)
    return result


def ablation_table(rows: list[dict[str, Any]], config: MosaicAblationConfig) -> str:
    """Markdown table of the final evaluation: mean ± 95 % CI half-width over seeds.

    No CI below 3 seeds (:func:`~prefenvs.experiments.stats.with_ci`).
    One block per task; rows are conditions, columns the paper's Total (plain sum of the
    per-objective returns), the hidden-weight sum w·R (``weighted_total``) and each objective.
    """
    final = config.total_timesteps
    lines: list[str] = []
    for task in config.tasks:
        names = ["total", "weighted_total", *task.objective_names(len(task.weights))]
        lines += [f"### {task.env_id} (hidden weights {task.weights})", "",
                  "| condition | " + " | ".join(names) + " |",
                  "|---|" + "---|" * len(names)]
        for cond in config.conditions:
            cells = []
            for name in names:
                vals = [r["value"] for r in rows if r["task"] == task.env_id
                        and r["condition"] == cond and r["objective"] == name
                        and r["timestep"] == final]
                if vals:
                    m, half = mean_ci(np.asarray(vals, dtype=float))
                    cells.append(with_ci(float(m), float(half), len(vals), ".2f"))
                else:
                    cells.append("–")
            lines.append(f"| {cond} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def run_mosaic_ablation(config: MosaicAblationConfig, out_dir: str | Path,
                        verbose: int = 1) -> Path:
    """Train every (task, condition, seed) in parallel processes and write the run folder."""
    check_mosaic_tasks(config)
    out = start_run_folder(out_dir, config)
    data = config.model_dump(mode="json")
    jobs = [(data, t, c, s, str(out), verbose) for t in range(len(config.tasks))
            for c in config.conditions for s in config.seeds]
    start = time.perf_counter()
    results = map_runs(_train_one, jobs, config.workers,
                       progress="runs" if verbose >= 1 else None)
    wall = time.perf_counter() - start
    rows = [row for r in results for row in r["rows"]]
    write_csv(out / "metrics.csv", rows,
              ["task", "condition", "seed", "timestep", "labels", "objective", "value"])
    table = ablation_table(rows, config)
    write_text(out / "table.md", table)
    _write_curves(rows, config, out / "learning_curves.png")
    _write_summary(config, results, table, wall, out / "summary.md")
    if verbose >= 1:
        print(table)
        print(f"MOSAIC ablation ({len(jobs)} runs, {wall:.0f} s): done")
    return out


def _write_curves(rows: list[dict[str, Any]], config: MosaicAblationConfig, path: Path) -> None:
    n = len(config.tasks)
    fig, axes = pyplot().subplots(1, n, figsize=(4.5 * n, 3.8), squeeze=False)
    counts: list[int] = []
    for ax, task in zip(axes[0], config.tasks, strict=True):
        for cond in config.conditions:
            mine = [r for r in rows if r["task"] == task.env_id and r["condition"] == cond
                    and r["objective"] == "total"]
            n = plot_seed_curves(ax, mine, cond)
            if n is not None:
                counts.append(n)
        ax.set_title(task.env_id, fontsize=9)
        ax.set_xlabel("env steps")
        ax.set_ylabel("Total: sum of objective returns")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8, title=band_note(counts or [0]), title_fontsize=8)
    save_figure(fig, path, dpi=100)


def _write_summary(config: MosaicAblationConfig, results: list[dict], table: str,
                   wall: float, path: Path) -> None:
    p = config.pebble
    lines = [
        "# MOSAIC ablation", "",
        f"- budget: {config.total_timesteps} env steps per run ({config.sac.learning_starts} "
        f"random, {p.unsup_steps} pre-training), at most {p.max_feedback} queries "
        f"({p.reward_batch} per round every {p.num_interact} steps), segments of "
        f"{p.segment_len} steps; SAC {config.sac.net_arch}, reward nets {p.reward_hidden}",
        f"- seeds {config.seeds}; evaluation: {config.eval_episodes} deterministic episodes "
        f"every {config.eval_freq} steps; {len(results)} runs in {wall:.0f} s wall time",
        "- Total = the plain sum of the per-objective returns (the paper's); weighted_total = "
        "the hidden-weight sum w·R", "",
        "## Final evaluation (mean ± 95 % CI over seeds)", "", table,
        "## Learned Ω_w and their explanation (Step D), every MOSAIC run", "",
    ]
    for r in results:
        if r["condition"] != "preference":
            lines.append(f"- {r['task']} {r['condition']} seed {r['seed']}: Ω_w = "
                         f"{np.round(r['omega'], 3).tolist()}. {r['explanation']}")
    lines += ["", "Files: `config.yaml`, `labels.sqlite`, `metrics.csv`, `table.md`, "
              "`learning_curves.png`, `summary.md`.", ""]
    write_summary(path, lines)
