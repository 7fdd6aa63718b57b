"""The PrefPPO-vs-PPO comparison of docs/prefppo.md: its summary CSV is the raw CSV's, and holds.

(``tests/test_doc_tables.py`` keeps the docs table equal to the summary CSV.)
"""

import csv
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
RAW = ROOT / "bench" / "results" / "prefppo_cartpole.csv"
SUMMARY = ROOT / "bench" / "results" / "prefppo_cartpole_summary.csv"


def _bench():
    spec = importlib.util.spec_from_file_location("prefppo_cartpole",
                                                  ROOT / "bench" / "prefppo_cartpole.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_summary_is_the_raw_csvs(tmp_path):
    _bench().write_summary(str(RAW), str(tmp_path / "summary.csv"))
    assert (tmp_path / "summary.csv").read_text() == SUMMARY.read_text()


def test_the_comparison_has_three_seeds_of_each_at_the_stated_budget():
    finals = _bench()._finals(str(RAW))
    assert len(finals["ppo"]) >= 3 and finals["ppo"].keys() == finals["prefppo"].keys()
    assert all(r["labels"] <= 200 for r in finals["prefppo"].values())
    with RAW.open() as fh:
        assert {r["timestep"] for r in csv.DictReader(fh)} >= {"50000"}
