"""The ``mosaic_rewards`` run: every cell, its tests and table, then the replication.

``prefenvs run configs/mosaic_rewards.yaml --out DIR`` writes ``config.yaml``, ``pools/``
(unless ``cache_dir``), ``cells/`` (one JSON per (task, teacher, seed), read back by a re-run),
``metrics.csv``, ``pool_contributions.csv`` (how much each objective moves w·R on each
training pool), ``tests.csv``, ``table.md``, ``conclusions.md`` and ``summary.md``; with
``replication`` the held-out seeds and pools run into ``replication/`` (the same files) and
every claim of the primary is checked there (``replication_claims.csv`` and ``.md``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from prefenvs.experiments.claims import seed_span
from prefenvs.experiments.common.pool_cells import fit_cells
from prefenvs.experiments.common.replication import replicate
from prefenvs.experiments.mosaic_rewards.cells import fit_cell
from prefenvs.experiments.mosaic_rewards.config import MosaicRewardsConfig
from prefenvs.experiments.mosaic_rewards.report import (
    CLAIMS_FIELDS,
    FIELDS,
    TEST_FIELDS,
    TEST_KEYS,
    claims_table,
    conclusions,
    mosaic_rewards_table,
    paired_tests,
    pool_contributions,
    write_report,
    write_stop_reasons,
    write_verdict_summary,
)
from prefenvs.experiments.runs import start_run_folder, write_csv, write_summary, write_text

__all__ = ["run_cells", "run_mosaic_rewards"]


def run_cells(config: MosaicRewardsConfig, out: Path, verbose: int = 0
              ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Fit every (task, teacher, seed) of ``config`` into ``out``; write metrics, tests, table.

    Returns:
        ``(rows, tests)``.
    """
    spread: list[dict[str, Any]] = []

    def spread_of(task: Any, pool_seed: int, train: dict[str, Any]) -> None:
        spread.extend(pool_contributions(train, task.weights, task.env_id, pool_seed))

    rows = fit_cells(config, out, fit_cell, config.teachers, verbose, spread_of)
    write_csv(out / "metrics.csv", rows, FIELDS)
    write_csv(out / "pool_contributions.csv", spread)
    tests = paired_tests(rows, config.alpha, config.effect_of_interest, config.family)
    write_csv(out / "tests.csv", tests, TEST_FIELDS)
    write_text(out / "table.md", mosaic_rewards_table(rows, tests, config.family[0]))
    return rows, tests


def run_mosaic_rewards(config: MosaicRewardsConfig, out_dir: str | Path, verbose: int = 1
                       ) -> Path:
    """Run the primary cells, then the replication; write the run folder and return it."""
    out = start_run_folder(out_dir, config)
    start = time.perf_counter()
    rows, tests = run_cells(config, out, verbose)
    primary = [t for t in tests if t["family"] == "primary"]
    claims, checks = replicate(config, out, tests, run_cells, TEST_KEYS, CLAIMS_FIELDS,
                               verbose)
    if config.replication is not None:
        write_text(out / "replication_claims.md", claims_table(claims, config.family[0])
                                                   + "\n")
    write_report(out, config.family[0])
    write_stop_reasons(out)
    write_verdict_summary(out, config.family[0])
    cell_s = [r["fit_seconds"] for r in rows]
    lines = [
        "# MOSAIC's rewards on fixed segment pools (tier 1)", "",
        f"- tasks {[(t.env_id, t.weights) for t in config.tasks]}; teachers {config.teachers};"
        f" conditions {config.conditions}; budgets {config.budgets} answers and "
        f"{config.person_minutes} person-minutes; seeds {seed_span(config.seeds)} "
        f"(n = {len(config.seeds)}) over pools {config.pool_seeds}",
        f"- tests: paired t by seed of {len(primary)} contrasts in one Holm family (metrics "
        f"{config.family}), alpha {config.alpha}, smallest differences of interest "
        f"{config.effect_of_interest} (TOST)",
        f"- wall time {time.perf_counter() - start:.0f} s; one fit took "
        f"{min(cell_s, default=0):.2f}-{max(cell_s, default=0):.2f} s", "",
        "## Conclusions", "", *conclusions(tests, config.family[0]), "", *checks,
        "## Table", "", (out / "table.md").read_text(), ""]
    write_summary(out / "summary.md", lines)
    if verbose >= 1:
        print(f"mosaic rewards: results in {out}")
    return out
