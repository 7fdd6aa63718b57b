"""How the tier-2 learners' reward fits ended: every fit's record and their stop reasons.

Each PEBBLE / MOSAIC run keeps one record per ensemble fit (``reward_fits`` of
:class:`agents.common.preference_learner.PreferenceLearner`: one per round for Preference's
one ensemble, one per objective per round for MOSAIC). A fit that ended at its ``target``
training accuracy (or, with a split, by ``validation``) converged; one that ended at
``max_epochs`` or ``max_minibatches`` may not have, and the summary says how many did.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["CONVERGED", "FIT_FIELDS", "STOP_FIELDS", "fit_rows", "stop_summary",
           "stop_table"]

FIT_FIELDS = ["task", "condition", "seed", "round", "timestep", "objective", "answers",
              "stopped", "epochs", "minibatches", "accuracy"]
"""Columns of ``reward_fits.csv``: one row per ensemble fit of every learner run (objective
"" for Preference's one reward; ``timestep`` the env step of the round, ``answers`` the labels
it was fitted on, ``accuracy`` its training accuracy)."""
CONVERGED = ("target", "validation")
"""Stop reasons of a fit that converged (the others are caps)."""
STOP_FIELDS = ["task", "condition", "runs", "complete_runs", "fits", "target", "validation",
               "max_epochs", "max_minibatches", "converged_share", "last_round_converged_share",
               "median_accuracy", "min_accuracy"]
"""Columns of ``reward_fit_stops.csv``: per (task, condition), how many fits ended each way;
``complete_runs`` counts the runs whose records cover every round from the first (a run
resumed from a checkpoint older than the records has only its later rounds);
``last_round_converged_share`` is the share of runs whose final round's fits (the reward the
policy trains on last) all converged."""


def fit_rows(results: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """``reward_fits.csv``'s rows from the learner runs' results (runs without records: none).

    Args:
        results: the runs' result dicts, each with ``task``, ``condition``, ``seed`` and
            ``reward_fits`` (a list of the learner's fit records; absent in runs finished
            before the records were kept).
    """
    return [{"task": r["task"], "condition": r["condition"], "seed": r["seed"],
             **{k: f[k] for k in FIT_FIELDS[3:]}}
            for r in results for f in r.get("reward_fits", ())]


def stop_summary(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """``reward_fit_stops.csv``'s rows: per (task, condition) in first-seen order."""
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["task"], r["condition"]), []).append(r)
    out = []
    for (task, condition), fits in groups.items():
        by_seed: dict[int, list[Mapping[str, Any]]] = {}
        for f in fits:
            by_seed.setdefault(int(f["seed"]), []).append(f)
        last_ok = [all(f["stopped"] in CONVERGED for f in seed_fits
                       if int(f["round"]) == max(int(g["round"]) for g in seed_fits))
                   for seed_fits in by_seed.values()]
        complete = sum({int(f["round"]) for f in seed_fits}
                       == set(range(1, max(int(f["round"]) for f in seed_fits) + 1))
                       for seed_fits in by_seed.values())
        count = {reason: sum(f["stopped"] == reason for f in fits)
                 for reason in ("target", "validation", "max_epochs", "max_minibatches")}
        accuracy = [float(f["accuracy"]) for f in fits]
        out.append({"task": task, "condition": condition, "runs": len(by_seed),
                    "complete_runs": complete, "fits": len(fits), **count,
                    "converged_share": round((count["target"] + count["validation"])
                                             / len(fits), 4),
                    "last_round_converged_share": round(sum(last_ok) / len(last_ok), 4),
                    "median_accuracy": round(statistics.median(accuracy), 4),
                    "min_accuracy": round(min(accuracy), 4)})
    return out


def stop_table(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a markdown table (one row per task and condition)."""
    head = ["task", "condition", "runs (complete)", "fits", "target", "validation",
            "max_epochs", "max_minibatches", "converged", "last round converged",
            "median accuracy", "min accuracy"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in summary:
        lines.append("| " + " | ".join([
            s["task"], s["condition"], f"{s['runs']} ({s['complete_runs']})", str(s["fits"]),
            str(s["target"]), str(s["validation"]), str(s["max_epochs"]),
            str(s["max_minibatches"]),
            f"{float(s['converged_share']):.0%}", f"{float(s['last_round_converged_share']):.0%}",
            f"{float(s['median_accuracy']):.3f}", f"{float(s['min_accuracy']):.3f}"]) + " |")
    return "\n".join(lines)
