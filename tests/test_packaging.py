"""The wheel holds its data files and works installed, away from the source checkout; its
metadata builds without deprecation warnings; ``make`` takes a torch index.

Builds the wheel (``pip wheel --no-build-isolation``, the backend ``python -m build`` runs too),
installs it with ``--no-deps`` into a fresh venv whose only extra path is this interpreter's
site-packages (a ``.pth`` line: the dependencies are reused, but this checkout's editable
install is not, since ``.pth`` files there are not processed), and runs ``prefenvs demo`` and a
shipped config by name from an empty folder.
"""

import json
import os
import subprocess
import sys
import sysconfig
import warnings
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "--quiet", "-w", str(out), str(ROOT)], check=True, cwd=ROOT)
    (path,) = out.glob("prefenvs-*.whl")
    return path


def test_wheel_holds_the_data_files(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    configs = ROOT / "configs"
    shipped = {p.relative_to(configs).as_posix() for p in configs.rglob("*.yaml")}
    assert {f"prefenvs/configs/{n}" for n in shipped} <= names
    assert {"prefenvs/assets/cup_and_ball.xml", "prefenvs/assets/cup_and_ball_start.npz",
            "oracles/human/static/label.js"} <= names
    templates = {p.name for p in (ROOT / "oracles/human/templates").glob("*.html")}
    assert {f"oracles/human/templates/{t}" for t in templates} <= names


def test_the_license_is_an_spdx_expression_without_deprecation_warnings(wheel, monkeypatch):
    from setuptools.config.pyprojecttoml import apply_configuration
    from setuptools.dist import Distribution
    from setuptools.warnings import SetuptoolsDeprecationWarning

    monkeypatch.chdir(ROOT)
    dist = Distribution()
    with warnings.catch_warnings():
        warnings.simplefilter("error", SetuptoolsDeprecationWarning)  # warned on every install
        apply_configuration(dist, ROOT / "pyproject.toml")
    assert dist.metadata.license_expression == "MIT"
    with zipfile.ZipFile(wheel) as whl:
        (name,) = [n for n in whl.namelist() if n.endswith(".dist-info/METADATA")]
        headers = whl.read(name).decode().split("\n\n", 1)[0].splitlines()
    assert "License-Expression: MIT" in headers
    assert not [h for h in headers if h.startswith("License:")]


@pytest.mark.parametrize("index", [None, "https://download.pytorch.org/whl/cpu"])
def test_make_installs_torch_from_torch_index_url(index):
    env = {k: v for k, v in os.environ.items()
           if k not in ("TORCH_INDEX_URL", "MAKEFLAGS", "MAKELEVEL", "MFLAGS")}
    args = ["make", "-n", "-B", ".venv/.installed"]  # -n: prints, runs nothing
    if index:
        args.append(f"TORCH_INDEX_URL={index}")
    out = subprocess.run(args, cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    (torch,) = [line for line in out.stdout.splitlines() if "install" in line and "torch" in line]
    expected = "-m pip install --quiet torch==2.13.0" + (f" --index-url {index}" if index else "")
    assert torch.endswith(expected), torch  # unset: the configured index, as before


def _venv_with_wheel(wheel: Path, where: Path) -> Path:
    venv = where / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    purelib = Path(subprocess.run(
        [str(venv / "bin" / "python"), "-c",
         "import sysconfig; print(sysconfig.get_path('purelib'))"],
        check=True, capture_output=True, text=True).stdout.strip())
    (purelib / "_prefenvs_deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"),
                    "install", "--no-deps", "--no-index", "--quiet", str(wheel)], check=True)
    return venv


def test_installed_wheel_runs_the_demo_and_shipped_configs_from_another_folder(wheel, tmp_path):
    venv = _venv_with_wheel(wheel, tmp_path)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["MPLBACKEND"] = "Agg"
    where = subprocess.run(
        [str(venv / "bin" / "python"), "-c",
         "import json, prefenvs, oracles.human, prefenvs.resources as r; "
         "from prefenvs.envs.cup_and_ball import ASSET; "
         "print(json.dumps([prefenvs.__file__, oracles.human.__file__, str(r.configs_dir()), "
         "r.shipped_configs(), str(ASSET)]))"],
        cwd=work, env=env, check=True, capture_output=True, text=True)
    prefenvs_file, oracles_file, configs, shipped, asset = json.loads(where.stdout)
    for path in (prefenvs_file, oracles_file, configs, asset):
        assert Path(path).is_relative_to(venv), path  # the installed copy, not the checkout
    assert "pebble_pendulum.yaml" in shipped and "sweeps/front.yaml" in shipped

    demo = subprocess.run([str(venv / "bin" / "prefenvs"), "demo", "--out", "demo", "-q"],
                          cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert demo.returncode == 0, demo.stderr
    written = {p.name for p in (work / "demo").iterdir()}
    assert {"summary.md", "sessions.csv", "labels.sqlite"} <= written

    run = subprocess.run([str(venv / "bin" / "prefenvs"), "run", "configs/elmap_front.yaml",
                          "--out", "front", "-q", "--set", "optimizer.n_evals=40",
                          "--set", "optimizer.pop_size=20"],
                         cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert (work / "front" / "front.npz").is_file()
