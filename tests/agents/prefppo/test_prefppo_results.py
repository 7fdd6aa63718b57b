"""The PrefPPO-vs-PPO comparison of docs/prefppo.md: its summary CSV is the raw CSV's, and holds.

(``tests/test_doc_tables.py`` keeps the docs table equal to the summary CSV.)
"""

import csv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
RAW = ROOT / "bench" / "results" / "prefppo_cartpole.csv"
SUMMARY = ROOT / "bench" / "results" / "prefppo_cartpole_summary.csv"


@pytest.fixture
def bench(load_script):
    return load_script("bench/prefppo_cartpole.py")


def test_the_summary_and_variant_tables_are_the_raw_csvs(tmp_path, bench):
    bench.write_tables(out=tmp_path)
    for name in ["prefppo_cartpole_summary.csv", *bench.TABLES]:
        assert (tmp_path / name).read_text() == (SUMMARY.parent / name).read_text(), name


def test_prefppo_reaches_90_percent_of_ppo_on_every_seed_at_the_stated_budget(bench):
    finals = bench._finals(str(RAW))
    assert len(finals["ppo"]) >= 3 and finals["ppo"].keys() == finals["prefppo"].keys()
    assert all(r["labels"] <= 400 for r in finals["prefppo"].values())
    assert all(r["timestep"] == 100_000 for v in finals.values() for r in v.values())
    ppo = sum(r["eval_return"] for r in finals["ppo"].values()) / len(finals["ppo"])
    assert all(r["eval_return"] >= 0.9 * ppo for r in finals["prefppo"].values())
    with RAW.open() as fh:
        assert {r["learner"] for r in csv.DictReader(fh)} == {"ppo", "prefppo"}
