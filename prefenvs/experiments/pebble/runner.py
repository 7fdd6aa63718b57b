"""The ``pebble`` experiment kind: PEBBLE with a scripted teacher on a gymnasium task.

``prefenvs run configs/pebble_pendulum.yaml --out DIR`` trains one PEBBLE per seed (in parallel
processes) and writes ``config.yaml``, ``labels.sqlite`` (every query and answer, one session per
seed), ``metrics.csv`` (true evaluation return, and success rate where the env reports
``info["success"]`` as Meta-world does, against steps and labels), ``model_seed<S>.zip``,
``learning_curve.png`` and ``summary.md`` (with ``max_feedback`` against the queries asked and
answered; a config whose env steps hold too few feedback rounds for it warns when it loads,
:class:`oracles.errors.FeedbackBudgetWarning`) into DIR. With ``sac_baseline: true`` the same SAC
(networks, batch, steps, core) is also trained on the true reward per seed
(``sac_seed<S>.zip``), the curve PEBBLE is read against. With ``learner: prefppo`` the
learner is :class:`agents.PrefPPO` (discrete or continuous actions, ``ppo.n_envs`` envs per
rollout) and ``sac_baseline`` trains the same PPO on the true reward (``ppo_seed<S>.zip``).

A re-run into the same DIR resumes: finished seeds are taken as they are, the others continue
from their last checkpoint (``checkpoints/seed<S>``, written after every feedback round) and
ask again what they asked after it, answered from ``labels.sqlite``, so that the teacher is
never asked a query twice and the run ends as an uninterrupted one ends
(:mod:`prefenvs.experiments.checkpoints`).
``prefenvs run --fresh`` starts over and keeps the old folder as ``DIR.attempt-<n>``.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from oracles.errors import FeedbackBudgetWarning
from prefenvs.experiments.checkpoints import (
    LearningCheckpoint,
)
from prefenvs.experiments.common.learning import (
    evaluate_with_success,
    learner_kwargs,
    make_sac,
    open_run,
    recording_teacher,
    run_learner,
    run_logger,
)
from prefenvs.experiments.common.prefppo_runs import prefppo_builder, train_ppo_baseline
from prefenvs.experiments.common.settings import (
    PebbleSettings,
    PpoSettings,
    SacSettings,
    ScriptedTeacherConfig,
)
from prefenvs.experiments.config import Seed, StrictModel, check_env_id
from prefenvs.experiments.guards import RoundSchedule, warn_short_budget
from prefenvs.experiments.plotting import band_note, integer_ticks, mean_band
from prefenvs.experiments.runs import (
    map_runs,
    pyplot,
    save_figure,
    save_model,
    start_run_folder,
    write_csv,
    write_summary,
)

__all__ = ["PebbleConfig", "ScriptedTeacherConfig", "PebbleSettings", "SacSettings", "run_pebble"]


class PebbleConfig(StrictModel):
    """A PEBBLE (or PrefPPO) run: task, teacher, budgets, seeds."""

    experiment: Literal["pebble"] = "pebble"
    learner: Literal["pebble", "prefppo"] = "pebble"
    """``pebble`` (:class:`agents.PEBBLE`, settings ``pebble`` and ``sac``) or ``prefppo``
    (:class:`agents.PrefPPO`, settings ``pebble`` and ``ppo``; ``sac_baseline`` then trains
    the same PPO on the true reward)."""
    eval_env_id: str | None = None
    """The gymnasium id evaluations (and the true-reward baseline) run on; None: ``env_id``
    (e.g. learn on ``prefenvs/CartPoleAbsorbing-v0``, evaluate on ``CartPole-v1``)."""
    ppo: PpoSettings = PpoSettings()
    env_id: str = "Pendulum-v1"
    """A gymnasium id (``prefenvs/...`` ids are registered by importing prefenvs)."""
    env_kwargs: dict[str, Any] = {}
    """Keyword arguments of ``gymnasium.make``."""
    env_imports: list[str] = []
    """Modules to import first so that their ids are registered (e.g. ``metaworld``)."""
    reward_weights: list[float] | None = None
    """For an env with a vector reward (``mo-*`` ids): the weights w of the scalar reward w·r
    the teacher and the evaluation use; None = all ones (the objectives' sum). Must be unset
    for a scalar-reward env (see :mod:`prefenvs.experiments.env_checks`)."""
    total_timesteps: int = Field(20_000, ge=1)
    seeds: list[Seed] = Field([0], min_length=1, max_length=1000)
    teacher: ScriptedTeacherConfig = ScriptedTeacherConfig()
    pebble: PebbleSettings = PebbleSettings()
    sac: SacSettings = SacSettings()
    eval_freq: int = Field(1000, ge=1)
    """Env steps between evaluations on the true reward, which are also written to the logs
    (``logs/seed<S>``: ``progress.csv`` and TensorBoard) with SB3's other keys, besides SB3's
    own writes at the end of every ``log_interval``-th episode."""
    eval_episodes: int = Field(5, ge=1)
    workers: int | None = Field(None, ge=1)
    """Parallel processes; None uses min(#seeds, #cores)."""
    torch_threads: int = Field(1, ge=1)
    """Torch threads per process (1 is fastest for these small networks on shared cores)."""
    checkpoint_rounds: int = Field(1, ge=1)
    """Feedback rounds between checkpoints (model, replay buffer, env, random states,
    evaluations so far), from which a re-run into the same folder resumes; the queries asked
    again after the last checkpoint are answered from ``labels.sqlite``, so none is asked
    twice."""
    sac_baseline: bool = False
    """Also train SAC on the true reward for every seed (the same SAC settings and steps;
    checkpointed every ``pebble.num_interact`` steps)."""

    @model_validator(mode="after")
    def _known_env(self) -> PebbleConfig:
        check_env_id(self.env_id, self.env_imports)
        if self.eval_env_id is not None:
            check_env_id(self.eval_env_id, self.env_imports)
        p = self.pebble
        warn_short_budget(
            f"pebble: kind 'comparison' at max_feedback {p.max_feedback} (reward_batch "
            f"{p.reward_batch}, learner {self.learner})", p.max_feedback, p.reward_batch,
            self.total_timesteps, self.round_schedule())
        return self

    def round_schedule(self) -> RoundSchedule:
        """When the learner (``learner``) holds feedback rounds, at the earliest."""
        return RoundSchedule.for_learner(self.learner, self.pebble, self.sac, self.ppo)


def _make_env(config: PebbleConfig, seed: int, env_id: str | None = None):
    from prefenvs.experiments.env_checks import make_scalar_env, register_env_ids

    register_env_ids(config.env_imports)
    env = make_scalar_env(env_id or config.env_id, config.env_kwargs, config.reward_weights)
    env.reset(seed=seed)
    return env


def check_pebble_env(config: PebbleConfig) -> None:
    """Raise ConfigError, before any run starts, if PEBBLE cannot train on the config's env."""
    from prefenvs.experiments.env_checks import check_box_actions

    env = _make_env(config, 0)  # also checks reward_weights against the reward's shape
    try:
        if config.learner == "pebble":
            check_box_actions(env, config.env_id, alternative=(
                "; for discrete actions use learner: prefppo (PPO underneath)"))
    finally:
        env.close()


def _train_one(config_data: dict[str, Any], seed: int, out_dir: str, verbose: int,
               learner: str = "pebble") -> dict:
    """Train (or resume, or return the finished result of) the run of one seed.

    ``learner`` is ``"pebble"`` or ``"sac"`` (the true-reward baseline).
    """
    from stable_baselines3.common.monitor import Monitor

    with warnings.catch_warnings():  # the budget warning was given when the config loaded
        warnings.simplefilter("ignore", FeedbackBudgetWarning)
        config = PebbleConfig.model_validate(config_data)
    out = Path(out_dir)
    name = f"seed{seed}" if learner == "pebble" else f"sac-seed{seed}"
    checkpoint, finished = open_run(out / "checkpoints" / name, config.torch_threads)
    if finished is not None:
        return finished
    env = _make_env(config, seed)
    eval_env = Monitor(_make_env(config, seed + 10_000, config.eval_env_id))
    if learner == "sac" and config.learner == "prefppo":
        return _train_ppo(config, seed, out, verbose, checkpoint, eval_env)
    if learner == "sac":
        from agents.common.fast_sac import FastSAC

        cls: Any = FastSAC
        recorder = None
        build = lambda: make_sac(env, config.sac, seed, max(0, verbose - 1))  # noqa: E731
        every = {"every_steps": config.pebble.num_interact}
    else:
        from agents.pebble import PEBBLE

        recorder = recording_teacher(config.teacher.make(seed), out / "labels.sqlite",
                                     f"seed-{seed}")
        cls = PEBBLE
        kwargs = learner_kwargs(config.pebble.model_dump(), config.sac, seed, verbose)
        build = lambda: PEBBLE("MlpPolicy", env, recorder, **kwargs)  # noqa: E731
        if config.learner == "prefppo":
            cls, env, build = prefppo_builder(config.ppo, config.pebble.model_dump(),
                                              lambda: _make_env(config, seed), recorder, seed,
                                              verbose, config.sac.device)
        every = {"every_rounds": config.checkpoint_rounds}
    which = "sac" if learner == "sac" else config.learner
    run = run_learner(
        checkpoint, cls, env, recorder, build, total_timesteps=config.total_timesteps,
        logs=out / "logs" / name, verbose=verbose, envs=[eval_env], device=config.sac.device,
        evaluations=lambda rows: [_evaluation_callback(config, seed, which, eval_env, rows)],
        **every)
    model = run.model
    model.logger.dump(model.num_timesteps)  # last values, even when shorter than log_interval
    if recorder is None:
        save_model(model, out / f"sac_seed{seed}.zip")
        result = {"seed": seed, "learner": "sac", "rows": run.rows, "seconds": run.seconds,
                  "feedback": 0, "labeled_feedback": 0, "reward_dtype": "true reward"}
    else:
        save_model(model, out / f"model_seed{seed}.zip")
        recorder.close()
        assert model.reward_model is not None
        result = {"seed": seed, "learner": config.learner, "rows": run.rows,
                  "seconds": run.seconds, "feedback": model.feedback,
                  "labeled_feedback": model.labeled_feedback,
                  "reward_dtype": str(model.reward_model.train_dtype)}
    checkpoint.finish(result)
    return result


def _evaluation_callback(config: PebbleConfig, seed: int, learner: str, eval_env: Any,
                         rows: list[dict[str, Any]]) -> Any:
    """A callback that evaluates on the true reward every ``eval_freq`` steps.

    Each evaluation is appended to ``rows`` and recorded in SB3's logger.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % config.eval_freq < self.training_env.num_envs:
                mean, success = evaluate_with_success(self.model, eval_env, config.eval_episodes)
                rows.append({
                    "seed": seed, "learner": learner, "timestep": self.num_timesteps,
                    "feedback": getattr(self.model, "feedback", 0),
                    "labeled_feedback": getattr(self.model, "labeled_feedback", 0),
                    "eval_return": mean, "success_rate": success,
                })
                self.model.logger.record("eval/mean_reward", mean)
                if np.isfinite(success):
                    self.model.logger.record("eval/success_rate", success)
                self.model.dump_logs()  # logs every eval_freq steps too, not only at episodes
            return True

    return Evaluate()


def _train_ppo(config: PebbleConfig, seed: int, out: Path, verbose: int,
               checkpoint: LearningCheckpoint, eval_env: Any) -> dict:
    """PPO on the true reward with PrefPPO's PPO settings (``sac_baseline`` of a PrefPPO run)."""
    rows: list[dict[str, Any]] = []
    model, seconds = train_ppo_baseline(
        config.ppo, lambda: _make_env(config, seed, config.eval_env_id), config.total_timesteps,
        seed, verbose, config.sac.device, logger=run_logger(out / "logs" / f"ppo-seed{seed}",
                                                            verbose),
        callback=_evaluation_callback(config, seed, "ppo", eval_env, rows))
    save_model(model, out / f"ppo_seed{seed}.zip")
    result = {"seed": seed, "learner": "ppo", "rows": rows, "seconds": seconds, "feedback": 0,
              "labeled_feedback": 0, "reward_dtype": "true reward"}
    checkpoint.finish(result)
    return result


def run_pebble(config: PebbleConfig, out_dir: str | Path, verbose: int = 1) -> Path:
    """Train one PEBBLE per seed and write the run folder; returns it.

    Args:
        config: the experiment config.
        out_dir: run folder (created).
        verbose: 0 silent, 1 where the results are, 2 also PEBBLE's rounds and SB3's tables.
    """
    check_pebble_env(config)
    out = start_run_folder(out_dir, config)
    data = config.model_dump(mode="json")
    learners = ["pebble", "sac"] if config.sac_baseline else ["pebble"]
    results = map_runs(_train_one, [(data, s, str(out), verbose, learner)
                                    for learner in learners for s in config.seeds],
                       config.workers, progress="runs" if verbose >= 1 else None)
    rows = [{"learner": r.get("learner", "pebble"), "success_rate": float("nan"), **row}
            for r in results for row in r["rows"]]
    write_csv(out / "metrics.csv", rows, ["learner", "seed", "timestep", "feedback",
                                          "labeled_feedback", "eval_return", "success_rate"])
    _write_figure(rows, out / "learning_curve.png")
    _write_summary(config, results, out / "summary.md")
    if verbose >= 1:
        print(f"PEBBLE on {config.env_id}, seeds {config.seeds}: done")
    return out


LEARNER_LABELS = {"pebble": "PEBBLE (scripted teacher)", "sac": "SAC (true reward)",
                  "prefppo": "PrefPPO (scripted teacher)", "ppo": "PPO (true reward)"}


def _write_figure(rows: list[dict[str, Any]], path: Path) -> None:
    """Plot the learning curves.

    Return (and success rate, where reported) against env steps, each learner's mean and its
    seeds; PEBBLE's return against labels.
    """
    has_success = any(np.isfinite(r["success_rate"]) for r in rows)
    panels = ["eval_return", *(["success_rate"] if has_success else []), "labels"]
    fig, axes = pyplot().subplots(1, len(panels), figsize=(5 * len(panels), 4))
    colours = {"pebble": "tab:blue", "sac": "tab:gray", "prefppo": "tab:blue", "ppo": "tab:gray"}
    for learner in [name for name in LEARNER_LABELS if any(r["learner"] == name for r in rows)]:
        mine = [r for r in rows if r["learner"] == learner]
        seeds = sorted({r["seed"] for r in mine})
        for ax, key in zip(axes, panels[:-1], strict=False):
            # seeds evaluated at the same steps: one row per seed, NaN where one is missing
            steps = sorted({r["timestep"] for r in mine})
            grid = np.full((len(seeds), len(steps)), np.nan)
            for r in mine:
                grid[seeds.index(r["seed"]), steps.index(r["timestep"])] = r[key]
            for row in grid:
                ax.plot(steps, row, color=colours[learner], alpha=0.3, lw=0.8)
            complete = grid[:, np.isfinite(grid).all(axis=0)]
            mean_band(ax, np.array(steps)[np.isfinite(grid).all(axis=0)], complete,
                      f"{LEARNER_LABELS[learner]}: {band_note(len(seeds))}",
                      color=colours[learner], lw=2)
        if learner in ("pebble", "prefppo"):
            for seed in seeds:
                curve = [r for r in mine if r["seed"] == seed]
                axes[-1].plot([r["labeled_feedback"] for r in curve],
                              [r["eval_return"] for r in curve], marker=".",
                              label=f"seed {seed}")
    names = {"eval_return": "true evaluation return (env reward)",
             "success_rate": "success rate (fraction of episodes)"}
    for ax, key in zip(axes, panels, strict=True):
        ax.set_xlabel("labels (answered queries)" if key == "labels" else "env steps")
        ax.set_ylabel(names.get(key, names["eval_return"]))
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        else:  # no evaluation yet (a run shorter than eval_freq)
            ax.text(0.5, 0.5, "no evaluation yet", ha="center", va="center",
                    transform=ax.transAxes, color="gray")
    integer_ticks(axes[-1])  # a count of labels
    axes[-1].set_title("PEBBLE: return against labels", fontsize=9)
    save_figure(fig, path, dpi=100)


def _budget_line(config: PebbleConfig, results: list[dict]) -> str:
    """The budget asked for against the queries asked and the answers given, over seeds.

    ``feedback`` counts the queries asked (skipped ones included), ``labeled_feedback`` the
    answers that were not skipped; the true-reward baselines ask none and are left out.
    """
    learned = [r for r in results if r.get("learner", "pebble") in ("pebble", "prefppo")]
    if not learned:
        return "- budget: no preference learner in these results"
    asked = [int(r["feedback"]) for r in learned]
    given = [int(r["labeled_feedback"]) for r in learned]
    want = config.pebble.max_feedback
    rounds = math.ceil(want / config.pebble.reward_batch)
    line = (f"- budget: {want} queries asked for ({rounds} rounds); asked {np.mean(asked):.1f} "
            f"(min {min(asked)}), answered {np.mean(given):.1f} (min {min(given)}) over "
            f"{len(learned)} seed{'s' if len(learned) != 1 else ''}")
    if min(asked) < want:
        fit = config.round_schedule().rounds_within(config.total_timesteps)
        line += (f": **short of the budget**, {config.total_timesteps} env steps hold at most "
                 f"{fit} rounds")
    return line


def _number(value: float, spec: str) -> str:
    """``value`` formatted, or "no evaluation yet" for NaN (a run shorter than eval_freq)."""
    return format(value, spec) if np.isfinite(value) else "no evaluation yet"


def _write_summary(config: PebbleConfig, results: list[dict], path: Path) -> None:
    lines = [
        f"# {LEARNER_LABELS[config.learner].split()[0]} on {config.env_id}",
        "",
        f"- teacher: scripted `{config.teacher.preset}`; query selection "
        f"`{config.pebble.query_selection}`; max feedback {config.pebble.max_feedback} "
        f"({config.pebble.reward_batch} per round every {config.pebble.num_interact} steps)",
        _budget_line(config, results),
        f"- {config.total_timesteps} env steps per seed; pre-training {config.pebble.unsup_steps} "
        f"steps after {config.sac.learning_starts} seed steps",
        f"- reward training in {', '.join(sorted({r['reward_dtype'] for r in results}))} "
        f"(reward_precision `{config.pebble.reward_precision}`)",
        "",
    ]
    # a task without success (no info["success"]) gets no success column
    has_success = any(np.isfinite(r["rows"][-1].get("success_rate", np.nan))
                      for r in results if r["rows"])
    lines += [
        "| learner | seed | final eval return | " + ("final success rate | " if has_success
                                                      else "") + "labels | queries | "
        "seconds | steps/s |",
        "|---" * (8 if has_success else 7) + "|",
    ]
    finals: dict[str, list[float]] = {}
    for r in results:
        last = r["rows"][-1] if r["rows"] else {}
        final = last.get("eval_return", float("nan"))
        success = last.get("success_rate", float("nan"))
        learner = r.get("learner", "pebble")
        finals.setdefault(learner, []).append(final)
        lines.append(
            f"| {learner} | {r['seed']} | {_number(final, '.1f')} | "
            + (f"{_number(success, '.2f')} | " if has_success else "")
            + f"{r['labeled_feedback']} | {r['feedback']} | {r['seconds']:.0f} | "
            f"{config.total_timesteps / max(r['seconds'], 1e-9):.1f} |"
        )
    lines.append("")
    lines += [f"Mean final return, {LEARNER_LABELS[k]}: "
              + (f"{np.mean(done):.1f}" if (done := [x for x in v if np.isfinite(x)])
                 else f"no evaluation yet (the first comes at env step {config.eval_freq})")
              for k, v in finals.items()]
    lines += ["", "Files: `config.yaml`, `labels.sqlite`, `metrics.csv`, `learning_curve.png`, "
              "`model_seed<S>.zip` (and `sac_seed<S>.zip`), `summary.md`.", ""]
    write_summary(path, lines)
