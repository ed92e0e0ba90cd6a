"""Turn a parsed config into the control package's objects. The control package names
keys of its own arguments ("offsets", "topology"); its errors are re-raised naming the
config key at fault and the file."""
from __future__ import annotations

from mitotiani.config import ConfigError, ExperimentConfig
from mitotiani.control import signals
from mitotiani.control.consensus import ConsensusController, Perturbation
from mitotiani.control.formation import Formation, paper_circle
from mitotiani.control.stages import StagedReference
from mitotiani.control.topology import Topology, from_config

# The paper's "spanning tree" is not drawn; a path 1-2-3-4 is assumed (docs/experiments.md).
_TOPOLOGY_NAMES = {"full": "complete", "tree": "path", "ring": "ring", "path": "path",
                   "star": "star"}


def _rekey(exc: ConfigError, prefix: str, source: str) -> ConfigError:
    key = exc.key if exc.key.startswith(prefix) else f"{prefix}.{exc.key.split('.', 1)[-1]}"
    return ConfigError(key, exc.reason, source)


def build_topology(cfg: ExperimentConfig) -> Topology:
    return controller_topology(cfg.controller, cfg.n, cfg.source)


def controller_topology(ctrl, n: int, source: str = "") -> Topology:
    """The graph of a [controller] table: the parsed one, or a run meta's record of it
    (anything with topology, adjacency, edges and directed attributes)."""
    if ctrl.adjacency is not None:
        key, value = "adjacency", {"adjacency": [list(r) for r in ctrl.adjacency],
                                   "directed": ctrl.directed}
    elif ctrl.edges is not None:
        key, value = "edges", {"edges": [list(e) for e in ctrl.edges], "directed": ctrl.directed}
    else:
        key, value = "topology", _TOPOLOGY_NAMES[ctrl.topology]
    try:
        return from_config(value, n, key="controller")
    except ConfigError as exc:
        # from_edges names the edge ("controller.edges[2]"); keep that, else the section key.
        where = exc.key if exc.key.startswith(f"controller.{key}") else f"controller.{key}"
        raise ConfigError(where, exc.reason, source) from exc


def build_formation(cfg: ExperimentConfig) -> Formation:
    f = cfg.formation
    try:
        if f.kind == "paper_circle":
            return paper_circle(cfg.n, radius=f.radius_m, centre_radius=f.center_amplitude_m,
                                centre_rate=f.center_rate_rad_s,
                                rotation_rate=f.rotation_rate_rad_s)
        return Formation([list(o) for o in f.offsets],
                         centre=signals.circle(f.center_amplitude_m, f.center_rate_rad_s),
                         orientation=signals.linear(0.0, f.rotation_rate_rad_s),
                         scale=f.radius_m)
    except ConfigError as exc:
        raise _rekey(exc, "formation", cfg.source) from exc


def build_controller(cfg: ExperimentConfig) -> ConsensusController:
    # Built first: their errors already name the formation's or the graph's key.
    formation, topology = build_formation(cfg), build_topology(cfg)
    perts = [Perturbation(p.agent, p.t0, p.t1, p.reference) for p in cfg.perturbations]
    try:
        return ConsensusController(formation, topology, cfg.controller.alpha,
                                   consensus=cfg.controller.consensus, perturbations=perts)
    except ConfigError as exc:
        raise _rekey(exc, "controller", cfg.source) from exc


def build_stages(cfg: ExperimentConfig, controller: ConsensusController) -> StagedReference:
    s = cfg.stages
    try:
        return StagedReference(controller, s.converge_s, s.converge_mode, s.converge_alpha)
    except ConfigError as exc:
        raise _rekey(exc, "stages", cfg.source) from exc
