"""The ``feedback_kinds`` experiment: which kind of feedback teaches a reward fastest.

Every (task, kind, budget, seed) trains one learner with the same SAC, the same env-step
budget and the same B-Pref teacher (:class:`oracles.ScriptedTeacher`, one set of parameters
for every kind; see :mod:`oracles.simulated.scripted`):

- ``comparison``, ``rating``, ``choice``, ``ranking``: :class:`agents.PEBBLE` with that
  ``feedback_kind`` (``feedback_k`` segments per choice or ranking, ``rating_classes`` stars);
- ``text`` (multi-objective tasks only): :class:`agents.MOSAIC` asking
  :class:`oracles.MultiObjectiveTeacher` (text, per-objective labels and highlights) with the
  hidden weights that also make the scalar reward the other kinds' teacher sees;
- ``sac`` (the normalization, not a feedback kind): SAC on the true reward.

The budgets are query counts, asked in ``rounds`` rounds (``reward_batch = ceil(budget /
rounds)``, the last round the rest), so every budget spreads its queries over the same env
steps. A second ladder, ``minutes``, gives every kind the answers that fill that many modelled
person-minutes (:func:`answers_for_minutes`), so the kinds also meet at equal person-time;
its tests pair the kinds at the same minutes. The final evaluation
return (deterministic policy, true scalar reward) is normalized per task as
(R - R_random) / (R_sac - R_random), with R_sac the mean over seeds of SAC's and R_random of
uniform random actions' returns on the same evaluation episodes; a task with a known best
return (``max_return``, e.g. CartPole's 500) is normalized against it instead, and trains no
baseline. A normalizer that does not beat random by ``normalizer_margin``
(:class:`prefenvs.experiments.guards.Normalizer`) gives NaN, and ``summary.md`` says so; the
summary also gives each run's budget against the queries asked and answered, and a config
whose env steps hold too few feedback rounds for a budget warns when it loads
(:class:`oracles.errors.FeedbackBudgetWarning`). Person-seconds are modelled
per answer (:class:`KindTimes`); when people label (teacher ids ``human:...`` in
``labels.sqlite``) the summary also gives their measured median seconds per answer of each
kind (:func:`measured_seconds`).

``prefenvs run configs/feedback_kinds.yaml --out DIR`` writes ``config.yaml``,
``labels.sqlite``, ``metrics.csv`` (one row per run), ``tests.csv`` and ``table.md`` (per task,
kind and rung: n, mean normalized return with its 95 % CI, person-seconds; each kind against
comparisons at the same rung, paired by seed: the difference with its CI, paired t with
Holm's correction, TOST within ``equivalence_bound``), ``normalized_return.png`` (against
queries and against person-seconds) and ``summary.md``. A re-run into DIR resumes: finished
runs are kept, the others continue from their last checkpoint and ask again what they asked
since, answered from ``labels.sqlite``, so that no query is asked twice
(:mod:`prefenvs.experiments.checkpoints`).
"""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from oracles.errors import FeedbackBudgetWarning
from prefenvs.experiments.common.learning import (
    learner_kwargs,
    make_sac,
    mean_return,
    open_run,
    recording_teacher,
    run_learner,
    run_logger,
)
from prefenvs.experiments.common.person_time import (
    KindTimes,
    answers_for_minutes,
    measured_seconds,
    query_seconds,
)
from prefenvs.experiments.common.prefppo_runs import prefppo_builder, train_ppo_baseline
from prefenvs.experiments.common.segment_pools import make_env, watch_seconds
from prefenvs.experiments.feedback_kinds.config import (
    KINDS,
    FeedbackKindsConfig,
    FeedbackTaskConfig,
)
from prefenvs.experiments.feedback_kinds.report import (
    LOOK_FAMILY,
    METRIC_FIELDS,
    TEST_FIELDS,
    feedback_table,
    kind_figure,
    kind_tests,
    ladder_of,
    read_feedback_metrics,
    rung_label,
    sequential_kind_tests,
)
from prefenvs.experiments.guards import (
    Normalizer,
)
from prefenvs.experiments.runs import (
    check_store_path,
    map_runs,
    start_run_folder,
    write_csv,
    write_summary,
    write_text,
)
from prefenvs.experiments.sequential import read_looks, record_look

__all__ = ["FeedbackKindsConfig", "FeedbackTaskConfig", "KindTimes", "KINDS", "TEST_FIELDS",
           "answers_for_minutes", "feedback_table", "kind_tests", "measured_seconds",
           "query_seconds", "read_feedback_metrics", "run_feedback_kinds"]

# ------------------------------------------------------------------------------ one run
def _make_env(task: FeedbackTaskConfig, seed: int) -> Any:
    env = make_env(task.env_id, task.weights, task.env_kwargs, task.env_imports)
    env.reset(seed=seed)
    return env


def _random_return(task: FeedbackTaskConfig, episodes: int, seed: int) -> float:
    """Mean true return of uniform random actions on the seed's evaluation episodes."""
    eval_env = _make_env(task, seed + 10_000)
    rng = np.random.default_rng(seed)
    space = eval_env.action_space
    discrete = hasattr(space, "n")  # uniform random actions, discrete or Box
    ret = float(mean_return(
        (lambda o: int(space.start + rng.integers(space.n))) if discrete else
        (lambda o: rng.uniform(space.low, space.high).astype(space.dtype)),
        eval_env, episodes, 20_000 + seed))
    eval_env.close()
    return ret


def _train_one(data: dict[str, Any], task_index: int, kind: str, ladder: str, rung: int,
               answers: int, seed: int, out_dir: str, verbose: int) -> dict[str, Any]:
    """One run: ``answers`` queries of ``kind`` (rung ``rung`` of ``ladder``); its result row."""
    from oracles import MultiObjectiveTeacher

    with warnings.catch_warnings():  # the budget warnings were given when the config loaded
        warnings.simplefilter("ignore", FeedbackBudgetWarning)
        config = FeedbackKindsConfig.model_validate(data)
    task = config.tasks[task_index]
    rung_name = f"b{answers}" if ladder == "labels" else f"m{rung}"
    name = f"{task.env_id.replace('/', '_')}_{kind}_{rung_name}_seed{seed}"
    checkpoint, finished = open_run(Path(out_dir) / "checkpoints" / name, config.torch_threads)
    if finished is not None:
        return finished
    env = _make_env(task, seed)
    eval_env = _make_env(task, seed + 10_000)
    base = {"task": task.env_id, "kind": kind, "ladder": ladder, "budget": rung, "seed": seed}
    start = time.perf_counter()

    def final_return(model: Any) -> float:
        return float(mean_return(lambda o: model.predict(o, deterministic=True)[0], eval_env,
                                 config.eval_episodes, 20_000 + seed))

    if kind == "sac":
        logger = run_logger(Path(out_dir) / "logs" / name, verbose)  # as every run's
        if config.learner == "prefppo":
            model: Any = train_ppo_baseline(config.ppo, lambda: _make_env(task, seed),
                                            config.total_timesteps, seed, 0,
                                            config.sac.device, logger=logger)[0]
        else:
            model = make_sac(env, config.sac, seed, 0)
            model.set_logger(logger)
            model.learn(config.total_timesteps)
        ret = final_return(model)
        rand = _random_return(task, config.eval_episodes, seed)
        result = {**base, "queries": 0, "labels": 0, "eval_return": ret, "random_return": rand,
                  "seconds": time.perf_counter() - start}
        checkpoint.finish(result)
        return result

    from agents.mosaic import MOSAIC
    from agents.pebble import PEBBLE

    if kind == "text":
        from agents.common.text import features_for_env

        features = features_for_env(task.env_id)
        teacher: Any = MultiObjectiveTeacher(task.weights or [], features,
                                             beta=config.teacher.beta, seed=seed)
    else:
        teacher = config.teacher.make(
            seed, rating_range=None if task.rating_range is None else tuple(task.rating_range))
    store = check_store_path(Path(out_dir) / "labels.sqlite")
    recorder = _people(config, task, store, name) or recording_teacher(teacher, store, name)
    settings = {**config.pebble.model_dump(), "max_feedback": answers,
                "reward_batch": math.ceil(answers / config.rounds)}
    common = learner_kwargs(settings, config.sac, seed, verbose)
    learner: Any = MOSAIC if kind == "text" else PEBBLE

    def build() -> Any:
        if kind == "text":
            return MOSAIC("MlpPolicy", env, recorder, features=features, **common)
        return PEBBLE("MlpPolicy", env, recorder, feedback_kind=kind,
                      feedback_k=config.feedback_k, rating_classes=config.rating_classes,
                      **common)

    if config.learner == "prefppo":
        learner, env, build = prefppo_builder(
            config.ppo, {**settings, "feedback_kind": kind, "feedback_k": config.feedback_k,
                         "rating_classes": config.rating_classes},
            lambda: _make_env(task, seed), recorder, seed, verbose, config.sac.device)

    model = run_learner(checkpoint, learner, env, recorder, build,
                        total_timesteps=config.total_timesteps,
                        logs=Path(out_dir) / "logs" / name, verbose=verbose,
                        every_rounds=config.checkpoint_rounds, device=config.sac.device).model
    ret = final_return(model)
    if config.answered_by != "web":  # the page stays up for the next run
        recorder.close()
    result = {**base, "queries": int(model.feedback), "labels": int(model.labeled_feedback),
              "eval_return": ret, "seconds": time.perf_counter() - start}
    checkpoint.finish(result)
    return result


_PAGES: dict[str, Any] = {}
"""The labelling page of each run folder's store (people's runs go in this process, one at a
time): one page, so its URL and token stay the same from run to run."""


def _clip_renderer(task: FeedbackTaskConfig) -> Any:
    """The task env's own frames for people's clips, else plots of its named columns."""
    from prefenvs.envs.segment_views import SegmentRenderer

    try:
        env = _make_env(task.model_copy(update={
            "env_kwargs": {**task.env_kwargs, "render_mode": "rgb_array"}}), 0)
    except TypeError:  # an env without a render_mode argument
        env = _make_env(task, 0)
    return SegmentRenderer(env)


def _people(config: FeedbackKindsConfig, task: FeedbackTaskConfig, store: Path,
            session: str) -> Any:
    """The teacher of ``answered_by`` people (their answers land in ``store``), or None."""
    from prefenvs.experiments.common.people import person_teacher

    if config.answered_by == "web":
        if str(store) not in _PAGES:  # the URL names the person when `labeller:` is set
            labeller = config.labeller if "labeller" in config.model_fields_set else ""
            _PAGES[str(store)] = person_teacher("web", store, labeller=labeller)
        page = _PAGES[str(store)]
        page.session = session
        page.render = _clip_renderer(task)
        return page
    if config.answered_by == "terminal":
        return person_teacher("terminal", store, labeller=config.labeller, session=session,
                              render=_clip_renderer(task), reuse_answers=True)
    return None


# ---------------------------------------------------------------------------- the experiment
def _watch_by_task(config: FeedbackKindsConfig) -> dict[str, float]:
    """Seconds to watch one segment once, per task id (:func:`segment_pools.watch_seconds`)."""
    return {t.env_id: watch_seconds(t, config.pebble.segment_len) for t in config.tasks}


def _runs(config: FeedbackKindsConfig, watch: dict[str, float] | None = None
          ) -> list[tuple[int, str, str, int, int, int]]:
    """(task index, kind, ladder, rung, answers, seed) of every run, the baselines first.

    ``watch``: :func:`_watch_by_task`, which the minutes ladder needs (made here when None).
    """
    if watch is None:
        watch = _watch_by_task(config) if config.minutes else {}
    runs = []
    for ti, task in enumerate(config.tasks):
        if task.max_return is None:  # the baseline is the normalizer
            runs.extend((ti, "sac", "labels", 0, 0, seed) for seed in config.seeds)
        for kind in config.kinds:
            if kind == "text" and task.weights is None:
                continue  # text needs named objectives
            for budget in config.budgets:
                runs.extend((ti, kind, "labels", budget, budget, seed) for seed in config.seeds)
            for m in config.minutes:
                answers = answers_for_minutes(kind, m, config.feedback_k, watch[task.env_id],
                                              config.times)
                runs.extend((ti, kind, "minutes", m, answers, seed) for seed in config.seeds)
    return runs


def _warn_minutes_budgets(config: FeedbackKindsConfig, watch: dict[str, float]) -> None:
    """Budget warnings of the minutes ladder, whose answers per kind need the watch times.

    (The answers ladder's are given when the config loads, :meth:`FeedbackKindsConfig._check`.)
    """
    said = set()
    for task in config.tasks:
        for kind in config.kinds:
            if kind == "text" and task.weights is None:
                continue
            for m in config.minutes:
                n = answers_for_minutes(kind, m, config.feedback_k, watch[task.env_id],
                                        config.times)
                if (kind, n) not in said:
                    said.add((kind, n))
                    config.warn_short_budget(f"kind {kind!r} at {m} person-minutes", n)


def _asked_for(row: dict[str, Any], config: FeedbackKindsConfig, watch: dict[str, float]
               ) -> int:
    """The queries a run's rung asked for: its budget, or the answers that fill its minutes."""
    if ladder_of(row) == "labels":
        return int(row["budget"])
    return answers_for_minutes(row["kind"], row["budget"], config.feedback_k,
                               watch[row["task"]], config.times)


def _budget_lines(rows: list[dict[str, Any]], config: FeedbackKindsConfig,
                 watch: dict[str, float]) -> list[str]:
    """Markdown: per task, kind and rung, the queries asked for against those asked and answered.

    Args:
        rows: ``metrics.csv`` rows (``queries``: asked, skipped ones included; ``labels``:
            answers that were not skipped).
        config: the run's config.
        watch: seconds to watch one segment once, per task (the minutes ladder's answers).

    Returns:
        Lines: a heading, a note and a table with the mean and the least over seeds.
    """
    lines = ["## Budget asked against answers given", "",
             "Queries asked (skipped ones included) and answers given (not skipped), mean and "
             "least over seeds (`queries` and `labels` of metrics.csv); **short** where a run "
             "was asked fewer queries than its budget (too few env steps for its rounds).", "",
             "| task | kind | budget | queries asked for | queries asked: mean (min) | "
             "answers given: mean (min) | |", "|---|---|---|---|---|---|---|"]
    cells: dict[tuple[str, str, str, int], list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["task"], r["kind"], ladder_of(r), r["budget"]), []).append(r)
    for (task, kind, ladder, rung), mine in cells.items():
        want = _asked_for(mine[0], config, watch)
        asked = [int(r["queries"]) for r in mine]
        given = [int(r["labels"]) for r in mine]
        lines.append(f"| {task} | {kind} | {rung_label(ladder, rung)} | {want} | "
                     f"{np.mean(asked):.1f} ({min(asked)}) | {np.mean(given):.1f} "
                     f"({min(given)}) | {'**short**' if min(asked) < want else ''} |")
    return lines


def teacher_description(config: FeedbackKindsConfig) -> str:
    """Who answered the run's queries, as its summary says it (``answered_by``)."""
    if config.answered_by == "web":
        return "people at the labelling page (each answer recorded with its labeller id)"
    if config.answered_by == "terminal":
        return f"a person at the terminal (labeller `human:{config.labeller}`)"
    return (f"scripted `{config.teacher.preset}` for every segment kind (MOSAIC's "
            "multi-objective teacher for text)")


def run_feedback_kinds(config: FeedbackKindsConfig, out_dir: str | Path, verbose: int = 1
                       ) -> Path:
    """Run every (task, kind, budget, seed) and write the run folder; returns it.

    Args:
        config: the experiment config.
        out_dir: run folder (created; a re-run resumes).
        verbose: 0 silent, 1 where the results are, 2 also the learners' rounds.
    """
    out = start_run_folder(out_dir, config)
    data = config.model_dump(mode="json")
    watch = _watch_by_task(config)
    _warn_minutes_budgets(config, watch)  # before any training
    runs = _runs(config, watch)
    workers = 1 if config.answered_by != "scripted" else config.workers
    results = map_runs(_train_one, [(data, ti, k, ladder, rung, n, s, str(out), verbose)
                                    for ti, k, ladder, rung, n, s in runs],
                       workers, progress="runs" if verbose >= 1 else None)
    page = _PAGES.pop(str(out / "labels.sqlite"), None)
    if page is not None:
        page.close()
    refs = {}
    for task in config.tasks:  # the task's mean over seeds: one scale for every run
        if task.max_return is not None:
            refs[task.env_id] = {"eval_return": task.max_return, "random_return": float(
                np.mean([_random_return(task, config.eval_episodes, s) for s in config.seeds]))}
            continue
        sac = [r for r in results if r["kind"] == "sac" and r["task"] == task.env_id]
        refs[task.env_id] = {"eval_return": float(np.mean([r["eval_return"] for r in sac])),
                             "random_return": float(np.mean([r["random_return"] for r in sac]))}
    baseline = "PPO" if config.learner == "prefppo" else "SAC"
    norms = {t.env_id: Normalizer(refs[t.env_id]["eval_return"], refs[t.env_id]["random_return"],
                                  config.normalizer_margin) for t in config.tasks}
    voids = []  # summary lines of the tasks whose normalizer does not beat random
    for t in config.tasks:
        note = norms[t.env_id].note(t.env_id, "max_return" if t.max_return is not None
                                    else f"The {baseline} baseline's mean return")
        voids += [note] if note else []
    rows = []
    for r in results:
        if r["kind"] == "sac":
            continue
        ref = refs[r["task"]]
        norm = norms[r["task"]](r["eval_return"])  # NaN where the normalizer means nothing
        per = query_seconds(r["kind"], config.feedback_k, watch[r["task"]], config.times)
        rows.append({**{k: r[k] for k in ("task", "kind", "budget", "seed", "queries",
                                          "labels", "eval_return")},
                     "ladder": ladder_of(r),
                     "person_seconds": per * r["queries"], "normalized_return": norm,
                     "sac_return": ref["eval_return"], "random_return": ref["random_return"],
                     "seconds": r["seconds"]})
    write_csv(out / "metrics.csv", rows, METRIC_FIELDS)
    # every report of a grown folder is a look: counted, and tested sequentially
    record_look(out, len({r["seed"] for r in rows}), LOOK_FAMILY)
    tests = sequential_kind_tests(rows, config.bound, config.seeds, read_looks(out, LOOK_FAMILY))
    write_csv(out / "tests.csv", tests, TEST_FIELDS)
    table = feedback_table(rows, config, tests)
    write_text(out / "table.md", table)
    kind_figure(rows, config, out / "normalized_return.png")
    measured = measured_seconds(out / "labels.sqlite")
    lines = [
        "# Feedback kinds: normalized return per query and per person-second", "",
        f"- tasks {[t.env_id for t in config.tasks]}; kinds {config.kinds}; budgets "
        f"{config.budgets} queries in {config.rounds} rounds"
        + (f" and {config.minutes} modelled person-minutes" if config.minutes else "")
        + f"; seeds {config.seeds}; "
        f"{config.total_timesteps} env steps per run, the same "
        f"{'PPO' if config.learner == 'prefppo' else 'SAC'}",
        f"- teacher: {teacher_description(config)}; {config.feedback_k} segments per choice "
        f"or ranking, {config.rating_classes} rating classes",
        "- modelled seconds per answer: " + ", ".join(
            f"{t.env_id}: " + ", ".join(
                f"{k} {query_seconds(k, config.feedback_k, watch[t.env_id], config.times):.1f}"
                for k in config.kinds) for t in config.tasks),
        "- measured seconds per answer (people in labels.sqlite): " + (
            ", ".join(f"{k} {v:.1f}" for k, v in sorted(measured.items())) or "none"),
        *voids, "", table, "", *_budget_lines(rows, config, watch), "",
        "Files: `config.yaml`, `labels.sqlite`, `metrics.csv`, `tests.csv`, `table.md`, "
        "`normalized_return.png`, `summary.md`.", ""]
    write_summary(out / "summary.md", lines)
    if verbose >= 1:
        print("feedback kinds: done")
    return out
