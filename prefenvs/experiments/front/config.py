"""The ``front`` kind's config: a demonstration, its key points, the optimizer, reuses."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from prefenvs.elmap.keypoints import KeyPointSet
from prefenvs.experiments.common.demos import DemoConfig, OptimizerConfig
from prefenvs.experiments.config import StrictModel

__all__ = ["FrontConfig", "GeneralizeConfig", "Point"]


Point = list[Annotated[float, Field(allow_inf_nan=False)]]
"""A position with one value per demonstration dimension (metres for the bundled demos)."""


class GeneralizeConfig(StrictModel):
    """A new start and end for the front's weights (``prefenvs.elmap.generalization_targets``).

    Give each end as a position or as a shift of the demonstration's; unset ends stay put.
    """

    start: Point | None = None
    end: Point | None = None
    start_shift: Point | None = None
    end_shift: Point | None = None

    @model_validator(mode="after")
    def _one_per_end(self) -> GeneralizeConfig:
        for end in ("start", "end"):
            if getattr(self, end) is not None and getattr(self, f"{end}_shift") is not None:
                raise ValueError(f"give {end} or {end}_shift, not both")
        if all(v is None for v in (self.start, self.end, self.start_shift, self.end_shift)):
            raise ValueError("a generalization moves the start or the end: set start, end, "
                             "start_shift or end_shift")
        return self

    def endpoints(self, demo: Any) -> tuple[Any, Any]:
        """(start, end) positions for a demonstration of shape (n, d); None keeps one."""
        import numpy as np

        x = np.asarray(demo, dtype=np.float64)
        start = self.start if self.start_shift is None else x[0] + np.asarray(self.start_shift)
        end = self.end if self.end_shift is None else x[-1] + np.asarray(self.end_shift)
        return start, end


class FrontConfig(StrictModel):
    """A Pareto-front experiment: ``prefenvs demo`` and ``prefenvs front`` run this."""

    experiment: Literal["front"] = "front"
    demo: DemoConfig = DemoConfig()
    key_point_set: KeyPointSet = "paper"
    """Named key points: ``"paper"`` (start, end, per-axis extrema and gripper events, Sec. 2.1
    of the paper) or ``"ends"`` (start, end and gripper events; our departure), see
    :data:`prefenvs.elmap.keypoints.KEY_POINT_SETS`."""
    key_points: list[int] = []
    """Indices constrained in addition to the named key points (negative: from the end)."""
    optimizer: OptimizerConfig = OptimizerConfig()
    generalize: list[GeneralizeConfig] = []
    """New starts and ends on which the front's weights are reused; each writes a figure
    ``generalization-<i>.png``."""

    @model_validator(mode="after")
    def _key_points_in_range(self) -> FrontConfig:
        n = self.demo.n
        bad = [k for k in self.key_points if n is not None and not -n <= k < n]
        if bad:
            raise ValueError(f"key_points {bad} are outside the demonstration's {n} points "
                             f"(demo.n); use indices in [{-n}, {n - 1}]")
        return self
