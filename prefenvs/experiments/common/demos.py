"""The demonstrations and the front optimizer that the front and option-study kinds share.

``demo`` and ``optimizer``/``front`` config sections (:class:`DemoConfig`,
:class:`OptimizerConfig`), reading the demonstration a config names
(:func:`load_demo_source`), and the front's keyword arguments (:func:`front_kwargs`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from prefenvs.elmap.demos import load_demonstration, load_demonstration_and_gripper
from prefenvs.elmap.synthetic import synthetic_demo
from prefenvs.experiments.config import FileSource, Seed, StrictModel

__all__ = ["LOG10_WEIGHT_LIMIT", "SYNTHETIC_PREFIX", "DemoConfig", "OptimizerConfig",
           "check_source", "front_kwargs", "load_demo_and_gripper", "load_demo_source"]

SYNTHETIC_PREFIX = "synthetic:"
"""``demo.source`` prefix of a generated demonstration (``synthetic:reach``)."""
LOG10_WEIGHT_LIMIT = 15.0
"""Largest |log10| of an elastic-map weight bound: the paper's range is [0, 1e10]; beyond
1e15 the weight ratios exceed float64's resolution (1e-16) and the solve loses every digit."""


class DemoConfig(FileSource):
    """Where the demonstration comes from."""

    source: str = "synthetic:reach"
    """A file path (.npy, .npz, .csv, .txt, .h5, .hdf5, .mat) or ``synthetic:NAME``.

    A relative path in a YAML file is relative to the folder of that file."""
    index: int = Field(0, ge=0, le=1_000_000)
    """Which demonstration of a file holding several."""
    key: str | None = None
    """Dataset path in an HDF5/npz file, or the struct field of a .mat file."""
    n: int | None = Field(200, ge=5)
    """Resample to this many points by arc length; ``None`` keeps the file's points."""
    noise: float = Field(0.002, ge=0.0)
    """Gaussian noise (metres) added to a synthetic demonstration; ignored for files."""
    seed: Seed = 0
    """Seed of the synthetic noise."""
    gripper: int | str | None = None
    """The file's gripper channel, whose open/close events become key points: a column
    (index, or header name) of a ``.csv``/``.txt``/``.npy`` file, or the array, dataset or
    struct field of a ``.npz``/``.h5``/``.mat`` file (``prefenvs.elmap.load_gripper``)."""

    @model_validator(mode="after")
    def _gripper_needs_a_file(self) -> DemoConfig:
        if (self.gripper is not None and isinstance(self.source, str)
                and self.source.startswith(SYNTHETIC_PREFIX)):
            raise ValueError(f"gripper names a channel of a file; {self.source} has none")
        return self

    @field_validator("source")
    @classmethod
    def _known_source(cls, source: str | None) -> str | None:
        return None if source is None else check_source(source)


def check_source(source: str) -> str:
    """``source`` itself if it names a file or a known ``synthetic:NAME``, else ValueError."""
    from prefenvs.elmap.synthetic import SYNTHETIC_DEMOS

    if source.startswith(SYNTHETIC_PREFIX):
        name = source[len(SYNTHETIC_PREFIX):]
        if name not in SYNTHETIC_DEMOS:
            raise ValueError(f"unknown synthetic demonstration {name!r}; choose one of "
                             f"{', '.join(SYNTHETIC_PREFIX + n for n in SYNTHETIC_DEMOS)}")
    elif not source.strip():
        raise ValueError("source must name a file or synthetic:NAME, got an empty string")
    return source


class OptimizerConfig(StrictModel):
    """Meta-optimization of the five elastic-map weights."""

    algorithm: Literal["nsga2", "nsga3"] = "nsga2"
    n_evals: int = Field(1000, ge=4, le=10_000_000)
    pop_size: int = Field(100, ge=4, le=100_000)
    seed: Seed = 0
    log10_low: float = Field(-6.0, ge=-LOG10_WEIGHT_LIMIT, le=LOG10_WEIGHT_LIMIT)
    log10_high: float = Field(6.0, ge=-LOG10_WEIGHT_LIMIT, le=LOG10_WEIGHT_LIMIT)
    weight_scale: Literal["log10", "linear"] = "log10"
    """``log10``: log10 weights in [log10_low, log10_high] (ours); ``linear``: the paper's
    [0, 1e10] box (see :class:`prefenvs.elmap.front.ElmapProblem`)."""

    @model_validator(mode="after")
    def _check_budget(self) -> OptimizerConfig:
        if self.n_evals < self.pop_size:
            raise ValueError(f"n_evals ({self.n_evals}) must be >= pop_size ({self.pop_size})")
        if not self.log10_low < self.log10_high:
            raise ValueError(
                f"log10_low ({self.log10_low}) must be < log10_high ({self.log10_high})"
            )
        from prefenvs.elmap.budget import check_front_memory

        check_front_memory(self.pop_size, 0)  # the demonstration's share is checked on the run
        return self


def front_kwargs(opt: OptimizerConfig) -> dict:
    """The keyword arguments of :func:`prefenvs.elmap.pareto_front` an optimizer config gives."""
    return {"n_evals": opt.n_evals, "pop_size": opt.pop_size, "algorithm": opt.algorithm,
            "seed": opt.seed, "log10_bounds": (opt.log10_low, opt.log10_high),
            "weight_scale": opt.weight_scale}


def load_demo_source(cfg: DemoConfig) -> np.ndarray:
    """The demonstration a config names: a file, or ``synthetic:NAME`` (generated here).

    Returns:
        Demonstration, shape (n, d).
    """
    return load_demo_and_gripper(cfg)[0]


def load_demo_and_gripper(cfg: DemoConfig) -> tuple[np.ndarray, np.ndarray | None]:
    """The demonstration a config names and its gripper channel, resampled alike.

    Returns:
        Demonstration, shape (n, d), and the gripper signal, shape (n,), or None when the
        config names no ``gripper`` channel.
    """
    if cfg.source.startswith(SYNTHETIC_PREFIX):
        name = cfg.source[len(SYNTHETIC_PREFIX):]
        return synthetic_demo(name, n=cfg.n or 200, noise=cfg.noise, seed=cfg.seed), None
    if cfg.gripper is None:
        return load_demonstration(cfg.source, n=cfg.n, index=cfg.index, key=cfg.key), None
    return load_demonstration_and_gripper(cfg.source, cfg.gripper, n=cfg.n, index=cfg.index,
                                          key=cfg.key)
