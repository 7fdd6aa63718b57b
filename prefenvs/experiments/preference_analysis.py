"""The paper's preference analysis (its Section 3.3, Tables 2-3, Figs. 10-11).

From option sessions, simulated here or recorded at the labelling page (a label store), each
user's *preference selections* (the preference coordinates of every executed option, as the
paper's Fig. 10 plots "all user preference selections") and final estimate per task, then:

- Table 2 / 3: per-task and overall means and covariances of the selections, per objective;
- the distances between tasks: per objective, the mean and maximum over users of
  |mean selection in task a - in task b|, and per user the minimum, maximum and mean
  Euclidean distance between the selections of the two tasks (Fig. 11, right);
- t-tests: paired over users (``scipy.stats.ttest_rel`` of each user's mean selection in two
  tasks) per objective, and per user Welch's t-test of the selections of two tasks
  (``ttest_ind``), counting the users with p < 0.05 per objective (the paper's 7 / 6 / 7);
- separability (Fig. 11): per user, the selections of both tasks projected on two principal
  components (scikit-learn ``PCA``) and a linear support-vector classifier (``SVC``) told to
  separate the tasks; its leave-one-out accuracy (0.5 = inseparable) and a figure for four
  users with the classifier's regions as background.

A simulated population with a task-dependent shift of p* (``task_shift``) against one without
shows that the analysis finds a shift that is there and none where there is none.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, field_validator
from scipy import stats

from oracles.labels.recording import RecordingTeacher
from oracles.labels.store import LabelStore
from oracles.queries import Choice
from oracles.simulated.preference_space import PreferenceSpaceUser
from prefenvs.envs.option_selection.env import OptionSelectionEnv
from prefenvs.experiments.config import DemoConfig, OptimizerConfig, Seed, StrictModel
from prefenvs.experiments.front import load_demo_source
from prefenvs.experiments.option_study import (
    PresenterName,
    SpaceConfig,
    _front_kwargs,
    draw_preferences,
    run_session,
)
from prefenvs.experiments.registry import register_experiment
from prefenvs.experiments.runs import (
    pyplot,
    save_figure,
    start_run_folder,
    write_csv,
    write_summary,
)
from prefenvs.experiments.stats import MIN_N, too_small

OBJECTIVES = ("SSE", "ANG", "SMT")


@dataclass
class Selections:
    """Preference selections of users over tasks."""

    points: dict[tuple[str, str], np.ndarray]
    """(user, task) -> selections, shape (s, 3), in the unit cube."""
    tasks: list[str]
    """The task names, in order."""

    @property
    def users(self) -> list[str]:
        """Users with selections in every task."""
        users = sorted({u for u, _ in self.points})
        return [u for u in users if all((u, t) in self.points for t in self.tasks)]


def selections_from_store(store: LabelStore) -> Selections:
    """The executed options of every recorded option session in a store.

    Simulated sessions name their tasks ``task-0``, ``task-1``, ... (the config's order).

    An execution is an answer (not "back") to a refined-screen :class:`oracles.Choice`; its
    option's ``preference`` is the selection, the answer's teacher the user and the query's
    ``context["task"]`` the task.
    """
    points: dict[tuple[str, str], list[np.ndarray]] = {}
    tasks: list[str] = []
    for stored in store.answers():
        query = store.get_query(stored.query_id)
        if not isinstance(query, Choice) or query.screen != "refined" or stored.answer.back:
            continue
        pref = query.options[stored.answer.index].preference
        if pref is None:
            continue
        task = str(query.context.get("task", "task"))
        if task not in tasks:
            tasks.append(task)
        points.setdefault((stored.teacher, task), []).append(np.asarray(pref))
    return Selections({k: np.stack(v) for k, v in points.items()}, tasks)


def pca_2d(x: np.ndarray) -> np.ndarray:
    """Projection of points (s, 3) on their first two principal components, (s, 2)."""
    from sklearn.decomposition import PCA

    return PCA(n_components=2).fit_transform(np.asarray(x, dtype=np.float64))


def separability(a: np.ndarray, b: np.ndarray) -> float:
    """Cross-validated accuracy of a linear SVC telling selections ``a`` (s, 3) from ``b``.

    Both are projected together on two principal components first (as the paper's Fig. 11),
    then a linear SVC is fitted on the standardized components; the accuracy is over
    stratified k-fold splits (k = min(5, smaller class), shuffled, seed 0; leave-one-out would
    score an inseparable pair 0, not 0.5). 0.5 is chance (no shift between
    the tasks), 1 a perfect split; identical selections score 0.5.
    """
    from sklearn.model_selection import StratifiedKFold, cross_val_score

    x = np.vstack([a, b])
    y = np.r_[np.zeros(len(a)), np.ones(len(b))]
    if np.ptp(x, axis=0).max() == 0:
        return 0.5
    x = pca_2d(x)
    k = int(min(5, len(a), len(b)))
    if k < 2:
        raise ValueError(f"need at least 2 selections per task, got {len(a)} and {len(b)}")
    folds = StratifiedKFold(k, shuffle=True, random_state=0)
    return float(cross_val_score(_svc(), x, y, cv=folds).mean())


def _svc():
    """A linear SVC on standardized components (unscaled, C=1 would flatten spreads of 0.1)."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    return make_pipeline(StandardScaler(), SVC(kernel="linear", C=1.0))


def analyze(sel: Selections, alpha: float = 0.05) -> dict:
    """Tables 2-3, distances, t-tests and separability between the first two tasks."""
    users, tasks = sel.users, sel.tasks
    if len(tasks) < 2 or len(users) < 2:
        raise ValueError(f"need >= 2 tasks and >= 2 users with selections in each, got "
                         f"{len(tasks)} tasks, {len(users)} users")
    t0, t1 = tasks[:2]
    by_task = {t: np.vstack([sel.points[(u, t)] for u in users]) for t in tasks}
    allpts = np.vstack(list(by_task.values()))
    means = {t: v.mean(axis=0) for t, v in by_task.items()} | {"overall": allpts.mean(axis=0)}
    covs = {t: np.cov(v.T) for t, v in by_task.items()} | {"overall": np.cov(allpts.T)}
    m0 = np.stack([sel.points[(u, t0)].mean(axis=0) for u in users])
    m1 = np.stack([sel.points[(u, t1)].mean(axis=0) for u in users])
    gap = np.abs(m1 - m0)
    paired = stats.ttest_rel(m0, m1, axis=0)
    per_user_p = np.array([stats.ttest_ind(sel.points[(u, t0)], sel.points[(u, t1)], axis=0,
                                           equal_var=False).pvalue for u in users])
    per_user_p = np.nan_to_num(per_user_p, nan=1.0)  # constant selections: no evidence
    dist = []
    for u in users:
        d = np.linalg.norm(sel.points[(u, t0)][:, None] - sel.points[(u, t1)][None], axis=2)
        dist.append((d.min(), d.max(), d.mean()))
    sep = np.array([separability(sel.points[(u, t0)], sel.points[(u, t1)]) for u in users])
    return {
        "users": users, "tasks": tasks, "means": means, "covariances": covs,
        "gap_mean": gap.mean(axis=0), "gap_max": gap.max(axis=0),
        "paired_t": paired.statistic, "paired_p": paired.pvalue,
        "users_differing": (per_user_p < alpha).sum(axis=0),
        "users_differing_all": int(np.all(per_user_p < alpha, axis=1).sum()),
        "users_differing_none": int(np.all(per_user_p >= alpha, axis=1).sum()),
        "distances": np.array(dist), "separability": sep,
    }


def plot_selections(sel: Selections, path: Path) -> Path:
    """Fig. 10: every selection in preference space by task, and each objective's histogram."""
    fig = pyplot().figure(figsize=(12, 4))
    ax = fig.add_subplot(1, 4, 1, projection="3d")
    for t in sel.tasks:
        p = np.vstack([v for (_, task), v in sel.points.items() if task == t])
        ax.scatter(*p.T, s=8, label=t)
    ax.set_xlabel("SSE (normalized)")
    ax.set_ylabel("ANG (normalized)")
    ax.set_zlabel("SMT (normalized)")
    ax.legend(fontsize=7)
    for j, name in enumerate(OBJECTIVES):
        a = fig.add_subplot(1, 4, j + 2)
        for t in sel.tasks:
            p = np.vstack([v for (_, task), v in sel.points.items() if task == t])
            a.hist(p[:, j], bins=np.linspace(0, 1, 11), alpha=0.5, label=t)
        a.set_title(name, fontsize=9)
        a.set_xlabel(f"{name} (preference coordinate, 0 = best)", fontsize=8)
        a.set_ylabel("selections")
    return save_figure(fig, Path(path), dpi=90)


def plot_separability(sel: Selections, users: list[str], path: Path) -> Path:
    """Fig. 11: per user, both tasks' selections on two principal components.

    The background shows the regions of a linear SVC fitted to tell the tasks apart.
    """
    t0, t1 = sel.tasks[:2]
    fig, axes = pyplot().subplots(1, len(users), figsize=(3.2 * len(users), 3), squeeze=False)
    for ax, u in zip(axes[0], users, strict=True):
        a, b = sel.points[(u, t0)], sel.points[(u, t1)]
        x = pca_2d(np.vstack([a, b]))
        y = np.r_[np.zeros(len(a)), np.ones(len(b))]
        lo, hi = x.min(axis=0) - 0.1, x.max(axis=0) + 0.1
        gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 80), np.linspace(lo[1], hi[1], 80))
        if len(np.unique(y)) == 2 and np.ptp(x) > 0:
            svc = _svc().fit(x, y)
            z = svc.predict(np.c_[gx.ravel(), gy.ravel()]).reshape(gx.shape)
            ax.contourf(gx, gy, z, levels=[-0.5, 0.5, 1.5], colors=["#cfe8cf", "#efcfef"])
        ax.scatter(*x[y == 0].T, c="green", s=14, label=t0)
        ax.scatter(*x[y == 1].T, c="magenta", s=14, label=t1)
        ax.set_title(u, fontsize=8)
        ax.set_xlabel("principal component 1 (unitless)", fontsize=7)
        ax.set_ylabel("principal component 2 (unitless)", fontsize=7)
    axes[0][0].legend(fontsize=7)
    return save_figure(fig, Path(path), dpi=90)


class AnalysisPopulation(StrictModel):
    """A simulated population for the analysis."""

    name: str = "shift"
    user_kind: Literal["on_front", "near_front", "uniform"] = "on_front"
    task_shift: list[float] = [0.0, 0.0, 0.0]
    """Added to every user's p* (clipped to the cube) from the second task on."""
    temperature: float = Field(0.05, gt=0)

    @field_validator("task_shift")
    @classmethod
    def _three(cls, v: list[float]) -> list[float]:
        if len(v) != 3 or any(abs(x) > 1 for x in v):
            raise ValueError(f"task_shift must be 3 values in [-1, 1], got {v}")
        return v


class PreferenceAnalysisConfig(StrictModel):
    """The paper's preference analysis."""

    experiment: Literal["preference_analysis"] = "preference_analysis"
    tasks: list[DemoConfig] = [DemoConfig(source="synthetic:reach"),
                               DemoConfig(source="synthetic:press")]
    front: OptimizerConfig = OptimizerConfig(n_evals=1000, pop_size=100)
    space: SpaceConfig = SpaceConfig()
    presenter: PresenterName = "paper"
    executions: int = Field(10, ge=2, le=1000)
    """Executions (selections) per user and task."""
    n_users: int = Field(20, ge=2, le=10_000)
    populations: list[AnalysisPopulation] = [
        AnalysisPopulation(name="shift", task_shift=[0.0, 0.0, 0.3]),
        AnalysisPopulation(name="none", task_shift=[0.0, 0.0, 0.0])]
    labels: str | None = None
    """A label store of recorded option sessions: analyse it instead of simulating."""
    alpha: float = Field(0.05, gt=0, lt=1)
    seed: Seed = 0


def simulate_selections(config: PreferenceAnalysisConfig, population: AnalysisPopulation,
                        store: LabelStore) -> Selections:
    """Option sessions of a simulated population over the config's tasks, recorded in a store."""
    demos = [load_demo_source(t) for t in config.tasks]
    env = OptionSelectionEnv(demos[0], presenter=config.presenter,
                             executions=config.executions,
                             front_kwargs=_front_kwargs(config.front),
                             **config.space.env_kwargs())
    env.reset(seed=config.seed)
    rng = np.random.default_rng(config.seed)
    p_stars = draw_preferences(population.user_kind, env.front.preference, config.n_users,
                               0.05, rng)
    names = [f"task-{t}" for t in range(len(config.tasks))]
    points: dict[tuple[str, str], np.ndarray] = {}
    for u, p in enumerate(p_stars):
        uid = f"{population.name}/user-{u}"
        for t, (demo, name) in enumerate(zip(demos, names, strict=True)):
            shift = np.asarray(population.task_shift) if t > 0 else np.zeros(3)
            user = PreferenceSpaceUser(np.clip(p + shift, 0, 1),
                                       temperature=population.temperature,
                                       seed=config.seed * 7919 + u * 31 + t)
            teacher = RecordingTeacher(user, store, teacher_id=uid, session=population.name)
            records = run_session(env, teacher, seed=config.seed * 7919 + u if t == 0 else None,
                                  options={"demonstration": demo, "task": name,
                                           "forget": t == 0})
            points[(uid, name)] = np.stack([r.executed_point for r in records])
    return Selections(points, names)


def analysis_markdown(res: dict, title: str) -> list[str]:
    """Summary lines of :func:`analyze`'s output."""
    t0, t1 = res["tasks"][:2]
    lines = [f"## {title}", "", f"{len(res['users'])} users; tasks {', '.join(res['tasks'])}.",
             "", "Table 2 (means of the selections; lower = stronger preference):", "",
             "| | " + " | ".join(OBJECTIVES) + " |", "|---|---|---|---|"]
    for name, m in res["means"].items():
        lines.append(f"| {name} | " + " | ".join(f"{v:.3f}" for v in m) + " |")
    lines += ["", "Table 3 (covariances):", "", "| task | | " + " | ".join(OBJECTIVES) + " |",
              "|---|---|---|---|---|"]
    for name, c in res["covariances"].items():
        for j, o in enumerate(OBJECTIVES):
            lines.append(f"| {name if j == 0 else ''} | {o} | "
                         + " | ".join(f"{v:.3f}" for v in c[j]) + " |")
    d = res["distances"]
    lines += ["", f"Between {t0} and {t1}:", "",
              "| | " + " | ".join(OBJECTIVES) + " |", "|---|---|---|---|",
              "| mean over users of the gap of mean selections | "
              + " | ".join(f"{v:.3f}" for v in res["gap_mean"]) + " |",
              "| max over users | " + " | ".join(f"{v:.3f}" for v in res["gap_max"]) + " |",
              "| paired t-test p (users' means) | "
              + " | ".join(f"{v:.2g}" if len(d) >= MIN_N else too_small(len(d), "users")
                           for v in res["paired_p"]) + " |",
              "| users with p < alpha (Welch, own selections) | "
              + " | ".join(str(int(v)) for v in res["users_differing"]) + " |", "",
              f"Users differing on all three: {res['users_differing_all']}; on none: "
              f"{res['users_differing_none']}. Per-user distances between the tasks' "
              f"selections: min {d[:, 0].mean():.3f}, max {d[:, 1].mean():.3f}, mean "
              f"{d[:, 2].mean():.3f} (averages over users; the cube's diagonal is 1.73). "
              f"PCA + linear SVC separability (cross-validated accuracy, 0.5 = none): mean "
              f"{res['separability'].mean():.2f}, {np.mean(res['separability'] > 0.75):.0%} "
              "of users above 0.75."]
    return lines


def run_preference_analysis(config: PreferenceAnalysisConfig, out_dir: Path,
                            verbose: int = 1) -> Path:
    """Run (or read) the sessions and write the analysis into a run folder."""
    out = start_run_folder(out_dir, config)
    groups: dict[str, Selections] = {}
    if config.labels is not None:
        with LabelStore(config.labels, create=False) as store:
            groups[f"recorded sessions in `{config.labels}`"] = selections_from_store(store)
    else:
        with LabelStore(out / "labels.sqlite") as store:
            for pop in config.populations:
                groups[f"{pop.name}: task shift {pop.task_shift}, {pop.user_kind} p*, "
                       f"Luce {pop.temperature:g}"] = simulate_selections(config, pop, store)
    lines = ["# Preference analysis (the paper's Tables 2-3, Figs. 10-11)", "",
             f"Selections: the executed options, {config.executions} per user and task "
             f"({config.presenter} presenter)." if config.labels is None else "", ""]
    rows = []
    for g, (title, sel) in enumerate(groups.items()):
        res = analyze(sel, config.alpha)
        lines += [*analysis_markdown(res, title), "",
                  f"![selections]({plot_selections(sel, out / f'selections_{g}.png').name})",
                  f"![separability]({plot_separability(sel, res['users'][:4], out / f'separability_{g}.png').name})",  # noqa: E501
                  ""]
        rows += [{"group": title, "user": u, "separability": float(s),
                  **{f"dist_{k}": float(v) for k, v in zip(("min", "max", "mean"), dd,
                                                           strict=True)}}
                 for u, s, dd in zip(res["users"], res["separability"], res["distances"],
                                     strict=True)]
    write_csv(out / "users.csv", rows)
    write_summary(out / "summary.md", lines)
    if verbose:
        print("\n".join(lines))
    return out


register_experiment("preference_analysis", PreferenceAnalysisConfig, run_preference_analysis,
                    "the paper's preference analysis: tables, t-tests, PCA + SVC separability")
