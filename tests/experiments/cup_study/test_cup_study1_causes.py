"""The two tests of Study 1's candidate causes: their committed runs and what the docs say.

``docs/results/cup_study1_momentum/`` (test A: a comparer that also judges the ball's momentum)
and ``docs/results/cup_study1_starts/`` (test B: four other starts) are
``prefenvs run configs/cup_and_ball_study1_{momentum,starts}.yaml --set workers=1``. These
tests check that the declarations are the configs', that the committed verdicts are the
runner's statistics of the committed metrics, that the momentum weight and the starts follow
the rules their configs state, and that the numbers of docs/cup_and_ball.md and
docs/results.md are the CSVs'.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from prefenvs.experiments.cup_study import CupStudyConfig, comparison_tests
from prefenvs.experiments.registry import load_experiment_config
from prefenvs.experiments.stats import mean_ci

ROOT = Path(__file__).resolve().parents[3]
RESULTS = ROOT / "docs" / "results"
MOMENTUM, STARTS = RESULTS / "cup_study1_momentum", RESULTS / "cup_study1_starts"
CONFIGS = {MOMENTUM: ROOT / "configs" / "cup_and_ball_study1_momentum.yaml",
           STARTS: ROOT / "configs" / "cup_and_ball_study1_starts.yaml"}


def _csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _metrics(run: Path) -> list[dict]:
    rows = []
    for r in _csv(run / "metrics.csv"):
        rows.append({**r, "seed": int(r["seed"]), "hit_ratio": float(r["hit_ratio"]),
                     "first_hit": None if r["first_hit"] in ("", "None")
                     else int(r["first_hit"])})
    return rows


def _tests(run: Path) -> dict[str, dict[str, str]]:
    return {t["comparison"]: t for t in _csv(run / "tests.csv")}


def _hit_ratios(run: Path, conditions: list[str]) -> np.ndarray:
    return np.array([r["hit_ratio"] for r in _metrics(run) if r["condition"] in conditions])


def _mean_ci(v: np.ndarray) -> str:
    """``"0.127 [0.100, 0.155]"``: the mean and its Student-t 95 % CI, as the docs write it."""
    m, h = (float(x) for x in mean_ci(v))
    return f"{m:.3f} [{m - h:.3f}, {m + h:.3f}]"


def _diff(t: dict[str, str]) -> str:
    """``"-0.006 [-0.040, +0.028]"``: a test's paired difference and its CI."""
    return (f"{float(t['mean_diff']):+.3f} [{float(t['ci_low']):+.3f}, "
            f"{float(t['ci_high']):+.3f}]")


def _page(name: str) -> str:
    """A docs page with its line breaks and indentation folded into single spaces."""
    return " ".join((ROOT / "docs" / name).read_text().split())


@pytest.mark.parametrize("run", [MOMENTUM, STARTS], ids=["momentum", "starts"])
def test_the_runs_are_their_configs_with_the_declarations(run):
    _, config = load_experiment_config(CONFIGS[run])
    assert config.effect_of_interest == {"hit_ratio": 0.05} and config.runs == 30
    saved = CupStudyConfig.model_validate(yaml.safe_load((run / "config.yaml").read_text()))
    assert saved.model_dump(exclude={"workers"}) == config.model_dump(exclude={"workers"})
    rows = _metrics(run)
    assert len(rows) == 30 * len(config.conditions)
    assert {r["seed"] for r in rows} == set(range(1000, 1030))


@pytest.mark.parametrize("run", [MOMENTUM, STARTS], ids=["momentum", "starts"])
def test_the_committed_verdicts_are_the_runners_statistics(run):
    config = CupStudyConfig.model_validate(yaml.safe_load((run / "config.yaml").read_text()))
    again = comparison_tests(_metrics(run), config.compared, config.effect_of_interest,
                             config.max_rollouts, config.alpha)
    committed = _csv(run / "tests.csv")
    assert [t["comparison"] for t in committed] == [t["comparison"] for t in again]
    for saved, now in zip(committed, again, strict=True):
        assert saved["verdict"] == now["verdict"]
        for key in ("mean_diff", "ci_low", "ci_high", "p", "p_holm", "p_tost"):
            assert float(saved[key]) == pytest.approx(now[key], rel=1e-9), key


def test_study1s_own_conditions_ran_again_unchanged():
    """Test A's ``absolute`` and ``preference`` are Study 1's runs (same seeds and teachers)."""
    keys = ("first_hit", "hit_ratio", "hits", "rollouts", "queries", "success")
    study1 = {(r["condition"], r["seed"]): [r[k] for k in keys]
              for r in _csv(RESULTS / "cup_study1" / "metrics.csv")}
    again = {(r["condition"], r["seed"]): [r[k] for k in keys]
             for r in _csv(MOMENTUM / "metrics.csv") if r["condition"] != "preference_momentum"}
    assert again == study1


def test_the_momentum_weight_is_the_declared_rule():
    """0.2 s: SD of the camera cost over SD of the approach speed among the misses of 100
    samples of the first exploration from the recorded start (w0 + 0.01 N(0, I), seed 0)."""
    from oracles.simulated.cup_and_ball import approach_speed
    from prefenvs.envs.cup_and_ball import CupAndBallSim, load_start, outcome_info

    _, config = load_experiment_config(CONFIGS[MOMENTUM])
    params = {c.name: c.teacher.params for c in config.conditions}["preference_momentum"]
    w0 = load_start()["w0"]
    out = CupAndBallSim().run(w0[None] + 0.01 * np.random.default_rng(0).normal(size=(100, 5, 10)))
    miss = np.flatnonzero(~out.hit)
    speed = np.array([approach_speed(outcome_info(out, b)["rollout"],
                                     params["momentum_window"]) for b in miss])
    rule = out.cost[miss].std() / speed.std()
    assert params["momentum_weight"] == pytest.approx(round(rule, 1))
    assert rule == pytest.approx(0.2, abs=0.01)


def test_the_other_starts_follow_the_rule_without_learning_runs():
    """Rays of the recorded search (seed 1) from the recorded catch, none the learners ran on,
    each a miss by 1-2 cup radii whose first exploration catches in <= 5 of 100 samples."""
    from prefenvs.envs.cup_and_ball import CupAndBallSim, load_start

    rec = load_start()
    listed = _csv(RESULTS / "cup_other_starts.csv")
    _, config = load_experiment_config(CONFIGS[STARTS])
    assert sorted(config.starts) == sorted(f"ray{r['ray']}" for r in listed)
    tried = {int(t[0]) for t in np.atleast_2d(rec["trials"])}
    assert tried == {32, 34} and not tried & {int(r["ray"]) for r in listed}
    dirs = np.random.default_rng(1).normal(size=(64, 5, 10))
    dirs /= np.linalg.norm(dirs.reshape(64, -1), axis=1)[:, None, None]
    sim = CupAndBallSim()
    r = sim.geometry.cup_radius
    w0s = []
    for row in listed:
        w0 = np.array(config.starts[f"ray{row['ray']}"]).reshape(5, 10)
        assert w0 == pytest.approx(rec["catch"] + float(row["scale"]) * dirs[int(row["ray"])])
        w0s.append(w0)
    out = sim.run(np.array(w0s))
    assert not out.hit.any() and np.all((out.cost >= r) & (out.cost <= 2 * r))
    assert out.cost == pytest.approx([float(row["cost"]) for row in listed])
    noise = np.random.default_rng(99).normal(size=(100, 5, 10))  # the tool's filter
    for w0, row in zip(w0s, listed, strict=True):
        rate = sim.run(w0[None] + float(rec["sigma0"]) * noise).hit.mean()
        assert rate == pytest.approx(float(row["initial_hit_rate"])) and rate <= 0.05
    # largest scale first, as the search orders its candidates; all below the two it tried
    scales = [float(row["scale"]) for row in listed]
    assert scales == sorted(scales, reverse=True) and max(scales) < float(rec["scale"])


def test_the_docs_give_test_as_numbers():
    t = _tests(MOMENTUM)
    momentum, absolute = t["momentum-vs-camera-only"], t["absolute-vs-momentum"]
    assert momentum["verdict"] == "equivalent" and absolute["verdict"] == "better"
    agreement = {r["condition"]: float(r["lower_cost_preferred"])
                 for r in _csv(MOMENTUM / "teacher_agreement.csv")}
    hit_ratios = (f"{_mean_ci(_hit_ratios(MOMENTUM, ['preference_momentum']))} against "
                  f"{_mean_ci(_hit_ratios(MOMENTUM, ['preference']))}")
    fragments = [
        hit_ratios, _diff(momentum), f"TOST p = {float(momentum['p_tost']):.2g}",
        "equivalent within +-0.05", _diff(absolute),
        f"Holm p = {float(absolute['p_holm']):.2g}",
        f"a share {agreement['preference_momentum']:.3f} of pairs",
        f"{agreement['preference']:.3f}",
    ]
    for page in ("cup_and_ball.md", "results.md"):
        text = _page(page)
        missing = [f for f in fragments if f not in text]
        assert not missing, (page, missing)
    assert f"(n = {momentum['n']})" in _page("cup_and_ball.md")
    assert f"over {momentum['n']} pairs" in _page("results.md")


def test_the_docs_give_test_bs_numbers():
    t = _tests(STARTS)
    assert all(x["verdict"] == "better" for x in t.values())
    per_start = [x for name, x in t.items() if name != "pooled"]
    diffs = sorted(float(x["mean_diff"]) for x in per_start)
    pooled = t["pooled"]
    ro = [_hit_ratios(STARTS, [f"preference_{name}"]) for name in t if name != "pooled"]
    ro_means = sorted(float(v.mean()) for v in ro)
    ro_upper = max(float(sum(mean_ci(v))) for v in ro)
    assert ro_upper < 0.19  # every start's CI below the paper's Study 2 .19
    fragments = [
        f"{diffs[0]:+.3f} to {diffs[-1]:+.3f} in hit ratio",
        f"each Holm p <= {max(float(x['p_holm']) for x in per_start):.2g}",
        _diff(pooled), f"Holm p = {float(pooled['p_holm']):.2g}",
        f"{pooled['n']} pairs", f"{ro_means[0]:.3f} to {ro_means[-1]:.3f}",
        f"the highest upper 95 % bound {ro_upper:.3f}",
    ]
    for page in ("cup_and_ball.md", "results.md"):
        text = _page(page)
        missing = [f for f in fragments if f not in text]
        assert not missing, (page, missing)
    names = [c["name"] for c in yaml.safe_load((STARTS / "config.yaml").read_text())
             ["conditions"]]
    sides = [_mean_ci(_hit_ratios(STARTS, [n for n in names if n.startswith(side)]))
             for side in ("absolute", "preference")]
    assert f"absolute {sides[0]}, preferences {sides[1]}" in _page("results.md")
    rays = ", ".join(r["ray"] for r in _csv(RESULTS / "cup_other_starts.csv"))
    assert f"rays {rays.rsplit(', ', 1)[0]} and {rays.rsplit(', ', 1)[1]}" in _page("results.md")


def test_the_docs_wall_times_are_the_summaries():
    text = _page("results.md")
    for run, runs in ((MOMENTUM, 90), (STARTS, 240)):
        summary = (run / "summary.md").read_text()
        wall = summary.split("wall time ")[1].split(" s")[0]
        assert math.isfinite(float(wall))
        assert f"{wall} s for test {'A' if run == MOMENTUM else 'B'} ({runs}" in text
