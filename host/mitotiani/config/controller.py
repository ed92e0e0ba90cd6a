"""``[controller]`` (the gain, consensus on or off, the graph) and ``[[variants]]``, the runs
of an experiment set, each overriding some of them."""
from __future__ import annotations

from pydantic import field_validator, model_validator
from pydantic.dataclasses import dataclass

from mitotiani.config.graph import GRAPH_KEYS, Graph
from mitotiani.config.timed import Perturbation
from mitotiani.config.types import TABLE, FileName, Flag, Number


@dataclass(frozen=True, config=TABLE, kw_only=True)
class ControllerConfig(Graph):
    alpha: Number = 0.25
    consensus: Flag = True

    @model_validator(mode="before")
    @classmethod
    def _full_by_default(cls, data: object) -> object:
        if isinstance(data, dict) and not any(k in data for k in GRAPH_KEYS):
            return {**data, "topology": "full"}
        return data

    @field_validator("alpha")
    @classmethod
    def _converges(cls, alpha: float) -> float:
        if not alpha > 0:
            raise ValueError(f"must be > 0 for the error to converge (eq. 9), got {alpha:g}")
        return alpha


@dataclass(frozen=True, config=TABLE, kw_only=True)
class Variant(Graph):
    """One run of an experiment set; what it leaves out comes from [controller] and the
    top-level [[perturbations]] (filled in by ExperimentConfig)."""
    name: FileName
    consensus: Flag | None = None
    perturbations: tuple[Perturbation, ...] | None = None
