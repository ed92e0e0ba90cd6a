"""Experiment configuration: one TOML file describes robots, camera, controller, formation,
stages, perturbations and simulation settings. Parsing checks every key it reads and raises
`ConfigError` naming the key and the reason, so that nothing moves on a bad config.

Checks that need other parts of the system (the formation's geometry, the topology's
stability, the ports) live in `mitotiani.runner.checks`; `load_config` runs both.
"""
from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from mitotiani.robot import RobotDescription, RobotDescriptionError, load_robot

DEFAULT_CONFIG = "paper"
TOPOLOGIES = ("full", "ring", "tree", "path", "star")
FORMATIONS = ("paper_circle", "offsets")
BACKENDS = ("sil", "pil")
POSE_MODES = ("fast", "rendered")
# "toleranced": each simulated robot is drawn as built from its description's tolerances
# (docs/robot.md), as unequal as a lab's home-made robots; "nominal": all built exactly.
FLEETS = ("toleranced", "nominal")
FAULT_KINDS = ("occlude", "link_drop")
DEFAULT_CONVERGE_S = 5.0
# A USB camera at 30 fps: about half the exposure, a frame in the driver's buffer and the
# transfer, 40-70 ms in the field; an assumption, not a measurement (docs/experiments.md).
DEFAULT_CAMERA_LATENCY_S = 0.05
MAX_CAMERA_LATENCY_S = 1.0
# The report reads a run's whole log into memory: 30 fps x 30 columns x 8 B per robot is
# ~26 MB per robot-hour. The checks before a run (the whole path sampled every 50 ms) take
# ~0.2 s per hour since they are vectorised; lab runs last minutes.
MAX_DURATION_S = 3600.0
# Simulated Bluetooth link (mitotiani_sim.link.LinkConfig); the baud comes from the robot.
LINK_KEYS = ("latency_min_s", "latency_max_s", "drop_prob", "corrupt_prob")


class ConfigError(ValueError):
    """A config value that cannot run; `key` is the dotted TOML path of the culprit."""

    def __init__(self, key: str, reason: str, source: str = ""):
        self.key, self.reason, self.source = key, reason, source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {reason}")


@dataclass(frozen=True)
class RobotConfig:
    name: str
    port: str
    marker_id: int
    description: RobotDescription


@dataclass(frozen=True)
class CameraConfig:
    source: str                 # "sim", a device index ("0"), a device path or a video file
    width: int
    height: int
    fps: float
    dictionary: str             # cv2.aruco predefined dictionary name, e.g. DICT_4X4_50
    intrinsics: str | None      # OpenCV FileStorage YAML from `mitotiani calibrate camera`
    floor: str | None           # floor calibration from `mitotiani calibrate floor`
    # Exposure to host delivery (docs/experiments.md): simulated, and stamped on live frames.
    latency_s: float = DEFAULT_CAMERA_LATENCY_S
    predict: bool = True        # predict poses across the latency to the control time


@dataclass(frozen=True)
class ControllerConfig:
    alpha: float
    topology: str | None
    adjacency: tuple[tuple[float, ...], ...] | None
    consensus: bool
    edges: tuple[tuple[float, ...], ...] | None = None   # [i, j] or [i, j, weight], 0-based
    directed: bool = False      # adjacency/edges: row i lists whom agent i listens to


@dataclass(frozen=True)
class FormationConfig:
    kind: str
    center_amplitude_m: float   # x_c = A cos(w t), y_c = A sin(w t)  (eq. 15)
    center_rate_rad_s: float
    radius_m: float             # r; for "offsets" a scale applied to the offsets
    rotation_rate_rad_s: float  # dθ_f/dt
    offsets: tuple[tuple[float, float], ...] | None


@dataclass(frozen=True)
class Perturbation:
    agent: int                  # 0-based robot index
    t0: float
    t1: float
    reference: tuple[float, float]


@dataclass(frozen=True)
class Fault:
    kind: str                   # "occlude" (marker hidden) or "link_drop" (radio silent)
    agent: int
    t0: float
    t1: float


@dataclass(frozen=True)
class SimulationConfig:
    backend: str
    pose_mode: str
    pose_noise_m: float
    link: dict[str, float]
    faults: tuple[Fault, ...]
    fleet: str = FLEETS[0]


@dataclass(frozen=True)
class Variant:
    """One run of an experiment set: overrides of the controller and perturbations."""
    name: str
    topology: str | None
    adjacency: tuple[tuple[float, ...], ...] | None
    consensus: bool
    perturbations: tuple[Perturbation, ...]
    edges: tuple[tuple[float, ...], ...] | None = None
    directed: bool = False


@dataclass(frozen=True)
class ExperimentConfig:
    name: str
    duration_s: float
    seed: int
    converge_s: float           # stage 1: converge from random starts; stage 2: track
    workspace_m: tuple[float, float]
    start_margin_m: float       # random starts keep this far from the workspace edge
    robots: tuple[RobotConfig, ...]
    camera: CameraConfig
    controller: ControllerConfig
    formation: FormationConfig
    perturbations: tuple[Perturbation, ...]
    simulation: SimulationConfig
    variants: tuple[Variant, ...]
    source: str = ""
    raw: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def n(self) -> int:
        return len(self.robots)

    def runs(self) -> list["ExperimentConfig"]:
        """One config per variant (or this config alone), with the overrides applied."""
        if not self.variants:
            return [self]
        return [self.with_variant(v) for v in self.variants]

    def with_variant(self, v: Variant) -> "ExperimentConfig":
        ctrl = dataclasses.replace(self.controller, topology=v.topology,
                                   adjacency=v.adjacency, edges=v.edges, directed=v.directed,
                                   consensus=v.consensus)
        return dataclasses.replace(self, name=v.name, controller=ctrl,
                                   perturbations=v.perturbations, variants=())


# ---------------------------------------------------------------- typed readers
class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, reason: str) -> ConfigError:
        return ConfigError(key, reason, self.source)

    def table(self, data: dict, key: str, required: bool = False) -> dict:
        name = key.rsplit(".", 1)[-1]
        value = data.get(name)
        if value is None:
            if required:
                raise self.fail(key, "missing table")
            return {}
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a table, got {value!r}")
        return value

    def known(self, data: dict, key: str, allowed: set[str]) -> None:
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise self.fail(f"{key}.{unknown[0]}" if key else unknown[0],
                            f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def number(self, data: dict, key: str, default: float | None = None, *,
               positive: bool = False, nonneg: bool = False) -> float:
        name = key.rsplit(".", 1)[-1]
        value = data.get(name, default)
        if value is None:
            raise self.fail(key, "missing")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"expected a number, got {value!r}")
        value = float(value)
        if value != value or value in (float("inf"), float("-inf")):
            raise self.fail(key, f"must be finite, got {value!r}")
        if positive and not value > 0:
            raise self.fail(key, f"must be > 0, got {value:g}")
        if nonneg and value < 0:
            raise self.fail(key, f"must be >= 0, got {value:g}")
        return value

    def integer(self, data: dict, key: str, default: int | None = None, *,
                nonneg: bool = False) -> int:
        name = key.rsplit(".", 1)[-1]
        value = data.get(name, default)
        if value is None:
            raise self.fail(key, "missing")
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"expected an integer, got {value!r}")
        if nonneg and value < 0:
            raise self.fail(key, f"must be >= 0, got {value}")
        return value

    def string(self, data: dict, key: str, default: str | None = None,
               choices: tuple[str, ...] | None = None) -> str:
        name = key.rsplit(".", 1)[-1]
        value = data.get(name, default)
        if value is None:
            raise self.fail(key, "missing")
        if not isinstance(value, str) or not value:
            raise self.fail(key, f"expected a non-empty string, got {value!r}")
        if choices is not None and value not in choices:
            raise self.fail(key, f"unknown value {value!r} (choose one of: {', '.join(choices)})")
        return value

    def boolean(self, data: dict, key: str, default: bool) -> bool:
        value = data.get(key.rsplit(".", 1)[-1], default)
        if not isinstance(value, bool):
            raise self.fail(key, f"expected true or false, got {value!r}")
        return value

    def vector(self, value: Any, key: str, size: int | None = None) -> tuple[float, ...]:
        if not isinstance(value, list) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            raise self.fail(key, f"expected a list of numbers, got {value!r}")
        if size is not None and len(value) != size:
            raise self.fail(key, f"expected {size} numbers, got {len(value)}")
        return tuple(float(v) for v in value)


# ---------------------------------------------------------------- sections
def _robots(r: _Reader, data: dict, base: Path) -> tuple[RobotConfig, ...]:
    items = data.get("robots")
    if not isinstance(items, list) or not items:
        raise r.fail("robots", "at least one [[robots]] entry is required")
    robots, names, markers = [], {}, {}
    for i, item in enumerate(items):
        key = f"robots[{i}]"
        if not isinstance(item, dict):
            raise r.fail(key, "expected a table")
        r.known(item, key, {"name", "port", "marker_id", "description"})
        name = r.string(item, f"{key}.name")
        if name in names:
            raise r.fail(f"{key}.name", f"robot name {name!r} already used by robots[{names[name]}]")
        names[name] = i
        marker = r.integer(item, f"{key}.marker_id", nonneg=True)
        if marker in markers:
            raise r.fail(f"{key}.marker_id",
                         f"marker id {marker} already used by robots[{markers[marker]}]")
        markers[marker] = i
        port = r.string(item, f"{key}.port", f"sim://{name}")
        ref = r.string(item, f"{key}.description", "mitotiani_v1")
        if ref.endswith(".toml") and not Path(ref).is_absolute():
            ref = str(base / ref)
        try:
            desc = load_robot(ref)
        except RobotDescriptionError as exc:
            raise r.fail(f"{key}.description", str(exc)) from exc
        robots.append(RobotConfig(name, port, marker, desc))
    return tuple(robots)


def _camera(r: _Reader, data: dict, base: Path) -> CameraConfig:
    t = r.table(data, "camera")
    r.known(t, "camera", {"source", "width", "height", "fps", "dictionary", "intrinsics", "floor",
                          "latency_s", "predict"})
    latency = r.number(t, "camera.latency_s", DEFAULT_CAMERA_LATENCY_S, nonneg=True)
    if latency > MAX_CAMERA_LATENCY_S:
        raise r.fail("camera.latency_s", f"must be at most {MAX_CAMERA_LATENCY_S:g} s (exposure "
                                         f"to host; tens of ms for a USB camera), got {latency:g} s")
    paths = {}
    for k in ("intrinsics", "floor"):
        v = t.get(k)
        if v is not None:
            v = r.string(t, f"camera.{k}")
            paths[k] = str(base / v) if not Path(v).is_absolute() else v
    return CameraConfig(
        source=str(t.get("source", "sim")) if not isinstance(t.get("source"), bool) else "sim",
        width=r.integer(t, "camera.width", 1280), height=r.integer(t, "camera.height", 720),
        fps=r.number(t, "camera.fps", 30.0, positive=True),
        dictionary=r.string(t, "camera.dictionary", "DICT_4X4_50"),
        intrinsics=paths.get("intrinsics"), floor=paths.get("floor"),
        latency_s=latency, predict=r.boolean(t, "camera.predict", True))


def _adjacency(r: _Reader, value: Any, key: str, n: int) -> tuple[tuple[float, ...], ...]:
    if not isinstance(value, list) or len(value) != n:
        got = len(value) if isinstance(value, list) else type(value).__name__
        raise r.fail(key, f"must be an {n}x{n} matrix (one row per robot), got {got} rows")
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != n:
            got = len(row) if isinstance(row, list) else type(row).__name__
            raise r.fail(f"{key}[{i}]", f"must have {n} entries (one per robot), got {got}")
        vals = r.vector(row, f"{key}[{i}]", n)
        if any(v < 0 for v in vals):
            raise r.fail(f"{key}[{i}]", "weights must be >= 0")
        if vals[i] != 0:
            raise r.fail(f"{key}[{i}][{i}]", "the diagonal must be 0 (no self-loops)")
        rows.append(vals)
    return tuple(rows)


@dataclass(frozen=True)
class _Graph:
    topology: str | None = None
    adjacency: tuple[tuple[float, ...], ...] | None = None
    edges: tuple[tuple[float, ...], ...] | None = None
    directed: bool = False


GRAPH_KEYS = ("topology", "adjacency", "edges", "directed")


def _edges(r: _Reader, value: Any, key: str) -> tuple[tuple[float, ...], ...]:
    # Indices and weights are checked against the robots by control.topology.from_edges.
    if not isinstance(value, list) or not value:
        raise r.fail(key, "expected a list of [i, j] or [i, j, weight] (0-based robot indices)")
    out = []
    for i, edge in enumerate(value):
        if not isinstance(edge, list) or len(edge) not in (2, 3):
            raise r.fail(f"{key}[{i}]", f"must be [i, j] or [i, j, weight], got {edge!r}")
        out.append(tuple(edge))
    return tuple(out)


def _graph(r: _Reader, t: dict, key: str, n: int, default_topology: str | None) -> _Graph:
    """Exactly one of topology, adjacency or edges; directed only with the last two."""
    given = [k for k in ("topology", "adjacency", "edges") if k in t]
    if len(given) > 1:
        raise r.fail(f"{key}.{given[1]}", f"give one of topology, adjacency or edges, "
                                          f"not {' and '.join(given)}")
    directed = r.boolean(t, f"{key}.directed", False)
    if "directed" in t and not {"adjacency", "edges"} & set(given):
        raise r.fail(f"{key}.directed", "only used with adjacency or edges (the named "
                                        "topologies are undirected)")
    if "adjacency" in t:
        return _Graph(adjacency=_adjacency(r, t["adjacency"], f"{key}.adjacency", n),
                      directed=directed)
    if "edges" in t:
        return _Graph(edges=_edges(r, t["edges"], f"{key}.edges"), directed=directed)
    return _Graph(topology=r.string(t, f"{key}.topology", default_topology, TOPOLOGIES))


def _controller(r: _Reader, data: dict, n: int) -> ControllerConfig:
    t = r.table(data, "controller")
    r.known(t, "controller", {"alpha", "consensus", *GRAPH_KEYS})
    alpha = r.number(t, "controller.alpha", 0.25)
    if not alpha > 0:
        raise r.fail("controller.alpha", f"must be > 0 for the error to converge (eq. 9), got {alpha:g}")
    g = _graph(r, t, "controller", n, "full")
    return ControllerConfig(alpha, g.topology, g.adjacency, r.boolean(t, "controller.consensus", True),
                            edges=g.edges, directed=g.directed)


def _formation(r: _Reader, data: dict, n: int) -> FormationConfig:
    t = r.table(data, "formation")
    r.known(t, "formation", {"kind", "center_amplitude_m", "center_rate_rad_s", "radius_m",
                             "rotation_rate_rad_s", "offsets"})
    kind = r.string(t, "formation.kind", "paper_circle", FORMATIONS)
    offsets = None
    if kind == "offsets":
        raw = t.get("offsets")
        if not isinstance(raw, list) or len(raw) != n:
            raise r.fail("formation.offsets", f"must list one [x, y] offset per robot ({n})")
        offsets = tuple(r.vector(o, f"formation.offsets[{i}]", 2) for i, o in enumerate(raw))
    elif "offsets" in t:
        raise r.fail("formation.offsets", "only used with kind = \"offsets\"")
    return FormationConfig(
        kind=kind,
        center_amplitude_m=r.number(t, "formation.center_amplitude_m", 0.7, nonneg=True),
        center_rate_rad_s=r.number(t, "formation.center_rate_rad_s", 0.2),
        radius_m=r.number(t, "formation.radius_m", 0.3, positive=True),
        rotation_rate_rad_s=r.number(t, "formation.rotation_rate_rad_s", 0.6),
        offsets=offsets)


def _agent(r: _Reader, value: Any, key: str, robots: tuple[RobotConfig, ...]) -> int:
    """An agent given by robot name or by its 1-based number (the paper's ξ_3 is agent 3)."""
    if isinstance(value, str):
        for i, rb in enumerate(robots):
            if rb.name == value:
                return i
        raise r.fail(key, f"no robot named {value!r}")
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= len(robots):
        raise r.fail(key, f"must be a robot name or a number 1..{len(robots)}, got {value!r}")
    return value - 1


def _interval(r: _Reader, item: dict, key: str, duration: float) -> tuple[float, float]:
    t0 = r.number(item, f"{key}.t0", nonneg=True)
    t1 = r.number(item, f"{key}.t1")
    if not t1 > t0:
        raise r.fail(f"{key}.t1", f"must be after t0 ({t0:g} s), got {t1:g} s")
    if t0 >= duration:
        raise r.fail(f"{key}.t0", f"starts after the run ends ({duration:g} s)")
    return t0, t1


def _perturbations(r: _Reader, items: Any, key: str, robots, duration) -> tuple[Perturbation, ...]:
    if items is None:
        return ()
    if not isinstance(items, list):
        raise r.fail(key, "expected a list of tables [[perturbations]]")
    out = []
    for i, item in enumerate(items):
        k = f"{key}[{i}]"
        if not isinstance(item, dict):
            raise r.fail(k, "expected a table")
        r.known(item, k, {"agent", "t0", "t1", "reference"})
        agent = _agent(r, item.get("agent"), f"{k}.agent", robots)
        t0, t1 = _interval(r, item, k, duration)
        ref = r.vector(item.get("reference"), f"{k}.reference", 2)
        out.append(Perturbation(agent, t0, t1, ref))  # type: ignore[arg-type]
    return tuple(out)


def _simulation(r: _Reader, data: dict, robots, duration) -> SimulationConfig:
    t = r.table(data, "simulation")
    r.known(t, "simulation", {"backend", "pose_mode", "pose_noise_m", "link", "faults", "fleet"})
    link = r.table(t, "simulation.link")
    r.known(link, "simulation.link", set(LINK_KEYS))
    for k in link:
        r.number(link, f"simulation.link.{k}", nonneg=True)
    if link.get("latency_min_s", 0.025) > link.get("latency_max_s", 0.040):
        raise r.fail("simulation.link.latency_max_s", "must be >= latency_min_s")
    for k in ("drop_prob", "corrupt_prob"):
        if link.get(k, 0.0) > 1:
            raise r.fail(f"simulation.link.{k}", "is a probability per byte, in [0, 1]")
    faults = []
    items = t.get("faults", [])
    if not isinstance(items, list):
        raise r.fail("simulation.faults", "expected a list of tables [[simulation.faults]]")
    for i, item in enumerate(items):
        k = f"simulation.faults[{i}]"
        if not isinstance(item, dict):
            raise r.fail(k, "expected a table")
        r.known(item, k, {"kind", "agent", "t0", "t1"})
        kind = r.string(item, f"{k}.kind", None, FAULT_KINDS)
        agent = _agent(r, item.get("agent"), f"{k}.agent", robots)
        t0, t1 = _interval(r, item, k, duration)
        faults.append(Fault(kind, agent, t0, t1))
    return SimulationConfig(
        backend=r.string(t, "simulation.backend", "sil", BACKENDS),
        pose_mode=r.string(t, "simulation.pose_mode", "fast", POSE_MODES),
        pose_noise_m=r.number(t, "simulation.pose_noise_m", 0.001, nonneg=True),
        link={k: float(v) for k, v in link.items()}, faults=tuple(faults),
        fleet=r.string(t, "simulation.fleet", FLEETS[0], FLEETS))


def _variants(r: _Reader, data: dict, ctrl: ControllerConfig, robots, duration,
              base_perturbations) -> tuple[Variant, ...]:
    items = data.get("variants")
    if items is None:
        return ()
    if not isinstance(items, list):
        raise r.fail("variants", "expected a list of tables [[variants]]")
    out, seen = [], set()
    for i, item in enumerate(items):
        k = f"variants[{i}]"
        if not isinstance(item, dict):
            raise r.fail(k, "expected a table")
        r.known(item, k, {"name", "consensus", "perturbations", *GRAPH_KEYS})
        name = r.string(item, f"{k}.name")
        if name in seen or "/" in name:
            raise r.fail(f"{k}.name", f"{name!r} is used twice or contains '/'")
        seen.add(name)
        if {"topology", "adjacency", "edges", "directed"} & set(item):
            g = _graph(r, item, k, len(robots), None)
        else:
            g = _Graph(ctrl.topology, ctrl.adjacency, ctrl.edges, ctrl.directed)
        perts = (_perturbations(r, item["perturbations"], f"{k}.perturbations", robots, duration)
                 if "perturbations" in item else base_perturbations)
        out.append(Variant(name, g.topology, g.adjacency,
                           r.boolean(item, f"{k}.consensus", ctrl.consensus), perts,
                           edges=g.edges, directed=g.directed))
    return tuple(out)


def parse_config(data: dict, source: str = "<dict>", base: Path | None = None) -> ExperimentConfig:
    """Parse and statically check a config dict (the content of a TOML file)."""
    r = _Reader(source)
    base = base or Path.cwd()
    r.known(data, "", {"experiment", "workspace", "robots", "camera", "controller", "formation",
                       "stages", "perturbations", "simulation", "variants"})
    exp = r.table(data, "experiment")
    r.known(exp, "experiment", {"name", "duration_s", "seed"})
    duration = r.number(exp, "experiment.duration_s", 60.0, positive=True)
    if duration > MAX_DURATION_S:
        raise r.fail("experiment.duration_s", f"must be at most {MAX_DURATION_S:g} s, got "
                                              f"{duration:g} s: split a longer experiment into runs")
    ws = r.table(data, "workspace")
    r.known(ws, "workspace", {"width_m", "height_m", "start_margin_m"})
    stages = r.table(data, "stages")
    r.known(stages, "stages", {"converge_s"})
    robots = _robots(r, data, base)
    controller = _controller(r, data, len(robots))
    perturbations = _perturbations(r, data.get("perturbations"), "perturbations", robots, duration)
    converge = r.number(stages, "stages.converge_s", DEFAULT_CONVERGE_S, nonneg=True)
    if converge >= duration:
        # Name the value that was changed: a run cut short, or a longer convergence stage.
        if converge == DEFAULT_CONVERGE_S:
            raise r.fail("experiment.duration_s", f"must be longer than the convergence stage "
                                                  f"(stages.converge_s = {converge:g} s), got {duration:g} s")
        raise r.fail("stages.converge_s", f"must be shorter than the run ({duration:g} s)")
    return ExperimentConfig(
        name=r.string(exp, "experiment.name", "experiment"),
        duration_s=duration,
        seed=r.integer(exp, "experiment.seed", 1, nonneg=True),
        converge_s=converge,
        workspace_m=(r.number(ws, "workspace.width_m", 4.13, positive=True),
                     r.number(ws, "workspace.height_m", 2.32, positive=True)),
        start_margin_m=r.number(ws, "workspace.start_margin_m", 0.15, nonneg=True),
        robots=robots, camera=_camera(r, data, base), controller=controller,
        formation=_formation(r, data, len(robots)), perturbations=perturbations,
        simulation=_simulation(r, data, robots, duration),
        variants=_variants(r, data, controller, robots, duration, perturbations),
        source=source, raw=data)


def read_toml(path: str | Path | None) -> tuple[dict, str, Path]:
    """The TOML dict of a config file, or of the bundled paper config when path is None."""
    if path is None:
        res = resources.files("mitotiani.data") / f"{DEFAULT_CONFIG}.toml"
        text, source, base = res.read_text(), f"{DEFAULT_CONFIG}.toml (bundled)", Path.cwd()
    else:
        p = Path(path)
        if not p.is_file():
            raise ConfigError("--config", f"file {p} does not exist")
        text, source, base = p.read_text(), str(p), p.parent
    try:
        return tomllib.loads(text), source, base
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("<file>", f"not valid TOML: {exc}", source) from exc


def load_config(path: str | Path | None = None, *, simulated: bool = True) -> ExperimentConfig:
    """Read, parse and fully check a config (the paper's when path is None)."""
    from mitotiani.runner.checks import check_config
    data, source, base = read_toml(path)
    cfg = parse_config(data, source, base)
    check_config(cfg, simulated=simulated)
    return cfg


def config_to_dict(cfg: ExperimentConfig) -> dict[str, Any]:
    """A JSON-able record of a resolved config (written beside every run's log)."""
    out = dataclasses.asdict(cfg)
    out.pop("raw", None)
    out["robots"] = [{"name": r.name, "port": r.port, "marker_id": r.marker_id,
                      "description": r.description.name,
                      "description_source": r.description.source} for r in cfg.robots]
    return out
