"""The ``reward_learning`` experiment: which feedback kind teaches a good reward, before RL.

Which kind teaches the best reward per label and per person-minute, under each B-Pref
teacher, is decided here before any policy is trained.

Per task a pool of segments is drawn once from a spread of behaviours
(:mod:`prefenvs.experiments.reward_learning.pools`: random actions, SAC checkpoints trained on the
true reward, Meta-world's scripted expert with noise) and cached; a disjoint held-out pool
comes from the same behaviours. Every (task, teacher, kind, seed) then

1. asks the same scripted teacher (:class:`oracles.ScriptedTeacher` with a B-Pref preset) the
   kind's queries about segments drawn uniformly from the training pool (no active query
   selection: every kind sees the same pool): comparisons of 2, ratings of 1 in
   ``rating_classes`` stars, best-of-k choices and rankings of k (``feedback_k``); on a
   multi-objective task also ``text``: comparisons answered by
   :class:`oracles.MultiObjectiveTeacher` (the hidden w of the task, beta of the preset) in
   sentences, learned as MOSAIC learns them (:class:`agents.mosaic.reward.MultiObjectiveReward`,
   one ensemble per objective trained on the per-objective labels the offline parser reads
   from the text, overall preference inherited where the text names no objective, Omega_w
   by the parsed statements' vote, :func:`agents.common.text.omega_from_feedback`; only for
   the oracle and noisy presets, :data:`TEXT_TEACHERS`);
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
with comparisons (same seed, same ensemble initialization, same pool); a paired t-test
(:func:`scipy.stats.ttest_rel`) of each kind against comparisons, one Holm family over every
test of the ``family`` metrics (all tasks, teachers and budgets; the other metrics are
``secondary``), TOST (two one-sided paired t-tests, :func:`scipy.stats.ttest_1samp`) against
the metric's ``effect_of_interest``, and the verdict of
:func:`prefenvs.experiments.stats.verdict`: ``better``/``worse`` only for a difference not
shown smaller than the bound (else ``negligible``). No test or CI is given for n < 3.
``pool_seeds`` draws the seeds' cells over several pools; ``replication`` and ``fit_check``
check every claim on held-out seeds and pools and at a larger fit budget
(:mod:`prefenvs.experiments.claims`).

``prefenvs run configs/reward_learning.yaml --out DIR`` writes ``config.yaml``, ``pools/``
(the cached pools, unless ``cache_dir``), ``cells/`` (one JSON per (task, teacher, kind, seed),
written when done: a re-run resumes from them), ``metrics.csv`` (one row per cell and budget),
``tests.csv``, ``table.md`` (generated from them), ``reward_quality.png`` and ``summary.md``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from prefenvs.experiments.claims import CLAIM_FIELDS, check_claims, claim_lines, seed_span
from prefenvs.experiments.reward_learning.cells import (
    fit_cell,
    ladder,
    pair_accuracy,
    watch_seconds,
)
from prefenvs.experiments.reward_learning.config import (
    TEXT_TEACHERS,
    FitCheck,
    RewardLearningConfig,
    RewardSettings,
    RewardTaskConfig,
)
from prefenvs.experiments.reward_learning.pools import task_pools
from prefenvs.experiments.reward_learning.report import (
    FIELDS,
    TEST_FIELDS,
    conclusions,
    paired_tests,
    read_metrics,
    reward_figure,
    reward_learning_table,
)
from prefenvs.experiments.runs import (
    map_runs,
    start_run_folder,
    write_csv,
    write_summary,
    write_text,
)
from prefenvs.experiments.sequential import read_looks, record_look, sequential_tests

__all__ = ["LOOK_FAMILY", "TEST_KEYS", "FitCheck", "RewardLearningConfig", "RewardSettings",
           "RewardTaskConfig", "ladder", "pair_accuracy", "run_reward_learning", "run_tests"]

TEST_KEYS = ("task", "teacher", "ladder", "budget", "metric", "kind")
"""The columns that name one test of ``tests.csv``."""
LOOK_FAMILY = "reward_learning"
"""The test family whose looks a run folder counts (``looks.csv``)."""


def run_tests(rows: list[dict[str, Any]], config: RewardLearningConfig,
              looks: list[int] | None = None) -> list[dict[str, Any]]:
    """The run's tests, group-sequential over the ``looks`` its folder recorded.

    :func:`~prefenvs.experiments.reward_learning_report.paired_tests` of every look's seeds
    (the first n of ``config.seeds``) enter
    :func:`~prefenvs.experiments.sequential.sequential_tests`; with one look the verdicts are
    Holm's.
    """
    def tests_of(keep: set[int] | None) -> list[dict[str, Any]]:
        return paired_tests([r for r in rows if keep is None or r["seed"] in keep],
                            config.alpha, config.effect_of_interest, config.family)

    return sequential_tests(tests_of, config.seeds, looks or [], TEST_KEYS, config.alpha,
                            higher_is_better=lambda t: t["metric"] != "epic")



def run_reward_learning(config: RewardLearningConfig, out_dir: str | Path, verbose: int = 1
                        ) -> Path:
    """Make (or load) every task's pools, fit every cell, write the run folder; returns it.

    With a ``replication`` block the held-out seeds (and pools) then run into
    ``replication/`` and every claim is checked there (``replication_claims.csv``); with
    ``fit_check`` every cell is fitted again at the larger budget into ``fit_check/``
    (``fit_check_claims.csv``). Both are summarized in ``summary.md``.
    """
    out = start_run_folder(out_dir, config)
    start = time.perf_counter()
    tests, spread = _run_cells(config, out, verbose)
    checks: list[str] = []
    primary = [t for t in tests if t["family"] == "primary"]
    undecided = sum(t["verdict"] == "undecided" for t in primary)
    if config.replication is not None:
        rep = config.replication
        pools = rep.pool_seeds if rep.pool_seeds is not None else config.pools
        held = config.model_copy(update={
            "seeds": rep.seeds, "replication": None, "fit_check": None, "pool_seeds": pools,
            "pool": config.pool.model_copy(update={"seed": pools[0]})})
        what = (f"on the held-out seeds {seed_span(rep.seeds)} and pools {held.pools}"
                if rep.pool_seeds is not None else
                f"on the held-out seeds {seed_span(rep.seeds)} (the primary's pools "
                f"{config.pools}: the pools' own variance is not replicated)")
        checks += _check_against(primary, held, out / "replication", "replication", what,
                                 undecided, verbose)
    if config.fit_check is not None:
        fc = config.fit_check
        larger = config.model_copy(update={
            "replication": None, "fit_check": None, "reward": config.reward.model_copy(
                update={"max_minibatches": fc.max_minibatches, "max_epochs": fc.max_epochs})})
        checks += _check_against(primary, larger, out / "fit_check", "fit_check",
                                 f"at the larger fit budget ({fc.max_minibatches} minibatches, "
                                 f"{fc.max_epochs} epochs)", undecided, verbose)
    rows = read_metrics(out / "metrics.csv")
    table = (out / "table.md").read_text()
    figures = _write_figures(rows, out)
    wall = time.perf_counter() - start
    fam = [t for t in tests if t["family"] == "primary"]
    lines = [
        "# Reward learning: held-out reward quality per label and per person-minute", "",
        f"- tasks {[t.env_id for t in config.tasks]}; teachers "
        f"{[t.teachers or config.teachers for t in config.tasks]} (per task); kinds "
        f"{[t.kinds or config.kinds for t in config.tasks]} (per task); budgets "
        f"{config.budgets} answers and {config.person_minutes} person-minutes; seeds "
        f"{seed_span(config.seeds)} (n = {len(config.seeds)})",
        f"- pools: {config.pool.segments_per_behaviour} training and "
        f"{config.pool.heldout_per_behaviour} held-out segments of "
        f"{config.pool.segment_len} steps per behaviour, pool seeds {config.pools}: "
        + "; ".join(f"{t.env_id}: {', '.join(b.name for b in t.behaviours)}"
                    for t in config.tasks),
        "- mean true segment return per behaviour (training pool): " + "; ".join(spread),
        f"- tests: paired t against comparisons; one Holm family of {len(fam)} tests "
        f"(metrics {config.family}, every task, teacher, ladder, budget and kind), alpha "
        f"{config.alpha}; smallest differences of interest {config.effect_of_interest} "
        "(TOST); verdicts better / worse / negligible / equivalent / undecided",
        f"- wall time of this call {wall:.0f} s (cells done earlier are read back)", "",
        "## Conclusions", "", *conclusions(tests, config.family[0]), "",
        *checks,
        "## Table", "", table, "",
        "Files: `config.yaml`, `metrics.csv`, `tests.csv`, `table.md`, "
        + ", ".join(f"`{f}`" for f in figures) + ", `summary.md`, `cells/`"
        + "".join(f", `{n}/`, `{n}_claims.csv`" for n, c in
                  (("replication", config.replication), ("fit_check", config.fit_check))
                  if c is not None) + ".", ""]
    write_summary(out / "summary.md", lines)
    if verbose >= 1:
        print("reward learning: done")
    return out


def _check_against(primary: list[dict[str, Any]], other: RewardLearningConfig, folder: Path,
                   name: str, what: str, undecided: int, verbose: int) -> list[str]:
    """Run ``other`` into ``folder``, check the primary's claims there, write the CSV."""
    other_tests, _ = _run_cells(other, start_run_folder(folder, other), verbose)
    claims = check_claims(primary, [t for t in other_tests if t["family"] == "primary"],
                          TEST_KEYS)
    write_csv(folder.parent / f"{name}_claims.csv", claims, [*TEST_KEYS, *CLAIM_FIELDS])
    title = "Replication" if name == "replication" else "At a second fit budget"
    return [f"## {title}", "", *claim_lines(claims, what, undecided), ""]


def _run_cells(config: RewardLearningConfig, out: Path, verbose: int
               ) -> tuple[list[dict[str, Any]], list[str]]:
    """Fit every cell of ``config`` into ``out``; write metrics, tests and table there.

    Returns:
        ``(tests, spread)``: the test rows and, per task, the mean true segment return of
        each behaviour (of the first pool) as text.
    """
    import torch as th

    th.set_num_threads(config.torch_threads)  # SAC of the pools runs here
    data = config.model_dump(mode="json")
    cache = Path(config.cache_dir) if config.cache_dir else out / "pools"
    pools: dict[tuple[int, int], str] = {}
    spread = []
    for ti, task, pool_seed, train, path in task_pools(cache, config.tasks, config.pool,
                                                       config.pools):
        pools[ti, pool_seed] = str(path)
        if pool_seed == config.pools[0]:
            returns = train["rewards"].sum(axis=1)
            spread.append(f"{task.env_id}: " + ", ".join(
                f"{b.name} {returns[train['behaviour'] == i].mean():.1f}"
                for i, b in enumerate(task.behaviours)))
    watch = [watch_seconds(task, config.pool.segment_len) for task in config.tasks]
    # seeds outermost: a run stopped early holds whole seeds of every cell
    jobs = [(data, ti, teacher, kind, seed, str(out), pools[ti, config.pool_of(seed)],
             watch[ti])
            for seed in config.seeds for ti in range(len(config.tasks))
            for teacher in config.tasks[ti].teachers or config.teachers
            for kind in config.tasks[ti].kinds or config.kinds
            if kind != "text" or (config.tasks[ti].weights is not None
                                  and teacher in TEXT_TEACHERS)]
    results = map_runs(fit_cell, jobs, config.workers,
                       progress="cells" if verbose >= 1 else None)
    rows = [r for cell in results for r in cell]
    write_csv(out / "metrics.csv", rows, FIELDS)
    # a folder grown by more seeds after its report was a second look: counted, corrected
    record_look(out, len({r["seed"] for r in rows}), LOOK_FAMILY)
    tests = run_tests(rows, config, read_looks(out, LOOK_FAMILY))
    write_csv(out / "tests.csv", tests, TEST_FIELDS)
    write_text(out / "table.md", reward_learning_table(rows, tests, config.family[0]))
    return tests, spread


def _write_figures(rows: list[dict[str, Any]], out: Path) -> list[str]:
    """Write the figures of a run and return their file names.

    ``reward_quality.png`` shows every task under the run's first teacher (the first task's
    first, the oracle by default); with several teachers, ``reward_quality_<teacher>.png``
    shows each of the others (one figure of every (task, teacher) panel would be too tall to
    read).
    """
    teachers = list(dict.fromkeys(r["teacher"] for r in rows))  # in the order the cells ran
    names = ["reward_quality.png"]
    reward_figure(rows, out / names[0], teachers=teachers[:1])
    for teacher in teachers[1:]:
        names.append(f"reward_quality_{teacher}.png")
        reward_figure(rows, out / names[-1], teachers=[teacher])
    return names
