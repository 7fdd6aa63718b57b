"""The paper's validation study (its Section 2.5, Figs. 7 and 9): users rank five reproductions.

Per task, five reproductions of the demonstration are shown in a random order and ranked from
most to least preferred (a :class:`oracles.Ranking`, complete, no ties): the front's minimum-SSE,
minimum-angular and minimum-jerk extremes, a mix (the front point nearest the ideal corner of
the preference space, the knee) and a non-Pareto one (NP): a reproduction of random weights
that the mix dominates by at least ``np_margin`` on every normalized objective, the nearest such
to the mix (the paper says only "one sub-optimal solution which does not lie on the Pareto
front"; our choice is named and selectable). Rankers are simulated users (Plackett-Luce on
their preference-space utility, :class:`oracles.PreferenceSpaceUser`), people at the labelling
page (``teacher: web``), or a label store recorded earlier (``labels:``).

Statistics as the paper's (it names none beyond p < 0.005 for NP): the mean and median rank of
each role, a Friedman test across the five roles, one-sided Wilcoxon signed-rank tests that NP
ranks worse than each other role (Holm-corrected), and how many rankings put NP last
(binomial test against 1/5). Figure: box plots of the ranks like Fig. 9 (median solid red,
mean dashed blue, whiskers 1.5 IQR).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field
from scipy import stats

from oracles.labels.recording import RecordingTeacher
from oracles.labels.store import LabelStore
from oracles.protocols import ask
from oracles.queries import Option, Ranking
from oracles.simulated.preference_space import PreferenceSpaceUser
from prefenvs.elmap.front import ParetoFront, pareto_front
from prefenvs.elmap.keypoints import KeyPointSet, named_key_points
from prefenvs.elmap.objectives import objectives
from prefenvs.experiments.common.demos import (
    DemoConfig,
    OptimizerConfig,
    load_demo_source,
)
from prefenvs.experiments.config import Seed, StrictModel
from prefenvs.experiments.runs import (
    check_store_path,
    pyplot,
    save_figure,
    start_run_folder,
    write_csv,
    write_summary,
)
from prefenvs.experiments.stats import MIN_N, too_small

ROLES = ("min_sse", "min_angular", "min_jerk", "mix", "non_pareto")
"""The five reproductions of a validation screen."""
ROLE_LABELS = {"min_sse": "Min SSE", "min_angular": "Min ANG", "min_jerk": "Min SMT",
               "mix": "Mix", "non_pareto": "NP"}
STUDY = "validation"


class PopulationConfig(StrictModel):
    """A population of simulated rankers."""

    user_kind: Literal["on_front", "near_front", "uniform"] = "uniform"
    utility: Literal["distance", "shortfall"] = "distance"
    """``distance``: the paper's ||x - p*||; ``shortfall``: only where x is worse than p*."""
    temperature: float = Field(0.05, gt=0)

    @property
    def name(self) -> str:
        """A short label, e.g. ``uniform/distance/0.05``."""
        return f"{self.user_kind}/{self.utility}/{self.temperature:g}"


class ValidationStudyConfig(StrictModel):
    """The paper's validation study."""

    experiment: Literal["validation_study"] = "validation_study"
    tasks: list[DemoConfig] = [DemoConfig(source="synthetic:reach"),
                               DemoConfig(source="synthetic:press")]
    front: OptimizerConfig = OptimizerConfig(n_evals=1000, pop_size=100)
    key_points: KeyPointSet = "paper"
    """``"paper"``: start, end and per-axis extrema (the paper's); ``"ends"``: our departure."""
    np_margin: float = Field(0.1, ge=0, le=1)
    """How much worse than the mix the non-Pareto option is on every normalized objective."""
    role_gap: float | None = Field(0.05, ge=0, le=1)
    """Roles at least this far apart in preference space, so no two options look the same;
    null: the paper's roles even where two share a point (see :func:`validation_options`)."""
    teacher: Literal["simulated", "web"] = "simulated"
    """``simulated``: the population below; ``web``: people at the labelling page (the run's
    label store, served by the runner)."""
    labels: str | None = None
    """A label store of rankings recorded earlier: analyse it instead of asking anyone."""
    labeller: str = ""
    """With ``web``: the labeller id the page's printed URL carries (``&labeller=``); "" lets
    the person type it on the page."""
    n_users: int = Field(10, ge=2, le=100_000)
    """Users per task (the paper had 10 people)."""
    populations: list[PopulationConfig] = [PopulationConfig()]
    """Simulated populations, each a study of its own (``teacher: simulated``)."""
    seed: Seed = 0


def _dominated_candidates(front: ParetoFront, rng: np.random.Generator, n: int = 2000
                          ) -> tuple[np.ndarray, np.ndarray]:
    w = 10.0 ** rng.uniform(-6, 6, (n, 5))
    f = objectives(front.demo, front.elastic_map.reproduce_many(w))
    return w, f


def _role_points(front: ParetoFront, gap: float | None) -> dict[str, int]:
    """Front index per role: the best point on each objective and the knee (the paper's).

    A small front can put two roles on one point (the lowest SSE is also the lowest angular
    error, or the knee is an extreme), and the person then ranks two identical options. With
    a ``gap``, each role in turn is the best point (its objective's minimum; the knee: closest
    to the origin) among the points at least ``gap`` away, in preference space, from the
    points of the roles before it, where any is that far. None keeps the paper's roles as they
    fall.
    """
    best = front.extremes()
    index = {"min_sse": best["sse"], "min_angular": best["angular"], "min_jerk": best["jerk"],
             "mix": best["knee"]}
    if gap is None:
        return index
    p = np.asarray(front.preference, dtype=float)
    score = {"min_sse": front.objectives[:, 0], "min_angular": front.objectives[:, 1],
             "min_jerk": front.objectives[:, 2], "mix": np.linalg.norm(p, axis=1)}
    free = np.ones(len(p), dtype=bool)
    for role in index:
        if not free[index[role]] and free.any():
            index[role] = int(np.argmin(np.where(free, score[role], np.inf)))
        free &= np.linalg.norm(p - p[index[role]], axis=1) >= gap
    return index


def validation_options(front: ParetoFront, np_margin: float = 0.1, seed: int = 0,
                       role_gap: float | None = 0.05) -> dict[str, Option]:
    """The five reproductions of one task, by role (see :data:`ROLES`).

    Args:
        front: the task's Pareto front.
        np_margin: the non-Pareto option is worse than the mix by at least this on every
            normalized objective (lowered in steps of 0.02 when no random reproduction is).
        seed: seed of the random weights the non-Pareto option is drawn from.
        role_gap: smallest preference-space distance between two roles' front points (a
            departure from the paper, which does not say what to do when two roles fall on
            one point; see :func:`_role_points`); None takes the paper's roles as they fall.

    Returns:
        An :class:`oracles.Option` per role; ``meta`` holds the role and, for front points,
        the front index. Preference coordinates are clipped to the unit cube (only the
        non-Pareto option can leave it).
    """
    index = _role_points(front, role_gap)
    w, f = _dominated_candidates(front, np.random.default_rng(seed))
    pref = front.normalize(f)
    mix = front.preference[index["mix"]]
    margin = float(np_margin)
    while True:
        worse = np.all(pref >= mix + margin, axis=1)
        if worse.any() or margin <= 0:
            break
        margin = max(0.0, margin - 0.02)
    if not worse.any():
        raise ValueError("no random reproduction is dominated by the mix option")
    candidates = np.flatnonzero(worse)
    pick = candidates[int(np.argmin(np.linalg.norm(pref[candidates] - mix, axis=1)))]
    options = {
        role: Option(trajectory=front.reproduction(i), objectives=front.objectives[i],
                     preference=np.clip(front.preference[i], 0, 1), weights=front.weights[i],
                     meta={"role": role, "front_index": int(i)})
        for role, i in index.items()
    }
    options["non_pareto"] = Option(
        trajectory=front.elastic_map.reproduce(w[pick]), objectives=f[pick],
        preference=np.clip(pref[pick], 0, 1), weights=w[pick] / w[pick].max(),
        meta={"role": "non_pareto", "margin": margin})
    return options


def validation_query(options: dict[str, Option], order: np.ndarray, task: str,
                     demo: np.ndarray, extra: dict | None = None) -> Ranking:
    """A complete, tie-free ranking of the options in the shown ``order`` (role indices).

    ``extra`` goes into the context (with ``study``, ``task``, ``roles``, ``demonstration``).
    """
    roles = [ROLES[i] for i in order]
    return Ranking(options=tuple(options[r] for r in roles), complete=True, ties=False,
                   context={"study": STUDY, "task": task, "roles": roles,
                            "demonstration": np.asarray(demo).tolist(), **(extra or {})})


def ranks_by_role(query: Ranking, answer) -> np.ndarray:
    """Rank (1 best .. 5 worst) of each role of :data:`ROLES`, shape (5,), from an answer."""
    shown = query.context["roles"]
    r = answer.ranks(len(shown))
    return np.array([r[shown.index(role)] for role in ROLES])


def recorded_ranks(store: LabelStore) -> list[dict]:
    """Every validation ranking in a store: rows {teacher, task, <role>: rank}."""
    rows = []
    for stored in store.answers():
        query = store.get_query(stored.query_id)
        if not isinstance(query, Ranking) or query.context.get("study") != STUDY:
            continue
        ranks = ranks_by_role(query, stored.answer)
        rows.append({"teacher": stored.teacher, "task": query.context.get("task"),
                     **dict(zip(ROLES, ranks.tolist(), strict=True))})
    return rows


def rank_statistics(ranks: np.ndarray) -> dict:
    """The paper's statistics of rankings ``ranks`` (R, 5) by role (columns of :data:`ROLES`).

    Returns:
        ``mean``, ``median`` (5,); ``friedman_p``; ``np_vs`` {role: Holm-corrected one-sided
        Wilcoxon p that NP ranks worse}; ``np_last`` (count), ``np_last_p`` (binomial test
        against 1/5, one-sided); ``n``.
    """
    r = np.asarray(ranks, dtype=np.float64)
    out = {"n": len(r), "mean": r.mean(axis=0), "median": np.median(r, axis=0)}
    out["friedman_p"] = float(stats.friedmanchisquare(*r.T).pvalue) if len(r) >= 2 else np.nan
    npi = ROLES.index("non_pareto")
    raw = {}
    for j, role in enumerate(ROLES):
        if j == npi:
            continue
        diff = r[:, npi] - r[:, j]
        raw[role] = (1.0 if np.all(diff == 0) else
                     float(stats.wilcoxon(r[:, npi], r[:, j], alternative="greater").pvalue))
    order = sorted(raw, key=raw.get)
    holm, running = {}, 0.0
    for k, role in enumerate(order):
        running = max(running, min(1.0, (len(order) - k) * raw[role]))
        holm[role] = running
    out["np_vs"] = holm
    last = int(np.sum(r[:, npi] == r.max(axis=1)))
    out["np_last"] = last
    out["np_last_p"] = float(stats.binomtest(last, len(r), 0.2, alternative="greater").pvalue)
    return out


def plot_ranks(ranks: np.ndarray, path: Path, title: str = "") -> Path:
    """Box plots of the ranks per role like the paper's Fig. 9."""
    fig, ax = pyplot().subplots(figsize=(6.5, 4))
    r = np.asarray(ranks, dtype=np.float64)
    ax.boxplot(r, whis=1.5, showmeans=True, meanline=True,
               medianprops={"color": "red", "linestyle": "-"},
               meanprops={"color": "blue", "linestyle": "--"})
    ax.set_xticks(range(1, len(ROLES) + 1), [ROLE_LABELS[x] for x in ROLES])
    ax.set_xlabel("reproduction (its role)")
    ax.set_ylabel("rank (1 = most preferred)")
    ax.set_ylim(5.4, 0.6)
    ax.set_title(title, fontsize=9)
    return save_figure(fig, Path(path), dpi=100)


def _front_for(task: DemoConfig, config: ValidationStudyConfig) -> tuple[np.ndarray, ParetoFront]:
    demo = load_demo_source(task)
    opt = config.front
    front = pareto_front(demo, n_evals=opt.n_evals, pop_size=opt.pop_size,
                         algorithm=opt.algorithm, seed=opt.seed,
                         key_points=named_key_points(demo, config.key_points),
                         log10_bounds=(opt.log10_low, opt.log10_high),
                         weight_scale=opt.weight_scale)
    return demo, front


def _users(config: ValidationStudyConfig, population: PopulationConfig, front: ParetoFront,
           rng: np.random.Generator) -> list[PreferenceSpaceUser]:
    from prefenvs.experiments.option_study.sessions import draw_preferences

    p = draw_preferences(population.user_kind, front.preference, config.n_users, 0.05, rng)
    return [PreferenceSpaceUser(p[u], temperature=population.temperature,
                                seed=config.seed + u, utility=population.utility)
            for u in range(config.n_users)]


def _ask_rankings(config: ValidationStudyConfig, store: LabelStore, population, web
                  ) -> list[dict]:
    rows = []
    rng = np.random.default_rng(config.seed)
    for t, task in enumerate(config.tasks):
        demo, front = _front_for(task, config)
        options = validation_options(front, config.np_margin, config.seed + t,
                                     config.role_gap)
        if web is not None:
            teachers = [web] * config.n_users
        else:
            teachers = [RecordingTeacher(u, store, teacher_id=f"simulated-user/{i}",
                                         session=population.name)
                        for i, u in enumerate(_users(config, population, front, rng))]
        for i, teacher in enumerate(teachers):
            query = validation_query(options, rng.permutation(len(ROLES)), task.source, demo,
                                     extra={"user": i, "population": getattr(
                                         population, "name", "people")})
            answer = ask(teacher, query)
            who = web.teacher_id if web is not None else f"user-{i}"  # a person: human:<id>
            rows.append({"population": getattr(population, "name", "people"),
                         "teacher": who, "task": task.source,
                         **dict(zip(ROLES, ranks_by_role(query, answer).tolist(),
                                    strict=True))})
    return rows


def run_validation_study(config: ValidationStudyConfig, out_dir: Path, verbose: int = 1
                         ) -> Path:
    """Run the study (or analyse recorded rankings) into a run folder."""
    out = start_run_folder(out_dir, config)
    groups: dict[str, list[dict]] = {}
    if config.labels is not None:
        with LabelStore(config.labels, create=False) as store:
            groups[f"rankings recorded in `{config.labels}`"] = recorded_ranks(store)
    else:
        with LabelStore(check_store_path(out / "labels.sqlite")) as store:
            if config.teacher == "web":
                from prefenvs.experiments.common.people import person_teacher

                web = person_teacher("web", store, labeller=config.labeller)
                groups[f"{config.n_users} rankings per task at the labelling page"] = (
                    _ask_rankings(config, store, None, web))
                web.close()
            else:
                for population in config.populations:
                    groups[f"{config.n_users} simulated users per task, {population.name} "
                           "(p* kind/utility/Luce temperature)"] = _ask_rankings(
                        config, store, population, None)
    lines: list[str] = ["# Validation study (the paper's Fig. 9)", ""]
    all_rows = []
    for g, (source, rows) in enumerate(groups.items()):
        if not rows:
            raise ValueError(f"no validation rankings to analyse ({source})")
        all_rows += rows
        ranks = np.array([[r[role] for role in ROLES] for r in rows])
        figure = plot_ranks(ranks, out / f"ranks_{g}.png", title=source)
        lines += [*validation_markdown(rank_statistics(ranks), source,
                                       len({r["teacher"] for r in rows})), "",
                  f"![ranks]({figure.name})", ""]
    write_csv(out / "ranks.csv", all_rows)
    write_summary(out / "summary.md", lines)
    if verbose:
        print("\n".join(lines))
    return out


def validation_markdown(s: dict, source: str, teachers: int | None = None) -> list[str]:
    """Summary lines of :func:`rank_statistics`' output.

    ``teachers``: how many distinct teacher ids (for people: labeller ids) gave the rankings;
    one person who ranked twice is one person. Below :data:`~prefenvs.experiments.stats.MIN_N`
    rankings no p-value is shown.
    """
    who = "" if teachers is None else (
        f" by {teachers} distinct {'labeller' if source.endswith('page') else 'teacher'} "
        f"id{'s' if teachers != 1 else ''}")
    tested = s["n"] >= MIN_N
    lines = [f"## {source}", "", f"{s['n']} rankings of five reproductions{who}.", "",
             "| role | mean rank | median rank | NP worse than it (Holm p) |",
             "|---|---|---|---|"]
    for j, role in enumerate(ROLES):
        p = s["np_vs"].get(role)
        lines.append(f"| {ROLE_LABELS[role]} | {s['mean'][j]:.2f} | {s['median'][j]:.1f} | "
                     + ("-" if p is None else f"{p:.2g}" if tested else f"n < {MIN_N}") + " |")
    last = f"NP ranked last in {s['np_last']} of {s['n']} rankings"
    if tested:
        lines += ["", f"Friedman test across roles: p = {s['friedman_p']:.2g}. {last} "
                  f"(binomial test against 1/5, one-sided p = {s['np_last_p']:.2g}); the "
                  "paper: 8 of 10, p < 0.005."]
    else:
        lines += ["", f"{last}; no tests ({too_small(s['n'], 'rankings')}); the paper: 8 of "
                  "10, p < 0.005."]
    return lines
