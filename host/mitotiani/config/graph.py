"""Who listens to whom: one of a named topology, an adjacency matrix or an edge list, as
``[controller]`` and each ``[[variants]]`` give it. Shapes are checked here against the
robots; connectivity, symmetry and edge indices by mitotiani.control.topology when the
controller is built (mitotiani.runner.build)."""
from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator
from pydantic.dataclasses import dataclass

from mitotiani.config.errors import Below
from mitotiani.config.types import TABLE, Flag, Matrix, context

TOPOLOGIES = ("full", "ring", "tree", "path", "star")
GRAPH_KEYS = ("topology", "adjacency", "edges")


def _edge(k: int, value: object) -> tuple:
    if not isinstance(value, (list, tuple)) or len(value) not in (2, 3):
        raise Below(f"[{k}]", f"must be [i, j] or [i, j, weight], got {value!r}")
    return tuple(value)


@dataclass(frozen=True, config=TABLE, kw_only=True)
class Graph:
    topology: Literal[TOPOLOGIES] | None = None
    adjacency: Matrix | None = None
    # [i, j] or [i, j, weight], 0-based; indices are checked when the topology is built.
    edges: Annotated[tuple[tuple, ...], Field(min_length=1)] | None = None
    directed: Flag = False        # adjacency/edges: row i lists whom agent i listens to

    @model_validator(mode="before")
    @classmethod
    def _one_graph(cls, data: object) -> object:
        if not isinstance(data, dict):            # built in Python: already checked
            return data
        given = [k for k in GRAPH_KEYS if k in data]
        if len(given) > 1:
            raise Below(given[1], f"give one of topology, adjacency or edges, not "
                                  f"{' and '.join(given)}")
        if "directed" in data and not {"adjacency", "edges"} & set(given):
            raise Below("directed", "only used with adjacency or edges (the named topologies "
                                    "are undirected)")
        return data

    @field_validator("edges", mode="before")
    @classmethod
    def _edges(cls, value: object) -> object:
        if isinstance(value, list):
            return [_edge(k, e) for k, e in enumerate(value)]
        return value

    @field_validator("adjacency")
    @classmethod
    def _square(cls, value: Matrix | None, info: ValidationInfo) -> Matrix | None:
        n = context(info).get("n")
        if value is None or n is None:
            return value
        if len(value) != n:
            raise ValueError(f"must be an {n}x{n} matrix (one row per robot), got "
                             f"{len(value)} rows")
        for i, row in enumerate(value):
            if len(row) != n:
                raise Below(f"[{i}]", f"must have {n} entries (one per robot), got {len(row)}")
            if any(v < 0 for v in row):
                raise Below(f"[{i}]", "weights must be >= 0")
            if row[i] != 0:
                raise Below(f"[{i}][{i}]", "the diagonal must be 0 (no self-loops)")
        return value

    @property
    def given(self) -> bool:
        """Whether a graph was written here (a variant without one keeps the controller's)."""
        return any(getattr(self, k) is not None for k in GRAPH_KEYS)
