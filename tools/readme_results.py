"""Write the README's Results section from the committed CSVs; ``--check`` fails on drift.

Every number of the section is computed here from a committed file (``docs/results/``,
``bench/results/``), in the words of the verdicts (``better``/``worse`` only for a
difference that matters, :func:`prefenvs.experiments.stats.verdict`), with its n and CI.
The section lies between ``<!-- results: tools/readme_results.py -->`` and
``<!-- /results -->``; ``tests/test_readme_results.py`` runs ``--check`` and checks that the
Results heading holds nothing else.

``python tools/readme_results.py`` rewrites the section; ``--check`` exits 1 when it differs.
"""

from __future__ import annotations

import argparse
import re
import sys
import textwrap
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from prefenvs.experiments.claims import HELD, seed_span  # noqa: E402
from prefenvs.experiments.stats import mean_ci, rank_sum_test  # noqa: E402
from tools.results_tables import read_csv  # noqa: E402

README = ROOT / "README.md"
RESULTS = ROOT / "docs" / "results"
BENCH = ROOT / "bench" / "results"
BLOCK = re.compile(r"(<!-- results: tools/readme_results.py -->\n)(.*?)(<!-- /results -->)", re.S)


def _diff(t: dict[str, str], digits: int = 2) -> str:
    """``+0.56 [+0.21, +0.90]``."""
    f = f"+.{digits}f"
    return (f"{float(t['mean_diff']):{f}} [{float(t['ci_low']):{f}}, "
            f"{float(t['ci_high']):{f}}]")


def _p(value: str | float) -> str:
    v = float(value)
    return f"{v:.2g}" if v >= 0.001 else f"{v:.0e}"


def cup_and_ball() -> str:
    """Study 2: hit ratio of ratings (PIBB) against preferences (random optimization)."""
    rows = read_csv(RESULTS / "cup_study2" / "metrics.csv")
    by: dict[str, list[float]] = {}
    for r in rows:
        by.setdefault(r["condition"], []).append(float(r["hit_ratio"]))
    a, b = by["absolute"], by["preference"]
    (ma, ha), (mb, hb) = (tuple(float(x) for x in mean_ci(v)) for v in (a, b))
    _, _, p = rank_sum_test(a, b)
    momentum = {t["comparison"]: t for t in read_csv(RESULTS / "cup_study1_momentum" / "tests.csv")
                }["momentum-vs-camera-only"]
    starts = read_csv(RESULTS / "cup_study1_starts" / "tests.csv")
    (pooled,) = [t for t in starts if t["comparison"] == "pooled"]
    return (f"- **Cup-and-ball** ([cup-and-ball](docs/cup_and_ball.md)): the paper's Study 2 "
            f"direction holds with simulated teachers: star ratings (PIBB) reach a hit ratio of "
            f"{ma:.3f} [{ma - ha:.3f}, {ma + ha:.3f}] against {mb:.3f} [{mb - hb:.3f}, "
            f"{mb + hb:.3f}] for preferences (random optimization), n = {len(a)} and {len(b)} "
            f"runs, rank-sum p = {_p(p)}. Study 1's direction (preferences ahead) does not "
            f"hold with the simulated raters, and two tests of why found no reversal: a "
            f"comparer that also sees the ball's momentum is `{momentum['verdict']}` to the "
            f"camera-only one ({_diff(momentum, 3)} hit ratio, n = {momentum['n']}), and from "
            f"{len(starts) - 1} starts the learners were not chosen on ratings stay `"
            f"{'`/`'.join(sorted({t['verdict'] for t in starts if t['comparison'] != 'pooled'}))}"
            f"` (pooled {_diff(pooled, 3)}, n = {pooled['n']} pairs); that random "
            f"optimization sits below the paper's under the camera stays untested.")


def pebble() -> str:
    """Button-press (one seed) and the anchor against imitation's PreferenceComparisons."""
    rows = read_csv(RESULTS / "pebble_buttonpress_30k" / "metrics.csv")
    last = {r["learner"]: r for r in rows
            if int(r["timestep"]) == max(int(x["timestep"]) for x in rows)}
    seeds = {r["seed"] for r in rows}
    b100 = read_csv(BENCH / "pebble_labels_b100_tests.csv")[0]
    small = {int(t["budget"]): t for t in read_csv(BENCH / "pebble_labels_tests.csv")}
    t200 = small[200]
    steps = max(int(r["timestep"]) for r in rows)
    return (f"- **PEBBLE** ([PEBBLE](docs/pebble.md)): at {steps // 1000}k steps on button-press "
            f"with "
            f"B-Pref's settings (**n = {len(seeds)} seed**, so no interval) PEBBLE's success "
            f"rate is {float(last['pebble']['success_rate']):.1f} where SAC on the true reward "
            f"reaches {float(last['sac']['success_rate']):.1f} (the paper's curves run ten to "
            f"a hundred times longer). Beside imitation's `PreferenceComparisons` on Pendulum "
            f"(same SAC, steps and labels) PEBBLE is `{b100['verdict']}` at {b100['budget']} "
            f"labels (normalized return {_diff(b100)}, p = {_p(b100['p_holm'])}, n = "
            f"{b100['n']} seeds) and `{t200['verdict']}` at {t200['budget']} ({_diff(t200)}, "
            f"n = {t200['n']}); one run each, not replicated on held-out seeds.")


def _ladder_counts(tests: list[dict[str, str]]) -> str:
    counts = {v: sum(t["verdict"] == v for t in tests)
              for v in ("better", "worse", "negligible", "equivalent", "undecided")}
    return ", ".join(f"{n} {v}" for v, n in counts.items())


def _claims(rows: list[dict[str, str]], claims: tuple[str, ...] = ("better", "worse")) -> str:
    """``"2 of 2 held (0 with the same verdict)"`` over the rows of those claims."""
    mine = [r for r in rows if r["claim"] in claims]
    held = sum(r["status"] in HELD for r in mine)
    same = sum(r["status"] == "held" for r in mine)
    return f"{held} of {len(mine)} held ({same} with the same verdict)"


def reward_learning() -> str:
    """The ladder's verdicts, and what the converged check and its replication found."""
    tests = [t for t in read_csv(RESULTS / "reward_learning_ladder" / "tests.csv")
             if t["family"] == "primary"]
    told = {(t["task"].split("/")[-1], t["kind"], t["verdict"]) for t in tests
            if t["verdict"] in ("better", "worse")}
    named = "; ".join(f"{kind} {verdict} on {task}" for task, kind, verdict in sorted(told))
    config = yaml.safe_load((RESULTS / "reward_learning_ladder" / "config.yaml").read_text())
    mobp = [t for t in tests if t["task"] == "prefenvs/MO-ButtonPress-v0" and t["kind"] ==
            "rating" and t["teacher"] == "oracle" and t["ladder"] == "labels"
            and float(t["budget"]) == max(config["budgets"])]
    (rating,) = mobp
    text = (f"- **Feedback kinds, reward quality first** ([reward learning]"
            f"(docs/reward_learning.md)): the same reward ensemble trained from each kind of "
            f"answer and scored on held-out segments. The ladder ({min(config['budgets'])} to "
            f"{max(config['budgets']):,} answers and {min(config['person_minutes']):g} to "
            f"{max(config['person_minutes']):g} person-minutes, {len(config['teachers'])} "
            f"B-Pref teachers, {len(config['tasks'])} tasks, n = {len(config['seeds'])} "
            f"seeds, one pool, fits capped at {config['reward']['max_minibatches']} "
            f"minibatches), Spearman against comparisons with +-"
            f"{config['effect_of_interest']['spearman']:g} the smallest difference of "
            f"interest: of {len(tests)} tests, {_ladder_counts(tests)}. The differences that "
            f"matter at that capped fit, in some cells: {named} (outside Pendulum neither "
            f"checked converged nor on held-out seeds). The ratings' lead on MO-ButtonPress "
            f"({_diff(rating, 3)} at {max(config['budgets']):,} oracle answers) is "
            f"`{rating['verdict']}`.")
    converged = RESULTS / "reward_learning_converged"
    if (converged / "tests.csv").is_file():
        fit = read_csv(RESULTS / "reward_learning_ladder" / "fit_check_claims.csv")
        rep = read_csv(converged / "replication_claims.csv")
        ctests = [t for t in read_csv(converged / "tests.csv") if t["family"] == "primary"]
        ctold = {(t["task"].split("/")[-1], t["kind"], t["verdict"]) for t in ctests
                 if t["verdict"] in ("better", "worse")}
        cnamed = "; ".join(f"{kind} {verdict} on {task}" for task, kind, verdict in sorted(ctold))
        fit_same = [r for r in fit if r["claim"] in ("better", "worse")]
        became = sorted({r["other_verdict"] for r in fit_same if r["status"] != "held"})
        held_out = read_csv(converged / "replication" / "metrics.csv")
        seeds = seed_span({int(r["seed"]) for r in held_out})
        pools = sorted({int(r["pool_seed"]) for r in held_out})
        rest = _claims(rep, ("negligible", "equivalent"))
        text += (f" **With fits run to convergence** (Pendulum, oracle teacher, the same "
                 f"seeds and pool, every fit at the training target), of the ladder's "
                 f"{len(fit_same)} `better`/`worse` claims in the cells it tested "
                 f"{sum(r['status'] == 'held' for r in fit_same)} keep their verdict"
                 + (f" and the others are now `{'`/`'.join(became)}`" if became else "")
                 + f". Converged, of {len(ctests)} tests {_ladder_counts(ctests)}"
                 + (f" ({cnamed})" if cnamed else "") + f". On held-out seeds {seeds} and "
                 f"pools {pools}, the converged run's `better`/`worse` claims: {_claims(rep)}; "
                 f"its `negligible`/`equivalent` ones: {rest}.")
    return text


def policies() -> str:
    """Tier 2: PrefPPO on CartPole, PEBBLE on Pendulum."""
    cart = {t["kind"]: t for t in read_csv(RESULTS / "feedback_kinds_cartpole_100k" / "tests.csv")}
    (noisy,) = read_csv(RESULTS / "feedback_kinds_cartpole_100k_noisy" / "tests.csv")
    pend = {(t["ladder"], int(t["budget"]), t["kind"]): t
            for t in read_csv(RESULTS / "feedback_kinds_pendulum" / "tests.csv")}
    r, c, k = cart["rating"], cart["choice"], cart["ranking"]
    setup = yaml.safe_load((RESULTS / "feedback_kinds_cartpole_100k" / "config.yaml")
                           .read_text())
    c20, c100 = pend[("labels", 20, "choice")], pend[("labels", 100, "choice")]
    r100 = pend[("labels", 100, "rating")]
    minutes = [t for key, t in pend.items() if key[0] == "minutes"]
    assert not any(t["verdict"] in ("better", "worse") for t in minutes)
    return (f"- **Feedback kinds with policies** ([feedback kinds](docs/feedback_kinds.md)), "
            f"normalized return against comparisons, +-0.1 the smallest difference of "
            f"interest: PrefPPO on CartPole ({setup['total_timesteps'] // 1000}k steps, "
            f"{setup['budgets'][0]} answers, n = {r['n']} seeds): "
            f"ratings are `{r['verdict']}` ({_diff(r)}, Holm p = {_p(r['p_holm'])}; under "
            f"B-Pref's noisy teacher `{noisy['verdict']}` too, {_diff(noisy)}, sequential "
            f"p = {_p(noisy['p_sequential'])} over its {noisy['looks']} looks), choices and "
            f"rankings of 4 `{c['verdict']}` (equivalent within +-{float(c['tost_margin']):.2f} "
            f"and +-{float(k['tost_margin']):.2f}). PEBBLE (SAC) on Pendulum (n = {c20['n']}): "
            f"the best-of-4 choice is `{c20['verdict']}` at 20 answers ({_diff(c20)}, Holm "
            f"p = {_p(c20['p_holm'])}) and `{c100['verdict']}` at 100; ratings at 100 are "
            f"`{r100['verdict']}` ({_diff(r100)}, Holm p = {_p(r100['p_holm'])}); per "
            f"person-minute no kind is better or worse." + _tier2_replication())


def _tier2_replication() -> str:
    """What the declared held-out replication of the CartPole claim found, if committed."""
    path = RESULTS / "feedback_kinds_cartpole_100k" / "replication_claims.csv"
    if not path.is_file():
        return " No held-out replication of tier 2 has run."
    (claim,) = [r for r in read_csv(path) if r["kind"] == "rating"]
    held_out = read_csv(RESULTS / "feedback_kinds_cartpole_100k_replication" / "metrics.csv")
    seeds = seed_span({int(r["seed"]) for r in held_out})
    return (f" On held-out seeds {seeds} (declared before they ran) the CartPole ratings "
            f"claim is `{claim['status']}`: `{claim['other_verdict']}`, "
            f"{float(claim['other_mean_diff']):+.2f} [{float(claim['other_ci_low']):+.2f}, "
            f"{float(claim['other_ci_high']):+.2f}], n = {claim['other_n']}; the Pendulum "
            f"claims have no held-out run yet.")


def prefppo() -> str:
    """PrefPPO's CartPole figure: in sample (the 5 seeds its schedule was chosen on), and out."""
    summary = {r["learner"]: r for r in read_csv(BENCH / "prefppo_cartpole_summary.csv")}
    chosen = summary["PrefPPO (scripted teacher)"]
    ppo = float(summary["PPO (true reward)"]["final_return_mean"])
    runs = [r for r in read_csv(RESULTS / "feedback_kinds_cartpole_100k" / "metrics.csv")
            if r["kind"] == "comparison"]
    at_max = sum(float(r["eval_return"]) >= ppo for r in runs)
    return (f"- **Discrete actions** ([PrefPPO](docs/prefppo.md)): PrefPPO (PPO on the learned "
            f"reward) runs on CartPole and continuous tasks with every feedback kind. With "
            f"{chosen['labels']} scripted comparisons and {int(chosen['env_steps']) // 1000}k "
            f"steps it reached PPO's return of {ppo:.0f} on "
            f"{chosen['seeds']} of {chosen['seeds']} seeds, the seeds its schedule was chosen "
            f"on (in sample); on the {len(runs)} seeds of the feedback-kinds run with the same "
            f"settings "
            f"it reaches {ppo:.0f} on {at_max} of {len(runs)}.")


STATIC_HEAD = """\
Each result's command, size, table and figure are in the manual page it links to; every
number below is generated from a committed CSV by `tools/readme_results.py`. "Better" and
"worse" mean told apart after correction and not shown smaller than the declared smallest
difference of interest; "negligible" is a real difference inside it.

- **Presenters** ([skill model](docs/skill_model.md#presenters-judged-on-every-kind-of-user)):
  our information-gain presenter recovers a user's preference in fewer executions than the
  paper's on users whose preference lies on or near the front; off the front both are tied.
- **The paper's studies** ([option studies](docs/option_studies.md)): simulated users do not
  rank the non-Pareto option last as the paper's people did; whether people do is a question for
  recorded labels."""

STATIC_TAIL = """\
- **All results with their data** ([results](docs/results.md))."""


def mosaic() -> str:
    """Tier 1 of MOSAIC's question: its reward against Preference's on fixed pools."""
    tests = [t for t in read_csv(RESULTS / "mosaic_rewards" / "tests.csv")
             if t["metric"] == "spearman"]

    def pick(cond: str, base: str) -> list[dict[str, str]]:
        return sorted((t for t in tests if t["condition"] == cond and t["baseline"] == base),
                      key=lambda t: (t["ladder"] != "labels", float(t["budget"])))

    def rung(t: dict[str, str]) -> str:
        unit = "answers" if t["ladder"] == "labels" else "person-minutes"
        return f"{float(t['budget']):g} {unit}"

    main = pick("mosaic_no_highlights", "preference")
    parts = "; ".join(f"{rung(t)} `{t['verdict']}` {_diff(t)}" for t in main)
    same = [rung(t) for t in pick("oracle_weights", "mosaic_no_highlights")
            if t["verdict"] == "equivalent"]
    def replication(folder: str) -> tuple[int, int, str]:
        """(claims, held, held-out n) of a run's Spearman claims."""
        claims = [c for c in read_csv(RESULTS / folder / "replication_claims.csv")
                  if c["metric"] == "spearman"]
        return (len(claims), sum(c["status"] in HELD for c in claims),
                claims[0]["other_n"] if claims else "0")

    n_claims, held_declared, n_declared = replication("mosaic_rewards")
    _, held, n_rep = replication("mosaic_rewards_rep20")
    conv = [t for t in read_csv(RESULTS / "mosaic_rewards_converged" / "tests.csv")
            if t["metric"] == "spearman" and t["ladder"] == "labels"]

    def conv_pick(cond: str, base: str) -> str:
        return "; ".join(f"{rung(t)} `{t['verdict']}` {_diff(t)}" for t in sorted(
            (t for t in conv if (t["condition"], t["baseline"]) == (cond, base)),
            key=lambda t: float(t["budget"])))

    c_claims, c_held, c_n = replication("mosaic_rewards_converged")
    return (f"- **MOSAIC** ([MOSAIC](docs/mosaic.md)): on fixed segment pools of the corridor "
            f"(the oracle teacher, n = {main[0]['n']} seeds), the held-out Spearman of MOSAIC "
            f"w/o highlights' reward minus Preference's from the same answers: {parts}. The "
            f"true weights in place of Omega_w from the text are `equivalent` to it at "
            f"{', '.join(same) or 'no rung'}. Of the run's {n_claims} claims on Spearman, "
            f"{held_declared} held on the {n_declared} held-out seeds declared with it, and "
            f"{held} on {n_rep} further held-out seeds (new seeds, declared after the primary's "
            f"verdicts were seen); those fits were capped at 60 minibatches. Rerun with fits "
            f"trained to their accuracy target or a 2,000-step cap (every fit without "
            f"highlights reached the target; many highlight fits hit the cap) on new seeds and "
            f"pools "
            f"(n = {conv[0]['n']}): MOSAIC w/o highlights minus Preference "
            f"{conv_pick('mosaic_no_highlights', 'preference')}; the highlight term minus none "
            f"{conv_pick('mosaic', 'mosaic_no_highlights')}; {c_held} of its {c_claims} "
            f"Spearman claims held on the {c_n} held-out seeds declared with it."
            f"{mosaic_elsewhere()} The 3-seed policy-level ablation, whose order reversed on "
            f"other seeds, is withdrawn"
            + ("; the policies are tested in the next item."
               if (RESULTS / "mosaic_policies" / "tests.csv").is_file() else "."))


def mosaic_elsewhere() -> str:
    """Tier 1 on the other tasks and under the imperfect teachers (converged fits), or "".

    From each committed run's ``verdicts.csv`` (primary verdicts with their held-out status):
    MOSAIC w/o highlights against Preference and the highlight term, at 100 answers.
    """
    names = {"prefenvs/MO-ButtonPress-v0": "MO-ButtonPress", "mo-hopper-v5": "mo-hopper-v5",
             "prefenvs/SocialNav-v0": "the corridor"}
    parts = []
    teacher_run = ("mosaic_rewards_teachers20"
                   if (RESULTS / "mosaic_rewards_teachers20" / "verdicts.csv").is_file()
                   else "mosaic_rewards_teachers")
    for folder, what in (("mosaic_rewards_tasks", "the oracle teacher"),
                         (teacher_run, "B-Pref's noisy and mistake teachers")):
        path = RESULTS / folder / "verdicts.csv"
        if not path.is_file():
            continue
        rows = [r for r in read_csv(path) if r["rung"] == "100 answers"]
        n = re.search(r"n = (\d+)", rows[0]["primary"]).group(1) if rows else "0"

        teachers = len({r["teacher"] for r in rows}) > 1

        def say(cond: str, base: str, rows: list[dict[str, str]] = rows,
                teachers: bool = teachers) -> str:
            return "; ".join(
                f"{names.get(r['task'], r['task'])}"
                + (f" ({r['teacher']})" if teachers else "")
                + f" `{r['primary'].split(' (n')[0]}` ({r['held_out'].split(' (n')[0]})"
                for r in rows if (r["condition"], r["baseline"]) == (cond, base))

        parts.append(
            f" Under {what}, with the same converged fits on new seeds and pools (n = {n} a "
            f"cell; the held-out status in parentheses), at 100 answers: MOSAIC w/o highlights "
            f"minus Preference {say('mosaic_no_highlights', 'preference')}; the highlight term "
            f"minus none {say('mosaic', 'mosaic_no_highlights')}.")
        retest = RESULTS / folder / "retest_claims.csv"
        if retest.is_file():
            claims = [c for c in read_csv(retest) if c["metric"] == "spearman"]
            parts.append(
                f" Of the {len(claims)} Spearman claims an earlier run under these teachers "
                f"made at n = {claims[0]['n'] if claims else 0}, "
                f"{sum(c['status'] in HELD for c in claims)} held on this run's new seeds and "
                f"pools.")
    lead = RESULTS / "mosaic_rewards_mistake_buttonpress" / "verdicts.csv"
    if lead.is_file():
        rows = {(r["condition"], r["baseline"]): r for r in read_csv(lead)}

        def one(cond: str) -> str:
            r = rows[(cond, "preference")]
            return (f"`{r['primary'].split(' (n')[0]}` ({r['held_out'].split(' (n')[0]} on "
                    f"held-out seeds and pools)")

        n = re.search(r"n = (\d+)", rows[("mosaic", "preference")]["primary"]).group(1)
        parts.append(
            f" The mistake teacher's lead on MO-ButtonPress, tested on new seeds and pools "
            f"(n = {n}, 100 answers): MOSAIC minus Preference {one('mosaic')}; MOSAIC w/o "
            f"highlights minus Preference {one('mosaic_no_highlights')}. That teacher errs "
            f"in each label independently and its highlights never err, which this lead "
            f"may rest on.")
    erring = RESULTS / "mosaic_rewards_mistake_highlights" / "verdicts.csv"
    if erring.is_file():
        rows = {(r["teacher"], r["condition"], r["baseline"]): r for r in read_csv(erring)}
        r = rows[("mistake_highlights", "mosaic", "preference")]
        n = re.search(r"n = (\d+)", r["primary"]).group(1)
        parts.append(
            f" With highlights that err with the labels (a flipped objective's highlights "
            f"point the wrong way; n = {n} new seeds): MOSAIC minus Preference "
            f"`{r['primary'].split(' (n')[0]}` ({r['held_out'].split(' (n')[0]} on held-out "
            f"seeds and pools), so the lead does not need truthful highlights; it still "
            f"assumes mistakes independent across an answer's labels.")
    if not parts:
        return (" Only the corridor and the oracle teacher were run, so nothing is claimed "
                "for other tasks or teachers.")
    if not (RESULTS / teacher_run / "verdicts.csv").is_file():
        parts.append(" Nothing is claimed for teachers other than the oracle.")
    return "".join(parts)


def _own_answers(name: str) -> Path:
    """A tier-2 run's folder: its re-run with every run's own answers where that is committed.

    ``NAME_decoupled`` was trained after the label store kept answers per session; without it,
    the run ``NAME`` itself.
    """
    decoupled = RESULTS / f"{name}_decoupled"
    return decoupled if (decoupled / "tests.csv").is_file() else RESULTS / name


def mosaic_policies() -> str:
    """Tier 2 of MOSAIC's question: Table I's conditions as policies, tested and replicated.

    Table I is ``docs/results/mosaic_policies_decoupled/`` (the run with every run's own
    answers) where it is committed, else ``docs/results/mosaic_policies/``; empty (no bullet)
    until one is.
    """
    from prefenvs.experiments.mosaic.policies.report import CEILING_FRACTION, sac_curve

    folder = _own_answers("mosaic_policies")
    if not (folder / "tests.csv").is_file():
        return ""
    tests = [t for t in read_csv(folder / "tests.csv") if t["family"] == "primary"]
    claims = [c for c in read_csv(folder / "replication_claims.csv")
              if c["metric"] == "normalized_return"]
    config = yaml.safe_load((folder / "config.yaml").read_text())
    power = [int(r["paired_seeds"]) for r in read_csv(RESULTS / "mosaic_policies_pilot"
                                                      / "power.csv")
             if r["paired_seeds"].isdigit()]
    curve = sac_curve(read_csv(folder / "curves.csv"), tests[0]["task"])
    reached = (f"reaches {CEILING_FRACTION:.0%} of its {config['total_timesteps']:,}-step gain "
               f"over random actions by step {curve['reached']:,}"
               if curve and curve["reached"] else "does not end above random actions")
    names = {"preference": "Preference", "mosaic_no_highlights": "MOSAIC w/o highlights",
             "mosaic": "MOSAIC", "weighted_mosaic": "Weighted MOSAIC",
             "weighted_mosaic_no_inheritance": "Weighted MOSAIC without inheritance"}
    parts = "; ".join(f"{names[t['condition']]} minus {names[t['baseline']]} "
                      f"`{t['verdict']}` {_diff(t)}" for t in tests)
    held = sum(c["status"] in HELD for c in claims)
    inh_folder = _own_answers("mosaic_policies_inheritance")
    inheritance = ""
    if (inh_folder / "tests.csv").is_file():
        (inh,) = [t for t in read_csv(inh_folder / "tests.csv") if t["family"] == "primary"]
        inh_seeds = len(yaml.safe_load((inh_folder / "config.yaml").read_text())
                        ["replication"]["seeds"])
        inh_claims = [c["status"] for c in read_csv(inh_folder / "replication_claims.csv")
                      if c["metric"] == "normalized_return"]
        inh_held = (f"the claim is `{inh_claims[0]}` on the {inh_seeds} held-out seeds"
                    if inh_claims else f"no claim to check on the {inh_seeds} held-out seeds")
        inheritance = (f" Without μ inheritance, under a teacher who labels only the "
                       f"objectives it names (n = {inh['n']}): `{inh['verdict']}` "
                       f"{_diff(inh)}; {inh_held}.")
        powered = _own_answers("mosaic_policies_inheritance_powered") / "tests.csv"
        if powered.is_file():
            (big,) = [t for t in read_csv(powered) if t["family"] == "primary"]
            big_claims = powered.parent / "replication_claims.csv"
            checked = ""
            if big_claims.is_file():
                (c,) = [c for c in read_csv(big_claims) if c["metric"] == "normalized_return"]
                checked = (f"; on its own {c['other_n']} held-out seeds `{c['other_verdict']}` "
                           f"{float(c['other_mean_diff']):+.2f} [{float(c['other_ci_low']):+.2f}"
                           f", {float(c['other_ci_high']):+.2f}], the claim {c['status']}")
            inheritance += (f" On {big['n']} new seeds, the size its spread asked: "
                            f"`{big['verdict']}` {_diff(big)}"
                            + (f"{checked}." if checked
                               else " (its own held-out seeds not yet run)."))
    return (f"- **MOSAIC's policies** ([MOSAIC](docs/mosaic.md#mosaics-policies-tier-2)): "
            f"the paper's Table I conditions trained on the corridor for "
            f"{config['total_timesteps']:,} steps with {config['pebble']['max_feedback']} "
            f"queries (SAC on w·r {reached}). Normalized w·R, paired by seed (n = "
            f"{tests[0]['n']}; the pilot's power analysis asked for at most "
            f"{max(power, default=0)}): {parts}. Of the {len(claims)} claims, {held} held on "
            f"the {len(config['replication']['seeds'])} held-out seeds declared with the run."
            f"{inheritance}{policy_weights()}{budget_20k()} Only the corridor ran at tier 2.")


def budget_20k() -> str:
    """Table I's first contrast at 20,000 steps, where the learners level off, or ""."""
    folder = RESULTS / "mosaic_policies_20k"
    if not (folder / "tests.csv").is_file():
        return ""
    (t,) = [t for t in read_csv(folder / "tests.csv") if t["family"] == "primary"]
    held_n = len(yaml.safe_load((folder / "config.yaml").read_text())["replication"]["seeds"])
    claims = folder / "replication_claims.csv"
    checked = f" (its {held_n} held-out seeds not yet run)"
    if claims.is_file():
        (c,) = [c for c in read_csv(claims) if c["metric"] == "normalized_return"]
        checked = (f"; on its {c['other_n']} held-out seeds `{c['other_verdict']}` "
                   f"{float(c['other_mean_diff']):+.2f} [{float(c['other_ci_low']):+.2f}, "
                   f"{float(c['other_ci_high']):+.2f}], the claim {c['status']}")
    return (f" At 20,000 steps, where the learners level off (a separate run, n = {t['n']}): "
            f"MOSAIC w/o highlights minus Preference `{t['verdict']}` {_diff(t)}{checked}.")


def policy_weights() -> str:
    """Tier 2's weight question: MOSAIC w/o highlights with the true weights, or ""."""
    folder = _own_answers("mosaic_policies_weights")
    if not (folder / "tests.csv").is_file():
        return ""
    tests = {(t["condition"], t["baseline"]): t for t in read_csv(folder / "tests.csv")
             if t["family"] == "primary"}
    claims = {(c["condition"], c["baseline"]): c["status"]
              for c in read_csv(folder / "replication_claims.csv")
              if c["metric"] == "normalized_return"}
    held_n = len(yaml.safe_load((folder / "config.yaml").read_text())["replication"]["seeds"])

    def say(cond: str, base: str) -> str:
        t = tests[(cond, base)]
        return (f"`{t['verdict']}` {_diff(t)} ("
                + (f"{claims[(cond, base)]} on the {held_n} held-out seeds"
                   if (cond, base) in claims else "no claim to check") + ")")

    oracle = tests[("mosaic_oracle_weights", "mosaic_no_highlights")]
    return (f" With the true weights in place of the text's Ω_w (a separate run, n = "
            f"{oracle['n']}): MOSAIC w/o highlights with them minus with the text's "
            f"{say('mosaic_oracle_weights', 'mosaic_no_highlights')}; with them minus "
            f"Preference {say('mosaic_oracle_weights', 'preference')}.")


def crowd() -> str:
    """How to spend a crowd's answers: the point-5 comparison on fixed pools."""
    folder = RESULTS / "crowd_budget"
    tests = [t for t in read_csv(folder / "tests.csv") if t["metric"] == "spearman"]
    claims = [c for c in read_csv(folder / "replication_claims.csv")
              if c["metric"] == "spearman"]
    crowds = list(dict.fromkeys(t["crowd"] for t in tests))

    def one(crowd: str, cond: str, base: str) -> str:
        (t,) = [t for t in tests if (t["crowd"], t["condition"], t["baseline"]) ==
                (crowd, cond, base)]
        return f"`{t['verdict']}` {_diff(t)}"

    parts = "; ".join(
        f"crowd `{c}`: k = 3 with majority vote {one(c, 'majority', 'one_label')}, every "
        f"answer with per-labeller likelihoods {one(c, 'labeller_likelihood', 'one_label')}"
        for c in crowds)
    held = sum(c["status"] in HELD for c in claims)
    return (f"- **A crowd's answers** ([crowds](docs/crowd.md)): on Pendulum-v1's segment "
            f"pools, with the total answers fixed at {tests[0]['budget']} (n = {tests[0]['n']} "
            f"seeds a crowd), the held-out Spearman of each way to spend them minus one label "
            f"per query: {parts}. Of the run's {len(claims)} claims on Spearman, {held} held "
            f"on the {claims[0]['other_n'] if claims else 0} held-out seeds and pools declared "
            f"with it; one task, one budget and one-member reward models were run, so nothing "
            f"is claimed for others.")


def section() -> str:
    """The generated Results section (without its markers)."""
    bullets = [textwrap.fill(b, width=96, subsequent_indent="  ", break_on_hyphens=False,
                             break_long_words=False)
               for b in (cup_and_ball(), pebble(), reward_learning(), policies(), prefppo(),
                         mosaic(), mosaic_policies(), crowd()) if b]
    return "\n".join([STATIC_HEAD, *bullets, STATIC_TAIL]) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Rewrite the README's section, or with ``--check`` exit 1 when it differs."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args(argv)
    text = README.read_text()
    found = BLOCK.search(text)
    if found is None:
        print("README.md has no <!-- results: tools/readme_results.py --> block")
        return 1
    new = text[:found.start(2)] + section() + text[found.end(2):]
    if new == text:
        return 0
    if args.check:
        print("README.md's Results section differs from the CSVs: run tools/readme_results.py")
        return 1
    README.write_text(new)
    print("wrote README.md's Results section")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
