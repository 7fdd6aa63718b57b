"""The preference analysis as CSV tables, each row beside the paper's published number.

:func:`analysis_tables` turns :func:`prefenvs.experiments.preference_analysis.analyze`'s
output for one or more populations into rows for six CSV files (means, covariances, spread
within a task, tests between tasks, each user's first against second task per objective and
overall), which ``tools/doc_tables.py`` renders into ``docs/option_studies.md``. The paper's numbers
(``PAPER``, transcribed from its Sec. 3.4 and Tables 2-3) stand in ``paper ...`` columns of the
rows whose task the config maps to one of the paper's tasks (``paper_tasks``); a cell is empty
where the paper gives no number.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

OBJECTIVES = ("SSE", "ANG", "SMT")
"""The objectives, in the order of every (3,) array: spatial, angular similarity, smoothness."""

PAPER_TASKS = ("pick & place", "pushing", "erasing")
"""The paper's three tasks (its Fig. 8), in the order of its tables."""

PAPER = {
    "means": {"pick & place": (0.24, 0.46, 0.07), "pushing": (0.27, 0.48, 0.10),
              "erasing": (0.21, 0.36, 0.15), "overall": (0.24, 0.43, 0.11)},
    "covariances": {
        "pick & place": ((0.076, 0.049, -0.011), (0.049, 0.052, -0.011),
                         (-0.011, -0.011, 0.003)),
        "pushing": ((0.111, 0.077, -0.023), (0.077, 0.070, -0.019), (-0.023, -0.019, 0.009)),
        "erasing": ((0.078, 0.072, -0.025), (0.072, 0.081, -0.029), (-0.025, -0.029, 0.016)),
    },
    "overall_variances": (0.088, 0.071, 0.010),
    # Sec. 3.4 names them "pick & place, pushing, and reaching"; its tasks are pick & place,
    # pushing and erasing, so the third is read as erasing.
    "max_distance": {"pick & place": 1.33, "pushing": 1.39, "erasing": 1.31},
    # Sec. 3.4: t-tests of the tasks' means per objective, reported only as p < 0.05 or not.
    "task_tests_significant": {
        ("pick & place", "pushing"): (False, False, True),
        ("pick & place", "erasing"): (False, True, True),
        ("pushing", "erasing"): (False, True, True),
    },
    "users": 20,
    "users_differing": (7, 6, 7),
    "users_differing_all": 4,
    "users_differing_none": 10,
    "mean_of_mean_distances": 0.36,
}
"""The paper's published analysis (Sec. 3.4, Tables 2-3); objectives in ``OBJECTIVES`` order."""

CUBE_DIAGONAL = float(np.sqrt(3.0))
"""The largest distance in the unit cube of preference space (the paper's 1.73)."""


def task_label(task: str, paper_task: str | None) -> str:
    """``task`` with the paper's task it stands in for, e.g. ``task-0 (pick & place)``."""
    return f"{task} ({paper_task})" if paper_task and paper_task != task else task


def _paper_task(tasks: Sequence[str], paper_tasks: Sequence[str | None], task: str
                ) -> str | None:
    i = list(tasks).index(task)
    return paper_tasks[i] if i < len(paper_tasks) else None


def _cells(prefix: str, values: Sequence[float] | None) -> dict[str, float | None]:
    vals = [None] * len(OBJECTIVES) if values is None else [float(v) for v in values]
    return {f"{prefix}{o}": v for o, v in zip(OBJECTIVES, vals, strict=True)}


def analysis_tables(results: dict[str, dict], task_shifts: dict[str, list],
                    paper_tasks: Sequence[str | None] = PAPER_TASKS, alpha: float = 0.05
                    ) -> dict[str, list[dict]]:
    """The rows of the analysis CSVs, per file name.

    Args:
        results: population name -> :func:`analyze` of its selections.
        task_shifts: population name -> the simulated shift of p* in the second task (3,);
            a population missing here (recorded sessions) gets an empty cell.
        paper_tasks: the paper's task each of the selections' tasks stands for, by position
            (``None`` or missing: none; its rows get no paper numbers).
        alpha: the significance level of the per-user tests (``users_differing``).

    Returns:
        ``{"means.csv": rows, "covariances.csv": ..., "spread.csv": ..., "task_tests.csv":
        ..., "first_second.csv": ..., "first_second_users.csv": ...}``, each a list of dicts
        (one per row, the columns in order; ``None`` is an empty cell).
    """
    unknown = [t for t in paper_tasks if t is not None and t not in PAPER_TASKS]
    if unknown:
        raise ValueError(f"paper_tasks names unknown tasks {unknown}; the paper's are "
                         f"{list(PAPER_TASKS)}")
    tables: dict[str, list[dict]] = {k: [] for k in (
        "means.csv", "covariances.csv", "spread.csv", "task_tests.csv", "first_second.csv",
        "first_second_users.csv")}
    for pop, res in results.items():
        def paper_of(task: str, tasks=res["tasks"]) -> str | None:
            return "overall" if task == "overall" else _paper_task(tasks, paper_tasks, task)

        for task, mean in res["means"].items():
            pt = paper_of(task)
            tables["means.csv"].append({"population": pop, "task": task_label(task, pt),
                                        **_cells("", mean),
                                        **_cells("paper ", PAPER["means"].get(pt))})
        for task, cov in res["covariances"].items():
            pt = paper_of(task)
            for j, obj in enumerate(OBJECTIVES):
                if pt == "overall":  # the paper gives the overall variances only
                    paper_row = [PAPER["overall_variances"][j] if k == j else None
                                 for k in range(len(OBJECTIVES))]
                else:
                    paper_row = PAPER["covariances"][pt][j] if pt else None
                row = {"population": pop, "task": task_label(task, pt), "objective": obj,
                       **_cells("", cov[j])}
                for o, v in zip(OBJECTIVES, paper_row or [None] * 3, strict=True):
                    row[f"paper {o}"] = v
                tables["covariances.csv"].append(row)
        for task, dmax in res["max_distance"].items():
            pt = paper_of(task)
            sp = res["spread"][task]
            tables["spread.csv"].append({
                "population": pop, "task": task_label(task, pt), "users": sp["users"],
                "selections": sp["selections"], "distinct selections": sp["distinct"],
                "front points": sp["front_points"], "front diameter": sp["front_diameter"],
                "max distance across users": dmax,
                "paper max distance": PAPER["max_distance"].get(pt),
                "cube diagonal": CUBE_DIAGONAL})
        for (a, b), (_, p) in res["task_tests"].items():
            pa, pb = paper_of(a), paper_of(b)
            sig = PAPER["task_tests_significant"].get((pa, pb)) or \
                PAPER["task_tests_significant"].get((pb, pa))
            row = {"population": pop, "tasks": f"{task_label(a, pa)} vs {task_label(b, pb)}",
                   **_cells("p ", p)}
            for o, s in zip(OBJECTIVES, sig or [None] * 3, strict=True):
                row[f"paper {o}"] = None if s is None else ("p < 0.05" if s else "n.s.")
            tables["task_tests.csv"].append(row)
        n_users = len(res["users"])
        shift = task_shifts.get(pop)
        for j, obj in enumerate(OBJECTIVES):
            tables["first_second.csv"].append({
                "population": pop, "objective": obj,
                "simulated shift of p*": None if shift is None else float(shift[j]),
                "users": n_users, f"users with p < {alpha:g}": int(res["users_differing"][j]),
                "paper users": PAPER["users_differing"][j],
                "mean change (second - first)": float(res["change"][j]),
                "95 % CI low": float(res["change"][j] - res["change_ci"][j]),
                "95 % CI high": float(res["change"][j] + res["change_ci"][j]),
                "mean gap of mean selections": float(res["gap_mean"][j]),
                "max gap": float(res["gap_max"][j]),
                "paired t-test p": float(res["paired_p"][j])})
        d = res["distances"]
        tables["first_second_users.csv"].append({
            "population": pop, "users": n_users, "paper users": PAPER["users"],
            "differing on all three": res["users_differing_all"],
            "paper all three": PAPER["users_differing_all"],
            "differing on none": res["users_differing_none"],
            "paper none": PAPER["users_differing_none"],
            "mean min distance": float(d[:, 0].mean()), "mean max distance":
                float(d[:, 1].mean()), "mean mean distance": float(d[:, 2].mean()),
            "paper mean mean distance": PAPER["mean_of_mean_distances"],
            "mean separability": float(res["separability"].mean()),
            "share separability > 0.75": float(np.mean(res["separability"] > 0.75))})
    return tables
