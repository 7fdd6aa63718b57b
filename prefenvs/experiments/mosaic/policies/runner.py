"""The ``mosaic_policies`` run: the learners, the true-reward baseline, the tests, the replication.

``prefenvs run configs/mosaic_policies.yaml --out DIR`` trains every (task, condition, seed)
with the ``mosaic_ablation`` kind's runs (:func:`prefenvs.experiments.mosaic.runner._train_one`)
and, per (task, seed), SAC on the true w·r (the normaliser and the ceiling's curve) and the
return of uniform random actions on the same evaluation episodes. It writes ``config.yaml``,
``labels.sqlite``, ``curves.csv`` (every evaluation, long format, SAC's rows with condition
"sac"), ``metrics.csv`` (one row per final run), ``tests.csv``, ``power.csv``, ``table.md``,
``conclusions.md``, ``learning_curves.png``, ``summary.md`` and, from every reward fit's
record, ``reward_fits.csv`` with ``reward_fit_stops.csv`` / ``.md`` (how many fits reached
their accuracy target and how many a cap: :mod:`~prefenvs.experiments.mosaic.policies.fits`);
with ``replication`` the
held-out seeds run into ``replication/`` (the same files; the normaliser there is the held-out
seeds' own SAC) and every claim of the primary is checked there (``replication_claims.csv``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from prefenvs.experiments.claims import seed_span
from prefenvs.experiments.common.learning import make_sac, open_run, run_learner
from prefenvs.experiments.common.replication import replicate
from prefenvs.experiments.mosaic.policies.config import MosaicPoliciesConfig
from prefenvs.experiments.mosaic.policies.fits import (
    FIT_FIELDS,
    STOP_FIELDS,
    fit_rows,
    stop_summary,
    stop_table,
)
from prefenvs.experiments.mosaic.policies.report import (
    BASELINE,
    CLAIMS_FIELDS,
    CURVE_FIELDS,
    FIELDS,
    POWER_FIELDS,
    RANDOM,
    TEST_FIELDS,
    TEST_KEYS,
    final_rows,
    paired_tests,
    power_rows,
    write_curves,
    write_report,
)
from prefenvs.experiments.mosaic.runner import (
    _train_one,
    check_mosaic_tasks,
    evaluation_rows,
    task_envs,
)
from prefenvs.experiments.runs import (
    map_runs,
    start_run_folder,
    write_csv,
    write_summary,
    write_text,
)

__all__ = ["run_cells", "run_mosaic_policies"]



def _train_baseline(data: dict[str, Any], task_index: int, seed: int, out_dir: str,
                    verbose: int) -> dict[str, Any]:
    """SAC on the true w·r for the run's budget, evaluated as the learners are; random actions."""
    from agents.common.fast_sac import FastSAC

    config = MosaicPoliciesConfig.model_validate(data)
    task = config.tasks[task_index]
    name = f"{task.env_id.replace('/', '_')}_{BASELINE}_seed{seed}"
    checkpoint, finished = open_run(Path(out_dir) / "checkpoints" / name, config.torch_threads)
    if finished is not None:
        return finished
    w, features, env, eval_env = task_envs(task, seed)

    def base(condition: str, step: int) -> dict[str, Any]:
        return {"task": task.env_id, "condition": condition, "seed": seed, "timestep": step,
                "labels": 0}

    def evaluations(rows: list[dict[str, Any]]) -> list[Any]:
        from stable_baselines3.common.callbacks import BaseCallback

        class Evaluate(BaseCallback):
            def _on_step(self) -> bool:
                if self.num_timesteps % config.eval_freq == 0:
                    rows.extend(evaluation_rows(
                        lambda o: self.model.predict(o, deterministic=True)[0], eval_env,
                        config.eval_episodes, seed, w, features,
                        base(BASELINE, self.num_timesteps), "disjoint"))
                return True

        return [Evaluate()]

    run = run_learner(checkpoint, FastSAC, env, None,
                      lambda: make_sac(env, config.sac, seed, max(0, verbose - 1)),
                      total_timesteps=config.total_timesteps,
                      logs=Path(out_dir) / "logs" / name, verbose=verbose,
                      every_steps=config.eval_freq, evaluations=evaluations, envs=[eval_env],
                      device=config.sac.device)
    rows = run.rows
    if not rows or rows[-1]["timestep"] != config.total_timesteps:
        rows.extend(evaluation_rows(lambda o: run.model.predict(o, deterministic=True)[0],
                                    eval_env, config.eval_episodes, seed, w, features,
                                    base(BASELINE, config.total_timesteps), "disjoint"))
    eval_env.action_space.seed(seed)
    rows.extend(evaluation_rows(lambda o: eval_env.action_space.sample(), eval_env,
                                config.eval_episodes, seed, w, features,
                                base(RANDOM, config.total_timesteps), "disjoint"))
    result = {"task": task.env_id, "condition": BASELINE, "seed": seed, "rows": rows,
              "seconds": run.seconds, "labels": 0}
    checkpoint.finish(result)
    return result


def _one(what: str, *args: Any) -> dict[str, Any]:
    """A job of :func:`run_cells`: ``("sac", ...)`` the baseline, ``("learner", ...)`` a learner."""
    return _train_baseline(*args) if what == BASELINE else _train_one(*args)


def run_cells(config: MosaicPoliciesConfig, out: Path, verbose: int = 0
              ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Train every run of ``config`` into ``out``; write curves, metrics, tests, power, table.

    Returns:
        ``(rows, tests)``: ``metrics.csv``'s rows and ``tests.csv``'s.
    """
    data = config.model_dump(mode="json")
    ablation = config.ablation().model_dump(mode="json")
    jobs: list[tuple[Any, ...]] = [
        (BASELINE, data, t, s, str(out), verbose)
        for t in range(len(config.tasks)) for s in config.seeds]
    jobs += [("learner", ablation, t, c, s, str(out), verbose)
             for t in range(len(config.tasks)) for c in config.conditions for s in config.seeds]
    results = map_runs(_one, jobs, config.workers,
                       progress="runs" if verbose >= 1 else None)
    curves = [row for r in results for row in r["rows"]]
    seconds = {(r["task"], r["condition"], r["seed"]): r["seconds"] for r in results}
    write_csv(out / "curves.csv", curves, CURVE_FIELDS)
    rows = final_rows(curves, seconds, config)
    write_csv(out / "metrics.csv", rows, FIELDS)
    tests = paired_tests(rows, config)
    write_csv(out / "tests.csv", tests, TEST_FIELDS)
    write_csv(out / "power.csv", power_rows(rows, config), POWER_FIELDS)
    fits = fit_rows(results)
    if fits:  # runs finished before learners kept their fits' records have none
        stops = stop_summary(fits)
        write_csv(out / "reward_fits.csv", fits, FIT_FIELDS)
        write_csv(out / "reward_fit_stops.csv", stops, STOP_FIELDS)
        write_text(out / "reward_fit_stops.md", stop_table(stops) + "\n")
    write_curves(curves, config, out / "learning_curves.png")
    write_report(out)
    return rows, tests


def run_mosaic_policies(config: MosaicPoliciesConfig, out_dir: str | Path, verbose: int = 1
                        ) -> Path:
    """Run the primary seeds, then the replication; write the run folder and return it."""
    check_mosaic_tasks(config.ablation())
    out = start_run_folder(out_dir, config)
    start = time.perf_counter()
    rows, tests = run_cells(config, out, verbose)
    primary = [t for t in tests if t["family"] == "primary"]
    claims, checks = replicate(config, out, tests, run_cells, TEST_KEYS, CLAIMS_FIELDS,
                               verbose)
    write_report(out)
    lines = [
        "# MOSAIC's policies (tier 2)", "",
        f"- tasks {[(t.env_id, t.weights) for t in config.tasks]}; conditions "
        f"{config.conditions}; {config.total_timesteps} env steps per run, at most "
        f"{config.pebble.max_feedback} queries ({config.pebble.reward_batch} per round every "
        f"{config.pebble.num_interact} steps); seeds {seed_span(config.seeds)} "
        f"(n = {len(config.seeds)})",
        f"- normalized return: (w·R - random) / (SAC on w·r at the same budget - random), "
        f"each the mean over the run's seeds of {config.eval_episodes} deterministic "
        "episodes (random: uniform actions on the same episodes)",
        f"- tests: paired t by seed of {len(primary)} contrasts in one Holm family (metrics "
        f"{config.family}), alpha {config.alpha}, smallest differences of interest "
        f"{config.effect_of_interest} (TOST)",
        f"- wall time {time.perf_counter() - start:.0f} s for {len(rows)} learner runs and "
        f"{len(config.seeds) * len(config.tasks)} baselines"
        + (f", then the replication's on {len(config.replication.seeds)} held-out seeds"
           if config.replication is not None else ""), "",
        "## Conclusions", "", (out / "conclusions.md").read_text(), *checks,
        "## Table", "", (out / "table.md").read_text(), "",
        "Files: `config.yaml`, `labels.sqlite`, `curves.csv`, `metrics.csv`, `tests.csv`, "
        "`power.csv`, `table.md`, `conclusions.md`, `learning_curves.png`, `summary.md`"
        + (", `reward_fits.csv`, `reward_fit_stops.csv`, `reward_fit_stops.md`"
           if (out / "reward_fits.csv").is_file() else "")
        + (", `replication/`, `replication_claims.csv`" if config.replication else "") + ".",
        ""]
    write_summary(out / "summary.md", lines)
    if verbose >= 1:
        print(f"mosaic policies: results in {out}")
    return out
