"""Config bounds that held for files only, or not at all: ``--set`` values, duplicate keys,
huge integers, deep nesting and a population too large for the memory; each is a
ConfigError that names the problem (never a traceback, never a huge expansion)."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from oracles.errors import ConfigError
from prefenvs.elmap import budget
from prefenvs.experiments.cli import main
from prefenvs.experiments.config import (
    MAX_CONFIG_NODES,
    apply_overrides,
    load_config,
)


def _bomb(levels: int = 9) -> str:
    """A flow-YAML alias bomb: 10**levels values once expanded, under 300 characters."""
    parts = ["&a [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, levels):
        prev, name = chr(ord("a") + i - 1), chr(ord("a") + i)
        parts.append(f"&{name} [{', '.join(['*' + prev] * 10)}]")
    return "[" + ", ".join(parts) + "]"


def test_an_alias_bomb_in_set_is_refused_at_once():
    value = _bomb()
    assert len(value) < 400
    start = time.perf_counter()
    with pytest.raises(ConfigError, match=f"more than {MAX_CONFIG_NODES} values") as err:
        apply_overrides({}, [f"generalize={value}"], "c.yaml")
    assert time.perf_counter() - start < 5  # was 26 s and a 580 MB message
    assert "override 'generalize'" in str(err.value) and len(str(err.value)) < 1000


def test_an_alias_bomb_in_set_key_points_is_a_short_cli_error(tmp_path, capsys):
    config = tmp_path / "c.yaml"
    config.write_text("experiment: front\n")
    code = main(["run", str(config), "--out", str(tmp_path / "out"), "-q",
                 "--set", f"key_points={_bomb()}"])
    err = capsys.readouterr().err
    assert code == 2 and f"more than {MAX_CONFIG_NODES} values" in err and len(err) < 1000
    assert not (tmp_path / "out").exists()


def test_a_set_value_holds_the_file_bounds():
    with pytest.raises(ConfigError, match="has 10001 characters"):
        apply_overrides({}, ["demo.source=" + "a" * 10_001])
    with pytest.raises(ConfigError, match="'a' is given twice"):
        apply_overrides({}, ["optimizer={a: 1, a: 2}"])
    with pytest.raises(ConfigError, match="an integer of 5000 digits"):
        apply_overrides({}, ["optimizer.seed=" + "9" * 5000])
    assert apply_overrides({}, ["optimizer.seed=7"]) == {"optimizer": {"seed": 7}}


def test_duplicate_keys_are_an_error_naming_both_lines(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("optimizer:\n  seed: 1\ndemo:\n  n: 50\noptimizer:\n  seed: 2\n")
    with pytest.raises(ConfigError, match=r"the key 'optimizer' is given twice \(first on line "
                                          r"1\)") as err:
        load_config(path)
    assert "line 5" in str(err.value)
    path.write_text("optimizer:\n  seed: 1\n  seed: 1\n")  # equal values are still two keys
    with pytest.raises(ConfigError, match="'seed' is given twice"):
        load_config(path)


def test_merge_keys_may_still_be_overridden(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("optimizer:\n  <<: {seed: 1, pop_size: 20}\n  seed: 3\n  n_evals: 40\n")
    config = load_config(path)
    assert (config.optimizer.seed, config.optimizer.pop_size) == (3, 20)


@pytest.mark.parametrize("text, message", [
    ("optimizer:\n  seed: " + "1" * 5000 + "\n", "an integer of 5000 digits"),
    ("optimizer:\n  seed: -" + "1" * 4301 + "\n", "an integer of 4301 digits"),
    ("key_points: " + "[" * 5000 + "]" * 5000 + "\n", "nests deeper than 100 levels"),
    ("demo: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n", "nests deeper than 100 levels"),
    ("".join(f"{' ' * i}k{i}:\n" for i in range(150)), "nests deeper than 100 levels"),
])
def test_huge_integers_and_deep_nesting_are_config_errors(tmp_path, text, message):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_config(path)


def test_a_population_beyond_the_memory_is_refused_with_the_number(tmp_path, monkeypatch):
    path = tmp_path / "c.yaml"
    path.write_text("optimizer:\n  pop_size: 100000\n  n_evals: 100000\n")
    with pytest.raises(ConfigError, match=r"key 'optimizer': Value error, pop_size 100000 "
                                          r"needs about 111.8 GiB of memory"):
        load_config(path)  # more than any machine this runs on has free
    monkeypatch.setattr(budget, "available_memory_bytes", lambda: 2**30)
    path.write_text("optimizer:\n  pop_size: 10000\n  n_evals: 10000\n")
    with pytest.raises(ConfigError, match=r"1.1 GiB of memory.*more than the 1.0 GiB"):
        load_config(path)
    path.write_text("optimizer:\n  pop_size: 100\n")
    assert load_config(path).optimizer.pop_size == 100


def test_pareto_front_counts_the_demonstration_too(monkeypatch):
    from prefenvs.elmap.front import pareto_front

    need = budget.front_memory_bytes(1000, 5000)
    assert need == 12 * 1000**2 + 170 * 5000 * 1000
    monkeypatch.setattr(budget, "available_memory_bytes", lambda: int(need) - 1)
    demo = np.cumsum(np.ones((5000, 2)), axis=0)
    with pytest.raises(ValueError, match="pop_size 1000 needs about 0.8 GiB"):
        pareto_front(demo, n_evals=1000, pop_size=1000)


@pytest.mark.parametrize("literal, message", [
    ("0x" + "f" * 200, "an integer of 200 hex digits"),
    ("0x" + "f" * 2000, "an integer of 2000 hex digits"),  # was an OverflowError traceback
    ("0b" + "1" * 400, "an integer of 400 binary digits"),
    ("0" + "7" * 200, "an integer of 200 octal digits"),  # YAML 1.1 octal
    ("1_" * 100 + "1", "an integer of 101 digits"),
    ("-0x1" + "f" * 83, r"an integer of 101 decimal digits"),  # 333 bits: checked once read
])
def test_every_integer_form_is_bounded_by_its_decimal_digits(tmp_path, capsys, literal,
                                                              message):
    path = tmp_path / "c.yaml"
    path.write_text(f"experiment: front\noptimizer:\n  seed: {literal}\n")
    with pytest.raises(ConfigError, match=message):
        load_config(path)
    path.write_text("experiment: front\n")
    assert main(["run", str(path), "--out", str(tmp_path / "r"), "--set",
                 f"optimizer.seed={literal}"]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and "Traceback" not in err and "OverflowError" not in err
    assert not (tmp_path / "r").exists()


def test_integers_within_the_bound_still_read_in_every_form():
    from prefenvs.experiments.config import parse_yaml

    text = "[0x10, 0b101, 017, 1_000, 190:20:30, " + "9" * 100 + ", 0x" + "f" * 83 + "]"
    assert parse_yaml(text, "s") == [16, 5, 15, 1000, 685230, int("9" * 100),
                                      int("f" * 83, 16)]


@pytest.mark.parametrize("setting, value, message", [
    ("sac.buffer_size", "100000000000", r"sac\.buffer_size=100000000000 needs at least "
                                        r"2,400,000,000,000 bytes"),
    ("sac.net_arch", "[100000000,100000000]", r"sac\.net_arch=\[100000000, 100000000\] needs "
                                              r"at least 560,000,022,400,000,064 bytes"),
    ("ppo.net_arch", "[100000000,100000000]", r"ppo\.net_arch=.* needs at least"),
    ("ppo.segment_buffer_size", "100000000000", r"ppo\.segment_buffer_size=.* needs at least"),
    ("pebble.reward_hidden", "[100000000,100000000]", r"pebble\.reward_hidden=.* needs at"),
])
def test_memory_sized_settings_are_refused_up_front_naming_the_bytes(tmp_path, capsys,
                                                                     monkeypatch, setting,
                                                                     value, message):
    monkeypatch.setattr(budget, "available_memory_bytes", lambda: 64 * 2**30)
    path = tmp_path / "p.yaml"
    path.write_text("experiment: pebble\nenv_id: Pendulum-v1\ntotal_timesteps: 10\n")
    assert main(["run", str(path), "--out", str(tmp_path / "r"), "--set",
                 f"{setting}={value}", "-q"]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert "more than 90% of the 68,719,476,736 bytes (64.0 GiB)" in err
    assert "Traceback" not in err and not (tmp_path / "r").exists()


def test_settings_that_fit_pass_the_memory_check(monkeypatch):
    from prefenvs.experiments.common.settings import SacSettings
    from prefenvs.experiments.guards import check_memory, mlp_parameters

    assert mlp_parameters([8, 4]) == (1 + 1) * 8 + (8 + 1) * 4 + (4 + 1) * 1
    monkeypatch.setattr(budget, "available_memory_bytes", lambda: 2**30)
    assert SacSettings(buffer_size=1_000_000).buffer_size == 1_000_000  # 24 MB of 1 GiB
    check_memory("x", 1, 0.9 * 2**30, "all of it")  # at the margin: allowed
    with pytest.raises(ValueError, match="x=1 needs at least"):
        check_memory("x", 1, 0.9 * 2**30 + 1, "one byte more")
