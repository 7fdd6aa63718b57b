"""The PrefPPO-vs-PPO table of docs/prefppo.md is generated from the committed CSV and holds."""

import csv
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
CSV = ROOT / "bench" / "results" / "prefppo_cartpole.csv"


def _bench():
    spec = importlib.util.spec_from_file_location("prefppo_cartpole",
                                                  ROOT / "bench" / "prefppo_cartpole.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_docs_table_is_the_csvs():
    assert _bench().docs_block(str(CSV)) in (ROOT / "docs" / "prefppo.md").read_text()


def test_prefppo_reaches_90_percent_of_ppo_on_at_least_three_seeds():
    finals = _bench()._finals(str(CSV))
    assert len(finals["ppo"]) >= 3 and finals["ppo"].keys() == finals["prefppo"].keys()
    mean = {k: sum(r["eval_return"] for r in v.values()) / len(v) for k, v in finals.items()}
    assert mean["prefppo"] >= 0.9 * mean["ppo"]
    assert all(r["labels"] <= 200 for r in finals["prefppo"].values())
    with CSV.open() as fh:
        assert {r["timestep"] for r in csv.DictReader(fh)} >= {"50000"}
