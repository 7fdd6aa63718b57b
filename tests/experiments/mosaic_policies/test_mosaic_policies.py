"""The mosaic_policies kind: its config's checks, and a tiny run's numbers recomputed."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from oracles.errors import ConfigError
from prefenvs.experiments.config import validate_config
from prefenvs.experiments.registry import load_experiment_config, run_experiment

pytestmark = pytest.mark.xdist_group("mosaic_policies")

CONFIGS = Path(__file__).parents[3] / "configs"
TINY = """
experiment: mosaic_policies
tasks:
  - env_id: prefenvs/SocialNav-v0
    weights: [0.2, 0.3, 0.3, -0.1, 0.1]
conditions: [preference, mosaic_no_highlights]
seeds: [0, 1, 2]
total_timesteps: 160
workers: 1
pebble: {max_feedback: 4, reward_batch: 2, num_interact: 40, segment_len: 8, unsup_steps: 32,
         reward_hidden: [16], reward_max_epochs: 3, large_batch: 2}
sac: {learning_starts: 32, batch_size: 16, net_arch: [16], buffer_size: 1000}
eval_freq: 80
eval_episodes: 1
normalizer_margin: 0.0
replication: {seeds: [10, 11, 12]}
"""


def _read(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("policies")
    cfg = folder / "tiny.yaml"
    cfg.write_text(TINY)
    return run_experiment(cfg, folder / "run", verbose=0)


@pytest.mark.parametrize("name", ["mosaic_policies_pilot.yaml", "mosaic_policies.yaml",
                                  "mosaic_policies_inheritance.yaml",
                                  "mosaic_policies_weights.yaml",
                                  "mosaic_policies_fit_audit.yaml",
                                  "mosaic_policies_inheritance_powered.yaml",
                                  "mosaic_policies_budget_probe.yaml",
                                  "mosaic_policies_20k.yaml",
                                  "mosaic_policies_tasks_probe.yaml"])
def test_shipped_configs_validate(name):
    kind, config = load_experiment_config(CONFIGS / name)
    assert kind.name == "mosaic_policies"
    assert config.effect_of_interest["normalized_return"] == 0.1


def test_shipped_configs_use_seeds_no_other_one_used():
    """Each tier-2 run (primary and held-out) is on seeds no other MOSAIC policy run used;
    the fit audit, which claims nothing, re-runs some of the Table I run's primary seeds."""
    seen: dict[int, str] = {}
    _, audit = load_experiment_config(CONFIGS / "mosaic_policies_fit_audit.yaml")
    _, table_one = load_experiment_config(CONFIGS / "mosaic_policies.yaml")
    assert set(audit.seeds) <= set(table_one.seeds) and audit.replication is None
    for path in sorted(CONFIGS.glob("mosaic_policies*.yaml")):
        if path.name == "mosaic_policies_fit_audit.yaml":
            continue
        _, config = load_experiment_config(path)
        held = config.replication.seeds if config.replication else []
        for seed in [*config.seeds, *held]:
            assert seed not in seen, f"{path.name} reuses seed {seed} of {seen.get(seed)}"
            seen[seed] = path.name


def _config(**changes):
    from prefenvs.experiments.mosaic.policies import MosaicPoliciesConfig

    data = {"experiment": "mosaic_policies",
            "tasks": [{"env_id": "prefenvs/SocialNav-v0", "weights": [0.2, 0.3, 0.3, -0.1, 0.1]}],
            **changes}
    return validate_config(data, MosaicPoliciesConfig, "bad.yaml")


def test_bad_configs_name_the_problem():
    with pytest.raises(ConfigError, match="unknown condition 'mosiac'"):
        _config(contrasts=[["mosiac", "preference"]])
    with pytest.raises(ConfigError, match=r"each entry is \[condition, baseline\]"):
        _config(contrasts=[["mosaic"]])
    with pytest.raises(ConfigError, match="nothing would be tested"):
        _config(conditions=["mosaic_uniform_weights", "weighted_mosaic_literal_variance"])
    with pytest.raises(ConfigError, match=r"\[2\] are also in seeds"):
        _config(seeds=[0, 1, 2], replication={"seeds": [2, 3, 4]})
    with pytest.raises(ConfigError, match=r"tasks\.0\.weights must have 5 entries"):
        _config(tasks=[{"env_id": "prefenvs/SocialNav-v0", "weights": [1.0]}])
    with pytest.raises(ConfigError, match=r"tasks\.0\.weights must be finite and not all 0"):
        _config(tasks=[{"env_id": "prefenvs/SocialNav-v0", "weights": [0, 0, 0, 0, 0]}])
    corridor = {"env_id": "prefenvs/SocialNav-v0", "weights": [0.2, 0.3, 0.3, -0.1, 0.1]}
    with pytest.raises(ConfigError, match="tasks' env_id must be distinct"):
        _config(tasks=[corridor, {**corridor, "weights": [1, 0, 0, 0, 0]}])
    with pytest.raises(ConfigError, match="conditions must be distinct"):
        _config(conditions=["preference", "mosaic", "mosaic"])
    with pytest.raises(ConfigError, match="compares a condition with itself"):
        _config(contrasts=[["mosaic", "mosaic"]])
    with pytest.raises(ConfigError, match="contrasts must be distinct"):
        _config(contrasts=[["mosaic", "preference"], ["mosaic", "preference"]])
    with pytest.raises(ConfigError, match=r"name conditions not in conditions"):
        _config(conditions=["preference", "mosaic"],
                contrasts=[["mosaic", "preference"], ["weighted_mosaic", "preference"]])
    with pytest.raises(ConfigError, match="has no segment pools"):
        _config(seeds=[0, 1, 2], replication={"seeds": [5, 6, 7], "pool_seeds": [3]})
    # the default contrasts skip the pairs whose conditions did not run, and survive a dump
    from prefenvs.experiments.mosaic.policies import MosaicPoliciesConfig

    config = _config(conditions=["preference", "mosaic"])
    assert MosaicPoliciesConfig.model_validate(config.model_dump(mode="json")) == config


def test_normalized_return_is_recomputed_from_the_curves(run):
    curves = _read(run / "curves.csv")
    w = {}
    for c in ("sac", "random"):
        w[c] = np.mean([float(r["value"]) for r in curves if r["condition"] == c
                        and r["objective"] == "weighted_total" and r["timestep"] == "160"])
    rows = _read(run / "metrics.csv")
    assert len(rows) == 2 * 3  # conditions x seeds
    for r in rows:
        final = [float(c["value"]) for c in curves if c["condition"] == r["condition"]
                 and c["seed"] == r["seed"] and c["timestep"] == "160"
                 and c["objective"] == "weighted_total"]
        assert final == [pytest.approx(float(r["weighted_total"]))]
        expected = (float(r["weighted_total"]) - w["random"]) / (w["sac"] - w["random"])
        assert float(r["normalized_return"]) == pytest.approx(expected)
        # the paper's Total is the plain sum of the objectives' returns
        parts = [float(c["value"]) for c in curves if c["condition"] == r["condition"]
                 and c["seed"] == r["seed"] and c["timestep"] == "160"
                 and c["objective"] not in ("total", "weighted_total")]
        assert float(r["total"]) == pytest.approx(sum(parts))


def test_tests_are_scipys_paired_t_and_the_power_its_noncentral_t(run):
    rows = _read(run / "metrics.csv")
    by = {(r["condition"], int(r["seed"])): float(r["normalized_return"]) for r in rows}
    d = np.array([by[("mosaic_no_highlights", s)] - by[("preference", s)] for s in (0, 1, 2)])
    (test,) = [t for t in _read(run / "tests.csv") if t["metric"] == "normalized_return"]
    assert (test["condition"], test["baseline"], test["family"]) == (
        "mosaic_no_highlights", "preference", "primary")
    assert float(test["mean_diff"]) == pytest.approx(d.mean())
    assert float(test["p"]) == pytest.approx(stats.ttest_rel(
        [by[("mosaic_no_highlights", s)] for s in (0, 1, 2)],
        [by[("preference", s)] for s in (0, 1, 2)]).pvalue)
    (power,) = _read(run / "power.csv")
    sd = d.std(ddof=1)
    n = int(power["paired_seeds"])
    # the smallest n whose noncentral-t power for the bound reaches 0.8
    def power_at(k: int) -> float:
        crit = stats.t.ppf(0.975, k - 1)
        ncp = 0.1 / (sd / math.sqrt(k))
        return stats.nct.sf(crit, k - 1, ncp) + stats.nct.cdf(-crit, k - 1, ncp)
    assert float(power["diff_sd"]) == pytest.approx(sd, abs=5e-5)  # written to 4 decimals
    assert power_at(n) >= 0.8 and (n == 2 or power_at(n - 1) < 0.8)


def test_report_regenerates_from_the_csvs_and_the_replication_ran(run, tmp_path):
    from prefenvs.experiments.mosaic.policies import write_report

    table = (run / "table.md").read_text()
    assert "### prefenvs/SocialNav-v0" in table and "mosaic_no_highlights vs preference" in table
    copy = tmp_path / "copy"
    copy.mkdir()
    for name in ("metrics.csv", "tests.csv", "curves.csv", "replication_claims.csv",
                 "config.yaml"):
        (copy / name).write_bytes((run / name).read_bytes())
    write_report(copy)
    for name in ("table.md", "conclusions.md", "replication_claims.md"):
        assert (copy / name).read_text() == (run / name).read_text(), name
    assert {r["seed"] for r in _read(run / "replication" / "metrics.csv")} == {"10", "11", "12"}
    assert "SAC on w·r ends at w·R" in (run / "conclusions.md").read_text()


def test_a_normalizer_that_does_not_beat_random_gives_nan_and_says_so(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(TINY.replace("normalizer_margin: 0.0", "normalizer_margin: 1000.0")
                   .replace("replication: {seeds: [10, 11, 12]}\n", ""))
    out = run_experiment(cfg, tmp_path / "run", verbose=0)
    assert all(math.isnan(float(r["normalized_return"])) for r in _read(out / "metrics.csv"))
    assert "no normalized return" in (out / "conclusions.md").read_text()


def test_every_condition_of_a_seed_meets_the_same_episodes_and_seeds_meet_different_ones(run):
    """Random actions' row is recomputed on the episodes the seed's learners met (disjoint
    from the next seed's), so the pairs of the tests are independent."""
    import prefenvs  # noqa: F401
    from prefenvs.envs.multi_objective import make_mosaic_env
    from prefenvs.experiments.common.learning import mean_return
    from prefenvs.experiments.mosaic.runner import evaluation_seed

    w = np.array([0.2, 0.3, 0.3, -0.1, 0.1])
    firsts = [evaluation_seed(s, 5, "disjoint") for s in (0, 1, 2)]
    assert firsts == [10_000, 10_005, 10_010]  # 5 episodes each, none shared
    env = make_mosaic_env("prefenvs/SocialNav-v0", w)
    env.action_space.seed(1)
    R = mean_return(lambda o: env.action_space.sample(), env, 1, evaluation_seed(1, 1, "disjoint"),
                    lambda _, info: np.asarray(info["vector_reward"], dtype=float))
    (row,) = [r for r in _read(run / "curves.csv") if r["condition"] == "random"
              and r["seed"] == "1" and r["objective"] == "weighted_total"]
    assert float(row["value"]) == pytest.approx(float(w @ R))


def test_a_rerun_resumes_each_run_and_gives_the_same_files(run, tmp_path):
    """Delete one baseline's and one learner's result: the re-run trains those from their
    last checkpoints and writes the same curves (the others are read back)."""
    import shutil

    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    for name in ("prefenvs_SocialNav-v0_sac_seed1", "prefenvs_SocialNav-v0_preference_seed2"):
        (copy / "checkpoints" / name / "done.json").unlink()
    out = run_experiment(copy / "config.yaml", copy, verbose=0)
    assert out == copy
    assert (copy / "curves.csv").read_text() == (run / "curves.csv").read_text()
    assert (copy / "tests.csv").read_text() == (run / "tests.csv").read_text()
    # the resumed learner kept the records of the fits before its checkpoint
    assert (copy / "reward_fits.csv").read_text() == (run / "reward_fits.csv").read_text()


def test_every_reward_fit_is_recorded_and_its_stops_counted(run):
    """reward_fits.csv holds each learner's fits round by round (one per objective for
    MOSAIC); the stop summary is recounted from it by hand."""
    fits = _read(run / "reward_fits.csv")
    # max_feedback 4, reward_batch 2: two rounds a run; MOSAIC fits its 5 objectives a round
    for condition, per_round in (("preference", 1), ("mosaic_no_highlights", 5)):
        for seed in (0, 1, 2):
            mine = [f for f in fits if f["condition"] == condition and int(f["seed"]) == seed]
            assert [int(f["round"]) for f in mine] == [1] * per_round + [2] * per_round
            assert [int(f["answers"]) for f in mine] == [2] * per_round + [4] * per_round
    assert {f["objective"] for f in fits if f["condition"] == "preference"} == {""}
    stops = {r["condition"]: r for r in _read(run / "reward_fit_stops.csv")}
    for condition, row in stops.items():
        mine = [f for f in fits if f["condition"] == condition]
        assert int(row["fits"]) == len(mine) and int(row["runs"]) == 3
        assert int(row["complete_runs"]) == 3  # rounds 1 and 2 recorded for every seed
        for reason in ("target", "max_epochs", "max_minibatches"):
            assert int(row[reason]) == sum(f["stopped"] == reason for f in mine)
        converged = [f["stopped"] == "target" for f in mine]
        assert math.isclose(float(row["converged_share"]), np.mean(converged), abs_tol=1e-4)
        last = [all(f["stopped"] == "target" for f in mine
                    if int(f["seed"]) == s and f["round"] == "2") for s in (0, 1, 2)]
        assert math.isclose(float(row["last_round_converged_share"]), np.mean(last),
                            abs_tol=1e-4)
        assert float(row["min_accuracy"]) == round(min(float(f["accuracy"]) for f in mine), 4)
    assert (run / "reward_fit_stops.md").read_text().count("\n") == 2 + len(stops)


def test_a_run_whose_records_miss_its_first_rounds_is_not_counted_complete():
    from prefenvs.experiments.mosaic.policies.fits import fit_rows, stop_summary

    def fit(round_: int, stopped: str) -> dict:
        return {"round": round_, "timestep": 500 * round_, "objective": "", "answers": round_,
                "stopped": stopped, "epochs": 3, "minibatches": 9, "accuracy": 0.9}

    results = [
        {"task": "t", "condition": "preference", "seed": 0,
         "reward_fits": [fit(1, "target"), fit(2, "max_epochs")]},
        {"task": "t", "condition": "preference", "seed": 1,  # resumed: round 1 unrecorded
         "reward_fits": [fit(2, "target"), fit(3, "target")]},
        {"task": "t", "condition": "sac", "seed": 0}]  # the baseline fits no reward
    (row,) = stop_summary(fit_rows(results))
    assert (row["runs"], row["complete_runs"], row["fits"]) == (2, 1, 4)
    assert (row["target"], row["max_epochs"], row["converged_share"]) == (3, 1, 0.75)
    assert row["last_round_converged_share"] == 0.5  # seed 0's last round hit the cap


def test_conditions_of_one_seed_sharing_a_run_folder_get_their_own_answers(tmp_path):
    """Two MOSAIC conditions of one seed ask the same first queries (the same pre-training);
    each run's own teacher answers every query it asks, recorded under its own session."""
    from oracles import LabelStore

    cfg = tmp_path / "two.yaml"
    cfg.write_text(TINY.replace("conditions: [preference, mosaic_no_highlights]",
                                "conditions: [mosaic_no_highlights, mosaic_oracle_weights]\n"
                                "contrasts: [[mosaic_oracle_weights, mosaic_no_highlights]]"))
    folder = run_experiment(cfg, tmp_path / "run", verbose=0)
    with LabelStore(folder / "labels.sqlite", create=False) as store:
        answers = store.answers()
    by_session: dict[str, list[str]] = {}
    for answer in answers:
        by_session.setdefault(answer.session, []).append(answer.query_id)
    assert len(by_session) == 2 * 3  # 2 conditions x 3 seeds (the held-out ones: replication/)
    for session, queries in by_session.items():
        assert len(queries) == 4 == len(set(queries)), session  # max_feedback, each once
    shared = [set(q) for q in by_session.values()]
    assert any(a & b for i, a in enumerate(shared) for b in shared[i + 1:])  # they coincide
