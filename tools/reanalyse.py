"""Re-analyse the committed runs under the current rules; no training.

Each committed ``reward_learning`` and ``feedback_kinds`` run folder under ``docs/results/``
keeps its ``metrics.csv``; this tool reads it with the folder's ``config.yaml`` (through the
config class, so an old ``equivalence_bound`` becomes ``effect_of_interest``) and rewrites

- ``config.yaml`` with the analysis it now declares (``effect_of_interest`` for the old
  ``equivalence_bound``, the Holm ``family``); nothing else is added,
- ``tests.csv`` and ``table.md`` (four-outcome verdicts against the declared bound, one Holm
  family per run),
- ``replication.csv`` (the descriptive ordering check, where the folder had one; its seed
  sets are read back from the old file),
- ``conclusions.md``: the conclusions as the runner now writes them (the docs include it),
  and for a folder with a held-out run beside it the claim-by-claim check
  (``replication_claims.csv``).

``python tools/reanalyse.py`` rewrites; ``--check`` exits 1 and names the files that differ
(``tests/experiments/test_reanalysis.py`` runs it, so a committed verdict cannot drift from
its data and the rules).
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from collections.abc import Callable
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
sys.path.insert(0, str(ROOT))

from prefenvs.experiments.claims import (  # noqa: E402
    CLAIM_FIELDS,
    check_claims,
    claim_key,
    claim_lines,
    migrate_equivalence_bound,
    seed_span,
)
from prefenvs.experiments.feedback_kinds import FeedbackKindsConfig  # noqa: E402
from prefenvs.experiments.feedback_kinds.report import (  # noqa: E402
    LOOK_FAMILY,
    feedback_table,
    read_feedback_metrics,
    sequential_kind_tests,
)
from prefenvs.experiments.feedback_kinds.report import (  # noqa: E402
    TEST_FIELDS as KIND_TEST_FIELDS,
)
from prefenvs.experiments.reward_learning import (  # noqa: E402
    LOOK_FAMILY as REWARD_LOOKS,
)
from prefenvs.experiments.reward_learning import (  # noqa: E402
    TEST_KEYS,
    RewardLearningConfig,
    run_tests,
)
from prefenvs.experiments.reward_learning.replication import (  # noqa: E402
    REPLICATION_FIELDS,
    replication,
    replication_table,
)
from prefenvs.experiments.reward_learning.report import (  # noqa: E402
    METRICS,
    TEST_FIELDS,
    conclusions,
    paired_tests,
    read_metrics,
    reward_learning_table,
)
from prefenvs.experiments.sequential import read_looks  # noqa: E402
from tools.results_tables import read_csv  # noqa: E402

REWARD_RUNS = tuple(name for name in (
    "reward_learning", "reward_learning/first_2core", "reward_learning/replication",
    "reward_learning_ladder", "reward_learning_converged",
    "reward_learning_converged/replication") if (RESULTS / name / "metrics.csv").is_file())
"""Committed ``reward_learning`` folders, relative to ``docs/results``."""
HELD_OUT = {"reward_learning": "reward_learning/replication",
            "reward_learning_converged": "reward_learning_converged/replication"}
"""Primary folder -> the folder of its held-out seeds (same config otherwise)."""
FIT_CHECKS = {"reward_learning_ladder": "reward_learning_converged"}
"""Primary folder -> a folder of the same seeds and pool fitted to convergence."""
KIND_TEST_KEYS = ("task", "ladder", "budget", "kind")


def _csv_text(rows: list[dict], fields: list[str]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def _replication_files(folder: Path, rows: list[dict], metric_reader: Callable
                       ) -> dict[Path, str]:
    """The folder's replication.csv (and replication_table.md) regenerated, if it has one."""
    old = folder / "replication.csv"
    if not old.is_file():
        return {}
    saved = read_csv(old)
    first, second = saved[0]["seeds_first"], saved[0]["seeds_second"]
    if "-" in second and second.split("-")[0] == "20":  # the held-out folder's seeds
        other = metric_reader(RESULTS / HELD_OUT[folder.relative_to(RESULTS).as_posix()]
                              / "metrics.csv")
    else:
        other = rows
    a = [r for r in rows if _in(r["seed"], first)]
    b = [r for r in other if _in(r["seed"], second)]
    metrics = list(dict.fromkeys(r["metric"] for r in saved))
    out = [r for m in metrics for r in replication(a, b, m)]
    files = {old: _csv_text(out, REPLICATION_FIELDS)}
    if (folder / "replication_table.md").is_file():
        files[folder / "replication_table.md"] = replication_table(out)
    return files


def _in(seed: int, span: str) -> bool:
    lo, hi = (int(x) for x in span.split("-"))
    return lo <= seed <= hi


def _recorded_config(path: Path, metrics: tuple[str, ...], defaults: dict) -> str:
    """The folder's config.yaml with the analysis settings it now declares, and nothing else.

    Only the old ``equivalence_bound`` becomes ``effect_of_interest`` and the analysis keys a
    run from before them lacks are added with the values this re-analysis used: a setting
    added since (say a fit's validation split) is not written in, since the run did not use
    it.
    """
    raw = migrate_equivalence_bound(yaml.safe_load(path.read_text()), metrics)
    for key, value in defaults.items():
        raw.setdefault(key, value)
    return yaml.safe_dump(raw, sort_keys=False)


def reward_files(name: str) -> dict[Path, str]:
    """The regenerated files of one reward_learning folder: {path: text}."""
    folder = RESULTS / name
    config = RewardLearningConfig.model_validate(yaml.safe_load(
        (folder / "config.yaml").read_text()))
    rows = read_metrics(folder / "metrics.csv")
    tests = run_tests(rows, config, read_looks(folder, REWARD_LOOKS))
    files = {folder / "config.yaml": _recorded_config(
                 folder / "config.yaml", METRICS, {"family": config.family}),
             folder / "tests.csv": _csv_text(tests, TEST_FIELDS),
             folder / "table.md": reward_learning_table(rows, tests, config.family[0])}
    files.update(_replication_files(folder, rows, read_metrics))
    lines = [f"Generated by `tools/reanalyse.py` from `{name}/metrics.csv` (seeds "
             f"{seed_span(config.seeds)}, n = {len(config.seeds)}; pool seeds {config.pools}; "
             f"fits of at most {config.reward.max_minibatches} minibatches): one Holm family "
             f"of {sum(t['family'] == 'primary' for t in tests)} tests on {config.family}, "
             f"smallest difference of interest "
             f"+-{config.effect_of_interest[config.family[0]]:g}.", "",
             *conclusions(tests, config.family[0]), ""]
    primary = [t for t in tests if t["family"] == "primary"]
    held = HELD_OUT.get(name)
    if held is not None and (RESULTS / held / "metrics.csv").is_file():
        other_config, other = _other_run(held, config)
        claims = check_claims(primary, other, TEST_KEYS)
        files[folder / "replication_claims.csv"] = _csv_text(claims,
                                                             [*TEST_KEYS, *CLAIM_FIELDS])
        same_pool = other_config.pools == config.pools
        what = (f"on seeds {seed_span(other_config.seeds)} and pools {other_config.pools}"
                + (" (the primary's own pool: its variance is not replicated)" if same_pool
                   else " (seeds and pools no claim was made on)"))
        lines += [f"**Claims on held-out seeds** (`{name}/replication_claims.csv`; a claim "
                  "the held-out run did not test is `missing`).", "",
                  *claim_lines(claims, what, sum(t["verdict"] == "undecided"
                                                 for t in primary)), ""]
    larger = FIT_CHECKS.get(name)
    if larger is not None and (RESULTS / larger / "metrics.csv").is_file():
        other_config, other = _other_run(larger, config)
        tested = {claim_key(t, TEST_KEYS) for t in other}
        mine = [t for t in primary if claim_key(t, TEST_KEYS) in tested]
        claims = check_claims(mine, other, TEST_KEYS)
        files[folder / "fit_check_claims.csv"] = _csv_text(claims, [*TEST_KEYS, *CLAIM_FIELDS])
        what = (f"in `{larger}` (fits to the training target or "
                f"{other_config.reward.max_minibatches} minibatches; seeds "
                f"{seed_span(other_config.seeds)}, pools {other_config.pools}), in the "
                f"{len(tested)} cells it tested")
        lines += [f"**Claims at a converged fit** (`{name}/fit_check_claims.csv`; a claim whose "
                  "verdict changes there depends on the fit budget).", "",
                  *claim_lines(claims, what, sum(t["verdict"] == "undecided" for t in mine)),
                  ""]
    files[folder / "conclusions.md"] = "\n".join(lines)
    return files


def _other_run(name: str, config: RewardLearningConfig
               ) -> tuple[RewardLearningConfig, list[dict]]:
    """A second folder's config and its primary-family tests, under ``config``'s analysis."""
    other_config = RewardLearningConfig.model_validate(yaml.safe_load(
        (RESULTS / name / "config.yaml").read_text()))
    other = paired_tests(read_metrics(RESULTS / name / "metrics.csv"), config.alpha,
                         config.effect_of_interest, config.family)
    return other_config, [t for t in other if t["family"] == "primary"]


def kind_files(folder: Path) -> dict[Path, str]:
    """The regenerated files of one feedback_kinds folder."""
    config = FeedbackKindsConfig.model_validate(yaml.safe_load(
        (folder / "config.yaml").read_text()))
    rows = read_feedback_metrics(folder / "metrics.csv")
    looks = read_looks(folder, LOOK_FAMILY)  # the looks a grown folder recorded
    tests = sequential_kind_tests(rows, config.bound, config.seeds, looks)
    files = {folder / "config.yaml": _recorded_config(
                 folder / "config.yaml", ("normalized_return",), {}),
             folder / "tests.csv": _csv_text(tests, KIND_TEST_FIELDS),
             folder / "table.md": feedback_table(rows, config, tests)}
    files.update(_replication_files(folder, rows, read_feedback_metrics))
    held = RESULTS / f"{folder.name}_replication"
    if (held / "metrics.csv").is_file():  # its held-out seeds, declared in their own config
        held_config = FeedbackKindsConfig.model_validate(yaml.safe_load(
            (held / "config.yaml").read_text()))
        other = sequential_kind_tests(read_feedback_metrics(held / "metrics.csv"),
                                      config.bound, held_config.seeds,
                                      read_looks(held, LOOK_FAMILY))
        claims = check_claims(tests, other, KIND_TEST_KEYS)
        files[folder / "replication_claims.csv"] = _csv_text(claims,
                                                             [*KIND_TEST_KEYS, *CLAIM_FIELDS])
    return files


def all_files() -> dict[Path, str]:
    """Every regenerated file of every committed run."""
    files: dict[Path, str] = {}
    for name in REWARD_RUNS:
        files.update(reward_files(name))
    for folder in sorted(p.parent for p in RESULTS.glob("feedback_kinds_*/metrics.csv")):
        files.update(kind_files(folder))
    return files


def main(argv: list[str] | None = None) -> int:
    """Rewrite the files, or with ``--check`` name those that differ (exit 1)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="only compare, exit 1 on drift")
    args = parser.parse_args(argv)
    stale = []
    for path, text in all_files().items():
        if not path.is_file() or path.read_text() != text:
            stale.append(path)
            if not args.check:
                path.write_text(text)
    for path in stale:
        print(f"{'differs' if args.check else 'wrote'}: {path.relative_to(ROOT)}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
