"""What every learning run shares: one recipe, its SB3 logger, the evaluation of its policy.

:func:`open_run` and :func:`run_learner` are the recipe of the ``pebble``, ``mosaic_ablation``
and ``feedback_kinds`` runs: a finished run's result as it is; else resume from the last
checkpoint or build the learner, log into ``logs/<run>`` (a resumed run into
``resumed-at-<step>`` below it), learn the remaining steps while checkpointing, and time it.
The kind passes in what is its own: the learner class, its env, its (recording) teacher, how to
build it, and its evaluation callbacks. :func:`mean_return` evaluates a policy on seeded
episodes; :func:`evaluate_with_success` is SB3's ``evaluate_policy`` with Meta-world's success
flag.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from prefenvs.experiments.checkpoints import (
    LearningCheckpoint,
    checkpoint_callback,
    start_or_resume,
    step_checkpoint_callback,
)

__all__ = ["LearnerRun", "evaluate_with_success", "learner_kwargs", "make_sac", "mean_return",
           "open_run", "recording_teacher", "run_learner", "run_logger"]


@dataclass
class LearnerRun:
    """What :func:`run_learner` trained."""

    model: Any
    """The learner, resumed or new, after ``learn``."""
    rows: list[dict[str, Any]]
    """The evaluation rows: those saved with the checkpoint it resumed from, then the ones its
    evaluation callbacks appended."""
    seconds: float
    """Wall time of ``learn`` alone [s] (0 when nothing was left to learn)."""


def open_run(folder: Path, torch_threads: int) -> tuple[LearningCheckpoint, dict[str, Any] | None]:
    """A learning run's checkpoints in ``folder`` and its result if it finished (then return it).

    A run still to go gets ``torch_threads`` torch threads (1 is fastest for the small networks
    of these runs on shared cores).
    """
    checkpoint = LearningCheckpoint(folder)
    finished = checkpoint.result()
    if finished is None:
        import torch as th

        th.set_num_threads(torch_threads)
    return checkpoint, finished


def run_learner(checkpoint: LearningCheckpoint, cls: Any, env: Any, teacher: Any,
                build: Callable[[], Any], *, total_timesteps: int, logs: Path, verbose: int,
                every_rounds: int | None = None, every_steps: int | None = None,
                evaluations: Callable[[list[dict[str, Any]]], list[Any]] | None = None,
                envs: Sequence[Any] = (), **load_kwargs: Any) -> LearnerRun:
    """Resume or build a learner, then learn up to ``total_timesteps`` env steps, checkpointing.

    The random draws are those of the kinds' own code before this recipe was shared: resume
    (:func:`~prefenvs.experiments.checkpoints.start_or_resume`), logger, ``learn``.

    Args:
        checkpoint: the run's checkpoints.
        cls: the learner class, for ``cls.load`` (PEBBLE, MOSAIC, PrefPPO, FastSAC).
        env: the training env (replaced by the checkpoint's own when resuming).
        teacher: the recording teacher (``reuse_answers=True``), or None for a learner that
            asks nobody.
        build: ``build() -> model``, called for a new run.
        total_timesteps: env steps of the whole run (a resumed run learns the rest).
        logs: the run's log folder (``progress.csv``, TensorBoard).
        verbose: 0 silent, 2 also SB3's tables.
        every_rounds: checkpoint after every this many feedback rounds; or
        every_steps: checkpoint every this many env steps (a learner without rounds).
        evaluations: ``evaluations(rows) -> callbacks`` that append evaluation rows to
            ``rows``, which are saved with every checkpoint; None: none, and the checkpoints
            hold no rows.
        envs: other envs whose random generators the checkpoints keep (evaluation envs).
        **load_kwargs: passed to ``cls.load`` (e.g. ``device``).

    Returns:
        The model, its evaluation rows and the seconds ``learn`` took.

    Raises:
        ValueError: unless exactly one of ``every_rounds`` and ``every_steps`` is given.
    """
    if (every_rounds is None) == (every_steps is None):
        raise ValueError(f"give one of every_rounds and every_steps, got every_rounds="
                         f"{every_rounds} and every_steps={every_steps}")
    model, state = start_or_resume(checkpoint, cls, env, teacher, build, envs=envs,
                                   **load_kwargs)
    rows: list[dict[str, Any]] = state.get("rows", [])
    if model.num_timesteps:
        logs = logs / f"resumed-at-{model.num_timesteps}"
    model.set_logger(run_logger(logs, verbose))
    start = time.perf_counter()
    remaining = total_timesteps - model.num_timesteps
    if remaining > 0:
        saved = (lambda: {"rows": rows}) if evaluations is not None else (lambda: {})
        if every_steps is not None:
            saving = step_checkpoint_callback(checkpoint, every_steps, saved, teacher, envs)
        else:
            saving = checkpoint_callback(checkpoint, every_rounds, saved, teacher, envs)
        callbacks = [*(evaluations(rows) if evaluations is not None else []), saving]
        model.learn(remaining, callback=callbacks, reset_num_timesteps=model.num_timesteps == 0)
    return LearnerRun(model, rows, time.perf_counter() - start)


def recording_teacher(teacher: Any, store: Path, session: str) -> Any:
    """``teacher`` recorded into ``store`` under ``session``, answering again what it answered.

    A :class:`oracles.RecordingTeacher` with ``reuse_answers=True``, so that a resumed run
    asks nobody a query twice.
    """
    from oracles import RecordingTeacher
    from prefenvs.experiments.runs import check_store_path

    return RecordingTeacher(teacher, check_store_path(store), session=session,
                            reuse_answers=True)


def learner_kwargs(feedback: dict[str, Any], sac: Any, seed: int, verbose: int
                   ) -> dict[str, Any]:
    """Keyword arguments of a SAC-based preference learner (PEBBLE, MOSAIC).

    Args:
        feedback: the learner's own arguments (a ``pebble`` section, possibly with a budget).
        sac: the run's :class:`~prefenvs.experiments.common.settings.SacSettings`.
        seed: the run's seed.
        verbose: the run's verbosity (the learner gets one less).
    """
    settings = sac.model_dump()
    net_arch = settings.pop("net_arch")
    return dict(**feedback, **settings, policy_kwargs={"net_arch": net_arch}, seed=seed,
                verbose=max(0, verbose - 1))


def make_sac(env: Any, sac: Any, seed: int, verbose: int) -> Any:
    """SAC on the true reward (:class:`agents.common.fast_sac.FastSAC`) with a run's settings.

    Args:
        env: the training env.
        sac: the run's :class:`~prefenvs.experiments.common.settings.SacSettings`.
        seed: the run's seed.
        verbose: SB3's ``verbose``.
    """
    from agents.common.fast_sac import FastSAC

    settings = sac.model_dump()
    net_arch = settings.pop("net_arch")
    core, precision = settings.pop("sac_core"), settings.pop("sac_precision")
    return FastSAC("MlpPolicy", env, core=core, precision=precision, **settings,
                   policy_kwargs={"net_arch": net_arch}, seed=seed, verbose=verbose)


def mean_return(policy: Callable[[Any], Any], env: Any, episodes: int, seed: int,
                per_step: Callable[[Any, dict[str, Any]], Any] | None = None) -> Any:
    """Mean return of ``episodes`` episodes, the e-th reset with ``seed + e``.

    Args:
        policy: ``policy(obs) -> action``.
        env: a gymnasium env.
        episodes: how many episodes.
        seed: the first episode's reset seed.
        per_step: ``per_step(reward, info)``, what a step adds to the return; None: the
            scalar ``reward``. MOSAIC's evaluation sums ``info["vector_reward"]``.

    Returns:
        The mean over episodes: a float for scalar steps, an array of shape (k,) for vectors.
    """
    totals = []
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        total, done = 0.0, False
        while not done:
            obs, reward, term, trunc, info = env.step(policy(obs))
            total = total + (float(reward) if per_step is None else per_step(reward, info))
            done = term or trunc
        totals.append(total)
    return np.mean(totals, axis=0)


def run_logger(folder: Path, verbose: int = 0):
    """SB3 logger of a learning run: ``progress.csv`` and TensorBoard events in ``folder``.

    ``tensorboard --logdir RUN_DIR/logs`` (or a sweep folder) shows every run while it
    learns; ``verbose >= 2`` also prints SB3's tables. The folder and ``progress.csv`` are
    made following no link (:mod:`prefenvs.experiments.runs`); the TensorBoard event file, a
    new name of the time, host and pid, is opened by TensorBoard itself.
    """
    from stable_baselines3.common.logger import (
        CSVOutputFormat,
        HumanOutputFormat,
        Logger,
        TensorBoardOutputFormat,
    )

    from prefenvs.experiments.runs import make_folder, open_stream

    class SafeCSV(CSVOutputFormat):  # SB3's, on a file opened following no link
        def __init__(self, path: Path) -> None:
            super().__init__(os.devnull)
            self.file.close()
            self.file = open_stream(path, "w+")

    folder = make_folder(folder)  # follows no link below the run folder
    formats: list[Any] = [SafeCSV(Path(folder) / "progress.csv"),
                          TensorBoardOutputFormat(str(folder))]
    if verbose >= 2:
        formats.append(HumanOutputFormat(sys.stdout))
    return Logger(folder=str(folder), output_formats=formats)


def evaluate_with_success(model: Any, env: Any, episodes: int) -> tuple[float, float]:
    """Mean return and success rate of ``episodes`` deterministic episodes.

    An episode succeeds when any step's ``info["success"]`` is true (Meta-world's flag); the
    rate is NaN for an env that never reports one. SB3's ``evaluate_policy`` runs the episodes.
    """
    from stable_baselines3.common.evaluation import evaluate_policy

    flags: list[bool] = []
    state = {"now": False, "reported": False}

    def track(local: dict[str, Any], _globals: dict[str, Any]) -> None:
        info = local["info"]
        if "success" in info:
            state["reported"] = True
            state["now"] = state["now"] or bool(info["success"])
        if local["done"]:
            flags.append(state["now"])
            state["now"] = False

    mean, _ = evaluate_policy(model, env, n_eval_episodes=episodes, callback=track)
    rate = float(np.mean(flags)) if state["reported"] and flags else float("nan")
    return float(mean), rate
