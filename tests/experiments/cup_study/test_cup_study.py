import csv
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from oracles import LabelStore
from oracles.errors import ConfigError
from prefenvs.experiments.registry import load_experiment_config, run_experiment

CONFIGS = Path(__file__).resolve().parents[3] / "configs"


@pytest.mark.parametrize("name", ["cup_and_ball_study1.yaml", "cup_and_ball_study2.yaml",
                                  "cup_and_ball_study2_stars.yaml"])
def test_study_configs_load(name):
    kind, cfg = load_experiment_config(CONFIGS / name)
    assert kind.name == "cup_and_ball_study"
    assert cfg.runs == 30 and cfg.max_rollouts == 80
    assert [c.learner for c in cfg.conditions] == ["pibb", "random_optimization"]


def test_study2_gives_pibb_the_camera_distance_and_stars_are_a_separate_condition():
    _, cfg = load_experiment_config(CONFIGS / "cup_and_ball_study2.yaml")
    assert [c.teacher.name for c in cfg.conditions] == ["camera_cost", "objective_comparer"]
    _, stars = load_experiment_config(CONFIGS / "cup_and_ball_study2_stars.yaml")
    assert stars.conditions[0].teacher.name == "objective_rater"


def test_times_config_defaults_are_the_learners():
    from dataclasses import asdict

    from agents.blackbox import InteractionTimes
    from prefenvs.experiments.cup_study import TimesConfig

    assert TimesConfig().model_dump() == asdict(InteractionTimes())


def test_sensitivity_config_covers_each_behaviour_alone_and_together():
    kind, cfg = load_experiment_config(CONFIGS / "cup_and_ball_study1_sensitivity.yaml")
    assert kind.name == "cup_and_ball_sensitivity" and cfg.runs == 30
    params = {v.name: v.absolute.params for v in cfg.variants if v.absolute is not None}
    on = {"anchoring": lambda p: p["anchor_rollouts"] > 0, "drift": lambda p: p["drift"] > 0,
          "strategy": lambda p: p["strategy_change"], "noise": lambda p: p["perception"] > 0}
    switched = {name: {b for b, test in on.items() if test(p)} for name, p in params.items()}
    assert switched["none"] == set()
    for b in ("anchoring", "drift", "strategy"):
        assert switched[b] == {b}
    assert switched["noise0.15"] == switched["noise0.30"] == {"noise"}
    assert switched["all"] == set(on)
    # the "all" variant is the Study 1 rater itself
    _, study1 = load_experiment_config(CONFIGS / "cup_and_ball_study1.yaml")
    assert params["all"] == study1.conditions[0].teacher.params


def test_small_sensitivity_run_shares_identical_conditions(tmp_path):
    data = yaml.safe_load((CONFIGS / "cup_and_ball_study1_sensitivity.yaml").read_text())
    data.update(runs=2, max_rollouts=10, workers=1)
    data["variants"] = [v for v in data["variants"] if v["name"] in ("none", "all",
                                                                      "comparer-exact")]
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(data))
    out = run_experiment(p, tmp_path / "out", verbose=0)
    rows = list(csv.DictReader(open(out / "sensitivity.csv")))
    assert [r["variant"] for r in rows] == ["none", "all", "comparer-exact"]
    # none, all (= the base rater) and the base comparer, the exact comparer: 4 conditions
    assert len({p.name.rsplit("_", 1)[0] for p in (out / "runs").iterdir()}) == 4
    # "none" and "all" share the comparer's runs: identical preference columns
    assert rows[0]["ro_first_hit"] == rows[1]["ro_first_hit"]
    text = (out / "sensitivity.md").read_text()
    assert "not an independent replication" in text


def test_answer_timing_measures_gaps_between_a_persons_answers(tmp_path):
    from oracles.queries import Rating, RatingAnswer
    from prefenvs.experiments.cup_study import answer_timing

    seg = np.zeros((3, 13), np.float32)
    store_path = tmp_path / "labels.sqlite"
    with LabelStore(store_path) as store:
        for i, t in enumerate((100.0, 112.0, 130.0)):
            store.record_answer(Rating(rollout=seg + i), RatingAnswer(3), "human:ann",
                                created=t)
        store.record_answer(Rating(rollout=seg + 9), RatingAnswer(2), "objective_rater",
                            created=500.0)
    t = answer_timing(store_path)
    assert t["answers"] == 3 and t["labellers"] == 1
    assert t["span_s"] == pytest.approx(30.0) and t["median_gap_s"] == pytest.approx(15.0)
    assert t["replays"] is None  # the page does not record clip plays


def _write(tmp_path, **changes):
    data = yaml.safe_load((CONFIGS / "cup_and_ball_study2.yaml").read_text())
    data.update(changes)
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_more_than_80_rollouts_without_saying_so(tmp_path):
    with pytest.raises(ConfigError, match=re.escape("max_rollouts must be <= 80")):
        load_experiment_config(_write(tmp_path, max_rollouts=100))
    _, cfg = load_experiment_config(_write(tmp_path, max_rollouts=100, allow_more_rollouts=True))
    assert cfg.max_rollouts == 100


def test_unknown_or_mismatched_teacher(tmp_path):
    data = yaml.safe_load((CONFIGS / "cup_and_ball_study2.yaml").read_text())
    data["conditions"][0]["teacher"]["name"] = "oracle"
    with pytest.raises(ConfigError, match="unknown teacher 'oracle'"):
        load_experiment_config(_write(tmp_path, conditions=data["conditions"]))
    data["conditions"][0]["teacher"]["name"] = "objective_comparer"
    with pytest.raises(ConfigError, match="asks rating queries"):
        load_experiment_config(_write(tmp_path, conditions=data["conditions"]))


def test_small_study_writes_the_run_folder(tmp_path):
    cfg = _write(tmp_path, runs=2, max_rollouts=12, workers=1)
    out = run_experiment(cfg, tmp_path / "out", verbose=0)
    for name in ("config.yaml", "metrics.csv", "rollouts.csv", "summary.md", "boxplots.png",
                 "learning_curves.png", "teacher_agreement.csv"):
        assert (out / name).is_file(), name
    agreement = {r["condition"]: r for r in csv.DictReader(open(out / "teacher_agreement.csv"))}
    # Study 2's comparer is the camera: it prefers the lower cost of two misses every time
    assert agreement["preference"]["kind"] == "comparison"
    assert float(agreement["preference"]["lower_cost_preferred"]) == 1.0
    assert agreement["absolute"]["kind"] == "rating" and agreement["absolute"]["runs"] == "2"
    rows = list(csv.DictReader(open(out / "metrics.csv")))
    assert len(rows) == 4
    for r in rows:
        n, q = int(r["rollouts"]), int(r["queries"])
        assert 1 <= n <= 12
        run = out / "runs" / f"{r['condition']}_{int(r['seed']):02d}"
        with LabelStore(run / "labels.sqlite", create=False) as store:
            assert len(list(store.answers())) == q  # every answer of the run is in its store
        if r["learner"] == "pibb":
            assert q == n
        else:
            assert q in (n // 2, n // 2 - 1, (n - 1) // 2)
        hr = float(r["hit_ratio"])
        assert 0 <= hr <= 1 and hr == pytest.approx(int(r["hits"]) / n)
    text = (out / "summary.md").read_text()
    assert "| hit ratio |" in text and "W" in text
    assert "| replays per query (modelled) |" in text
    # Study 2: PIBB's answers are minus the camera distance in 0.1 mm, on the camera's scale
    pibb = next(r for r in rows if r["learner"] == "pibb")
    with LabelStore(out / "runs" / f"absolute_{int(pibb['seed']):02d}" / "labels.sqlite",
                    create=False) as store:
        stored = store.answers()
        costs = [store.get_query(a.query_id).context["cost"] for a in stored]
    assert [a.answer.stars for a in stored] == [-round(c * 1e4) for c in costs]


def test_summary_statistics_match_scipy():
    from scipy.stats import ranksums

    from prefenvs.experiments.cup_study import summarize_study

    rng = np.random.default_rng(0)
    rows = [{"condition": c, "first_hit": int(v) if v < 80 else None, "hit_ratio": h,
             "rollouts": 40, "interaction_time": 100.0, "replays_per_query": 0.0,
             "success": v < 80}
            for c, shift in (("a", 0), ("b", 10))
            for v, h in zip(rng.integers(5 + shift, 60 + shift, 30), rng.random(30), strict=True)]
    s = summarize_study(rows, ["a", "b"], 80)
    x = np.array([r["first_hit"] or 80 for r in rows if r["condition"] == "a"], float)
    y = np.array([r["first_hit"] or 80 for r in rows if r["condition"] == "b"], float)
    assert s["conditions"]["a"]["first_hit"][0] == pytest.approx(x.mean())
    assert s["conditions"]["a"]["first_hit"][1] == pytest.approx(x.std(ddof=1))
    from scipy.stats import rankdata

    W = rankdata(np.concatenate([x, y]))[:30].sum()
    assert s["tests"]["first_hit"][0] == pytest.approx(W)
    # the normal approximation of ranksums agrees with mannwhitneyu's p to a few per cent
    assert s["tests"]["first_hit"][2] == pytest.approx(ranksums(x, y).pvalue, rel=0.1, abs=0.01)


def test_comparisons_pair_by_seed_and_give_the_stats_verdicts():
    from scipy import stats

    from prefenvs.experiments.cup_study import ComparisonConfig, comparison_tests

    rng = np.random.default_rng(1)
    rows = [{"condition": c, "seed": s, "hit_ratio": float(v), "first_hit": None if v > 0.9
             else int(80 * v) + 1}
            for c, shift in (("a1", 0.2), ("b1", 0.0), ("a2", 0.2), ("b2", 0.0))
            for s, v in zip(range(10, 20), rng.random(10) * 0.3 + shift, strict=True)]
    pooled = ComparisonConfig(name="pooled", a=["a1", "a2"], b=["b1", "b2"])
    one = ComparisonConfig(name="one", a=["a1"], b=["b1"])
    tests = comparison_tests(rows, [one, pooled], {"hit_ratio": 0.05, "first_hit": 10}, 80)
    assert [(t["comparison"], t["metric"]) for t in tests] == [
        ("one", "hit_ratio"), ("one", "first_hit"), ("pooled", "hit_ratio"),
        ("pooled", "first_hit")]
    by = {(r["condition"], r["seed"]): r for r in rows}
    d = [by["a1", s]["hit_ratio"] - by["b1", s]["hit_ratio"] for s in range(10, 20)]
    d += [by["a2", s]["hit_ratio"] - by["b2", s]["hit_ratio"] for s in range(10, 20)]
    t = tests[2]
    assert t["n"] == 20 and t["mean_diff"] == pytest.approx(np.mean(d))
    assert t["p"] == pytest.approx(stats.ttest_1samp(d, 0.0).pvalue)
    half = stats.t.ppf(0.975, 19) * np.std(d, ddof=1) / np.sqrt(20)
    assert (t["ci_low"], t["ci_high"]) == pytest.approx((np.mean(d) - half, np.mean(d) + half))
    # Holm over the run's four tests; a higher hit ratio and an earlier first hit are better
    ps = np.array([x["p"] for x in tests])
    order = np.argsort(ps)
    holm = np.maximum.accumulate(np.minimum(1, (4 - np.arange(4)) * ps[order]))
    assert [tests[i]["p_holm"] for i in order] == pytest.approx(holm)
    assert t["verdict"] == "better" and t["a"] == "a" and t["b"] == "b"
    assert tests[0]["a"] == "a1"
    fh = [x for x in tests if x["metric"] == "first_hit" and x["p_holm"] < 0.05]
    assert all(x["verdict"] == ("better" if x["mean_diff"] < 0 else "worse") for x in fh)


def test_more_conditions_need_comparisons_and_starts_are_checked(tmp_path):
    data = yaml.safe_load((CONFIGS / "cup_and_ball_study2.yaml").read_text())
    third = dict(data["conditions"][1], name="preference2")
    with pytest.raises(ConfigError, match="name the comparisons"):
        load_experiment_config(_write(tmp_path, conditions=[*data["conditions"], third]))
    with pytest.raises(ConfigError, match="unknown conditions"):
        load_experiment_config(_write(tmp_path, conditions=[*data["conditions"], third],
                                      comparisons=[{"name": "x", "a": ["absolute"],
                                                    "b": ["nobody"]}]))
    far = dict(data["conditions"][0], start="elsewhere")
    with pytest.raises(ConfigError, match="neither 'near_miss' nor one of starts"):
        load_experiment_config(_write(tmp_path, conditions=[far, data["conditions"][1]]))
    with pytest.raises(ConfigError, match="50 finite weights"):
        load_experiment_config(_write(tmp_path, conditions=[far, data["conditions"][1]],
                                      starts={"elsewhere": [0.0] * 49}))
    with pytest.raises(ConfigError, match="effect_of_interest"):
        load_experiment_config(_write(tmp_path, effect_of_interest={"hits_per_minute": 0.1}))


def test_a_study_from_a_named_start_writes_its_tests(tmp_path):
    from prefenvs.envs.cup_and_ball import load_start

    data = yaml.safe_load((CONFIGS / "cup_and_ball_study2.yaml").read_text())
    w0 = load_start()["w0"].reshape(-1).tolist()
    moved = [dict(c, name=c["name"] + "_moved", start="moved") for c in data["conditions"]]
    cfg = _write(tmp_path, runs=3, max_rollouts=6, workers=1, starts={"moved": w0},
                 conditions=[*data["conditions"], *moved],
                 comparisons=[{"name": "recorded", "a": ["absolute"], "b": ["preference"]},
                              {"name": "moved", "a": ["absolute_moved"],
                               "b": ["preference_moved"]}],
                 effect_of_interest={"hit_ratio": 0.05})
    out = run_experiment(cfg, tmp_path / "out", verbose=0)
    rows = list(csv.DictReader(open(out / "metrics.csv")))
    # the named start holds the recorded weights: its runs are the recorded start's
    by = {(r["condition"], r["seed"]): r for r in rows}
    for r in rows:
        if r["condition"].endswith("_moved"):
            assert r["start"] == "moved"
            same = by[r["condition"].removesuffix("_moved"), r["seed"]]
            assert (r["hit_ratio"], r["first_hit"]) == (same["hit_ratio"], same["first_hit"])
    tests = list(csv.DictReader(open(out / "tests.csv")))
    assert [t["comparison"] for t in tests] == ["recorded", "moved"]
    assert tests[0]["mean_diff"] == tests[1]["mean_diff"]
    text = (out / "summary.md").read_text()
    assert "## Verdicts" in text and "## moved: absolute_moved" in text
