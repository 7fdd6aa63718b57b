"""Imports run one way (oracles <- prefenvs <- agents <- prefenvs.experiments), no file circles."""

import importlib.util
from pathlib import Path

TOOL = Path(__file__).resolve().parents[1] / "tools" / "check_layers.py"


def _tool():
    spec = importlib.util.spec_from_file_location("check_layers", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_no_import_runs_back_up_a_layer_and_no_file_circle():
    tool = _tool()
    edges = tool.graph(TOOL.parents[1])
    assert tool.back_imports(edges) == []
    assert tool.cycles(edges) == []


def test_the_checker_finds_a_back_import_and_a_circle(tmp_path):
    tool = _tool()
    for pkg in ("oracles", "prefenvs", "agents"):
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "oracles" / "a.py").write_text("def f():\n    import agents.b\n")
    (tmp_path / "agents" / "b.py").write_text("from agents import c\n")
    (tmp_path / "agents" / "c.py").write_text("import agents.b\n")
    edges = tool.graph(tmp_path)
    assert tool.back_imports(edges) == [("oracles.a", "agents.b")]
    assert tool.cycles(edges) == [["agents.b", "agents.c"]]


def test_no_experiment_kind_imports_another():
    tool = _tool()
    root = TOOL.parents[1]
    kinds = tool.folders(root)
    assert {"common", "pebble", "mosaic", "feedback_kinds", "reward_learning"} <= kinds
    assert tool.kind_imports(tool.graph(root), kinds, tool.shims(root)) == []


def test_the_checker_finds_a_kind_importing_another_kind_or_a_shim(tmp_path):
    tool = _tool()
    top = tmp_path / "prefenvs" / "experiments"
    for folder in ("common", "pebble", "mosaic"):
        (top / folder).mkdir(parents=True)
        (top / folder / "__init__.py").write_text("")
    for pkg in ("oracles", "agents"):
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "prefenvs" / "__init__.py").write_text("")
    (top / "__init__.py").write_text("")
    (top / "runs.py").write_text("")  # a framework module
    (top / "old_pebble.py").write_text(
        '"""Kept for old imports: prefenvs.experiments.pebble.runner."""\n'
        "from prefenvs.experiments.pebble.runner import *\n")
    (top / "common" / "settings.py").write_text("from prefenvs.experiments import runs\n")
    (top / "pebble" / "runner.py").write_text(
        "from prefenvs.experiments.common.settings import x\n"
        "from prefenvs.experiments import runs\n")
    (top / "mosaic" / "runner.py").write_text(
        "from prefenvs.experiments.pebble.runner import PebbleSettings\n"  # another kind
        "def f():\n    import prefenvs.experiments.old_pebble\n")  # a shim, lazily
    (top / "common" / "bad.py").write_text("from prefenvs.experiments.mosaic import runner\n")
    root_edges = tool.graph(tmp_path)
    kinds = tool.folders(tmp_path)
    assert kinds == {"common", "pebble", "mosaic"}
    assert tool.shims(tmp_path) == {"prefenvs.experiments.old_pebble"}
    assert tool.kind_imports(root_edges, kinds, tool.shims(tmp_path)) == [
        ("prefenvs.experiments.common.bad", "prefenvs.experiments.mosaic"),
        ("prefenvs.experiments.common.bad", "prefenvs.experiments.mosaic.runner"),
        ("prefenvs.experiments.mosaic.runner", "prefenvs.experiments.old_pebble"),
        ("prefenvs.experiments.mosaic.runner", "prefenvs.experiments.pebble.runner"),
    ]
    assert tool.main(["check_layers", str(tmp_path)]) == 1
