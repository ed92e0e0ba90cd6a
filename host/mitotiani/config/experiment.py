"""The model of an experiment config file: one TOML file describes robots, camera,
controller, formation, stages, perturbations and simulation settings (docs/experiments.md).

Why pydantic (v2): its dataclasses keep the frozen-dataclass API the runner, the simulator
and the tests read (attributes, dataclasses.replace), its errors carry the location of the
culprit, which becomes the dotted key the user must change (mitotiani.config.errors), and
``extra="forbid"`` refuses a misspelt key. msgspec is faster, but it gives the location
only inside its message text and has no validation context to resolve relative paths and
robot names against the file being read; a config is read once per run, so speed is moot.

Fields are validated in their order here, so the run's length and the robots are known
(in the validation context) when later tables refer to them. Checks that need the rest of
the system (geometry, stability, ports) are in mitotiani.runner.checks.
"""
from __future__ import annotations

import dataclasses
from typing import Annotated

from pydantic import Field, ValidationInfo, field_validator, model_validator
from pydantic.dataclasses import dataclass

from mitotiani.config.camera import CameraConfig
from mitotiani.config.controller import ControllerConfig, Variant
from mitotiani.config.errors import NOT_A_KEY, Below, ConfigError
from mitotiani.config.formation import FormationConfig
from mitotiani.config.robots import RobotConfig, Robots
from mitotiani.config.safety import SafetyConfig
from mitotiani.config.simulation import SimulationConfig
from mitotiani.config.stages import SHIPPED_CONVERGE_S, Stages
from mitotiani.config.timed import Perturbation
from mitotiani.config.types import (TABLE, FileName, Integer, NonNegative, NonNegativeInteger,
                                    Positive, context)

# The report reads a run's whole log into memory: 30 fps x 30 columns x 8 B per robot is
# ~26 MB per robot-hour. The checks before a run (the whole path sampled every 50 ms) take
# ~0.2 s per hour since they are vectorised; lab runs last minutes.
MAX_DURATION_S = 3600.0
# A job of `seeds` runs per variant; beyond this it is a sweep (mitotiani sweep resumes).
MAX_SEEDS = 1000
Seeds = Annotated[Integer, Field(ge=1, le=MAX_SEEDS)]


def _table():
    """A table left out of the file: its defaults, validated like a written one."""
    return Field(default_factory=dict, validate_default=True)


@dataclass(frozen=True, config=TABLE)
class ExperimentSection:
    name: FileName = "experiment"
    duration_s: Positive = 60.0
    seed: NonNegativeInteger = 1
    # Every variant runs on the seeds seed, seed + 1, ..., seed + seeds - 1 (the same starts,
    # fleet draw and noise for every variant); the report gives mean ± 95 % CI over them.
    seeds: Seeds = 1
    # Simulation with pose_mode = "rendered" and seeds > 1: the statistics come from fast
    # pose runs of every seed; the first rendered_seeds seeds also run rendered (video,
    # trajectories, and the check that rendered agrees with its fast twin).
    rendered_seeds: NonNegativeInteger = 1

    @field_validator("duration_s")
    @classmethod
    def _bounded(cls, duration: float) -> float:
        if duration > MAX_DURATION_S:
            raise ValueError(f"must be at most {MAX_DURATION_S:g} s, got {duration:g} s: "
                             "split a longer experiment into runs")
        return duration


@dataclass(frozen=True, config=TABLE)
class Workspace:
    """Floor area seen by the camera, centred on the world origin."""
    width_m: Positive = 4.13
    height_m: Positive = 2.32
    start_margin_m: NonNegative = 0.15      # random starts keep this far from the edge


@dataclass(frozen=True, config=TABLE, kw_only=True)
class ExperimentConfig:
    experiment: ExperimentSection = _table()
    stages: Stages = _table()
    workspace: Workspace = _table()
    robots: Robots = Field((), validate_default=True)
    camera: CameraConfig = _table()
    controller: ControllerConfig = _table()
    formation: FormationConfig = _table()
    perturbations: tuple[Perturbation, ...] = ()
    simulation: SimulationConfig = _table()
    safety: SafetyConfig = _table()
    variants: tuple[Variant, ...] = ()
    # The file read (set by parse_config from the validation context); not a key of it.
    source: str = dataclasses.field(default="", metadata={NOT_A_KEY: True})

    @model_validator(mode="before")
    @classmethod
    def _source(cls, data: object, info: ValidationInfo) -> object:
        if isinstance(data, dict) and "source" in context(info):
            if "source" in data:
                keys = [f.name for f in dataclasses.fields(cls) if not f.metadata.get(NOT_A_KEY)]
                raise Below("source", f"unknown key (allowed: {', '.join(keys)})")
            return {**data, "source": context(info)["source"]}
        return data

    @field_validator("experiment")
    @classmethod
    def _tell_duration(cls, exp: ExperimentSection, info: ValidationInfo) -> ExperimentSection:
        context(info).update(duration_s=exp.duration_s)
        return exp

    @field_validator("stages")
    @classmethod
    def _converge_in_run(cls, stages: Stages, info: ValidationInfo) -> Stages:
        exp = info.data.get("experiment")
        if exp is None or stages.converge_s < exp.duration_s:
            return stages
        # Name the value that was changed: a run cut short, or a longer convergence stage.
        if stages.converge_s <= SHIPPED_CONVERGE_S:
            raise ConfigError("experiment.duration_s", "must be longer than the convergence "
                              f"stage (stages.converge_s = {stages.converge_s:g} s), got "
                              f"{exp.duration_s:g} s; a shorter run needs a shorter "
                              "stages.converge_s")
        raise Below("converge_s", f"must be shorter than the run ({exp.duration_s:g} s)")

    @field_validator("robots")
    @classmethod
    def _tell_robots(cls, robots: tuple[RobotConfig, ...], info: ValidationInfo):
        for i, r in enumerate(robots):
            if r.marker_id is None:
                raise Below(f"[{i}].marker_id", "missing: the camera finds each robot by "
                                                "its ArUco marker")
        context(info).update(robot_names=[r.name for r in robots], n=len(robots))
        return robots

    @field_validator("variants")
    @classmethod
    def _fill_variants(cls, variants: tuple[Variant, ...], info: ValidationInfo):
        """What a variant leaves out comes from [controller] and [[perturbations]]."""
        ctrl, perts = info.data.get("controller"), info.data.get("perturbations")
        if ctrl is None or perts is None:
            return variants
        seen: dict[str, int] = {}
        out = []
        for i, v in enumerate(variants):
            if v.name in seen:
                raise Below(f"[{i}].name", f"{v.name!r} is already used by variants[{seen[v.name]}]")
            seen[v.name] = i
            graph = {} if v.given else {k: getattr(ctrl, k)
                                        for k in ("topology", "adjacency", "edges", "directed")}
            out.append(dataclasses.replace(
                v, **graph, consensus=ctrl.consensus if v.consensus is None else v.consensus,
                perturbations=perts if v.perturbations is None else v.perturbations))
        return tuple(out)

    # ------------------------------------------------------------ what the runner reads
    @property
    def name(self) -> str:
        return self.experiment.name

    @property
    def duration_s(self) -> float:
        return self.experiment.duration_s

    @property
    def seed(self) -> int:
        return self.experiment.seed

    @property
    def seed_list(self) -> list[int]:
        """The seeds every variant runs on."""
        return [self.seed + k for k in range(self.experiment.seeds)]

    @property
    def converge_s(self) -> float:
        return self.stages.converge_s

    @property
    def workspace_m(self) -> tuple[float, float]:
        return self.workspace.width_m, self.workspace.height_m

    @property
    def start_margin_m(self) -> float:
        return self.workspace.start_margin_m

    @property
    def n(self) -> int:
        return len(self.robots)

    def runs(self) -> list[ExperimentConfig]:
        """One config per variant (or this config alone), with the overrides applied."""
        if not self.variants:
            return [self]
        return [self.with_variant(v) for v in self.variants]

    def with_variant(self, v: Variant) -> ExperimentConfig:
        ctrl = dataclasses.replace(self.controller, topology=v.topology, adjacency=v.adjacency,
                                   edges=v.edges, directed=v.directed, consensus=v.consensus)
        return dataclasses.replace(self, experiment=dataclasses.replace(self.experiment, name=v.name),
                                   controller=ctrl, perturbations=v.perturbations, variants=())
