"""A sweep over an experiment kind registered outside prefenvs, one of whose runs kills its
worker process: the kind is found in the workers, the crash is recorded, the others finish."""

import importlib
import os
import sys
import textwrap

import numpy as np
import pytest
import yaml

from prefenvs.experiments import registry as experiments
from prefenvs.experiments.report import write_report
from prefenvs.experiments.sweep import run_sweep

TOY = textwrap.dedent('''
    import os
    from prefenvs.experiments.config import StrictModel
    from prefenvs.experiments.registry import register_experiment

    class ToyConfig(StrictModel):
        experiment: str = "toy"
        x: float = 1.0
        seed: int = 0
        crash: bool = False

    def run(config, out_dir, verbose):
        if config.crash:
            os._exit(3)  # a hard crash: no exception, no traceback
        out_dir.mkdir(parents=True, exist_ok=True)
        y = config.x * (config.seed + 1)
        (out_dir / "metrics.csv").write_text(f"metric,value\\ntoy/y,{y}\\n")
        rows = "".join(f"{t},{config.x * t + config.seed}\\n" for t in range(4))
        (out_dir / "curve.csv").write_text("step,toy/curve\\n" + rows)
        return out_dir

    register_experiment("toy", ToyConfig, run, "sweep test kind")
''')


@pytest.fixture
def toy_kind(tmp_path, monkeypatch):
    (tmp_path / "prefenvs_toy_kind.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        p for p in (str(tmp_path), os.environ.get("PYTHONPATH")) if p))  # spawned workers
    experiments.experiment_kinds()  # load the shipped kinds first, then restore afterwards
    monkeypatch.setattr(experiments, "_REGISTRY", dict(experiments._REGISTRY))
    importlib.import_module("prefenvs_toy_kind")
    yield
    sys.modules.pop("prefenvs_toy_kind", None)


def test_any_kind_and_a_crashing_worker(toy_kind, tmp_path):
    path = tmp_path / "toy_sweep.yaml"
    path.write_text(yaml.safe_dump({
        "base": {"experiment": "toy"},
        "conditions": [{"name": "one", "set": {"x": 1.0}}, {"name": "three", "set": {"x": 3.0}},
                       {"name": "boom", "set": {"crash": True}}],  # last: runs after the others
        "seeds": {"keys": "seed", "values": [0, 1, 2]},  # n = 3: the fewest a test is run at
        "report": {"tests": [{"metric": "toy/y", "factor": "condition", "test": "ttest",
                              "a": "one", "b": "three"}]},
    }))
    out = tmp_path / "out"
    result = run_sweep(path, out, workers=1, verbose=0)
    assert result.n_runs == 9
    failed = result.failed
    assert failed and all(run_id.startswith("c2-boom/") for run_id in failed)
    assert "BrokenProcessPool" in result.records[failed[0]]["error"]
    for record in result.records.values():
        if record["status"] == "ok":
            x = {"one": 1.0, "three": 3.0}[record["factors"]["condition"]]
            assert record["metrics"] == {"toy/y": x * (record["seed"] + 1)}
    report = write_report(out)
    (test,) = report.tests
    assert (test.n_a, test.n_b) == (3, 3)  # one: y = 1, 2, 3; three: y = 3, 6, 9
    # Student's t with the pooled variance: variances 1 and 9, pooled 5
    assert test.statistic == pytest.approx((2.0 - 6.0) / np.sqrt(5.0 * (1 / 3 + 1 / 3)))
    curves = {c.condition: c for c in report.curves}
    assert set(curves) == {"one", "three"}  # the crashed condition has none
    np.testing.assert_allclose(curves["three"].mean, 3.0 * np.arange(4) + 1.0)  # seeds 0, 1, 2
