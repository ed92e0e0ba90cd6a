"""A sweep file: a base config, fixed overrides and axes over dotted config keys.

    base = "paper"                    # the bundled paper config, or a path relative to this file
    mode = "cross"                    # every combination; "zip": the i-th values together
    [set]                             # the same for every run
    simulation.pose_mode = "fast"
    [axes]
    controller.alpha = [0.1, 0.25, 0.5, 1.0]
    controller.topology = ["full", "ring"]
    seeds = 16                        # or a list; always crossed with the other axes
    [executor]                        # optional; --jobs / --cluster override it
    address = "tcp://scheduler:8786"

Each cell (a combination of axis values and a seed) is one run: its overrides are applied
to the base's TOML dict, which is then parsed and checked as `mitotiani sim` does. The
whole sweep is resolved and checked before anything runs; a bad file is refused with a
ConfigError naming the key (`axes.controller.alpah: ...`).
"""
from __future__ import annotations

import copy
import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mitotiani.runner.checks import check_config
from mitotiani.runner.config import ConfigError, ExperimentConfig, parse_config, read_toml

BUNDLED_BASE = "paper"
MODES = ("cross", "zip")
SWEEP_KEYS = {"base", "mode", "set", "axes", "executor"}
EXECUTOR_KEYS = {"address", "jobs"}
SEEDS_AXIS = "seeds"
VARIANT_AXIS = "variant"      # picks one of the base's [[variants]] by name
FLEET_AXIS = "fleet_size"     # robots r1..rN like the base's first, the circle made to fit
# Neighbours on the scaled circle at least this many footprints (2 body radii) apart.
FLEET_SPACING = 1.5


@dataclass(frozen=True)
class Cell:
    """One run of a sweep: a value of every axis, and a seed."""
    index: int
    values: dict[str, Any]
    seed: int


@dataclass(frozen=True)
class SweepSpec:
    source: str                       # the sweep file, for messages
    text: str                         # its content, copied beside the results
    base: dict                        # the base config's TOML dict
    base_source: str
    base_dir: Path
    fixed: dict[str, Any]             # [set]: dotted key -> value
    axes: dict[str, tuple]            # dotted key -> values, in file order
    seeds: tuple[int, ...]
    mode: str
    executor: dict[str, Any]

    def cells(self) -> list[Cell]:
        keys = list(self.axes)
        columns = [self.axes[k] for k in keys]
        combos = zip(*columns) if self.mode == "zip" else itertools.product(*columns)
        return [Cell(k, dict(zip(keys, combo)), seed)
                for k, (combo, seed) in enumerate(itertools.product(list(combos), self.seeds))]

    def resolve(self, cell: Cell) -> ExperimentConfig:
        """The checked config of one cell; a ConfigError names the sweep key to blame."""
        data = copy.deepcopy(self.base)
        variants = data.pop("variants", None) or []
        for key, value in self.fixed.items():
            _set(data, key, value, f"set.{key}", self.source)
        for key, value in cell.values.items():
            if key == VARIANT_AXIS:
                data["variants"] = [_variant(variants, value, self.source)]
            elif key != FLEET_AXIS:
                _set(data, key, value, f"axes.{key}", self.source)
        data.setdefault("experiment", {})["seed"] = cell.seed
        try:
            if FLEET_AXIS in cell.values:      # last: it grows the circle the others set
                _fleet(data, cell.values[FLEET_AXIS], self.base_source, self.base_dir,
                       self.source)
            cfg = parse_config(data, self.base_source, self.base_dir)
            check_config(cfg, simulated=True)
        except ConfigError as exc:
            if exc.source == self.source:      # already names its key of the sweep file
                raise
            raise ConfigError(_culprit(exc.key, self.fixed, cell.values),
                              f"{_describe(cell)} gives {exc.key}: {exc.reason}",
                              self.source) from exc
        return cfg.runs()[0]


def read_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file (not yet its cells: `resolve` checks those)."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise ConfigError("--config", f"file {path} does not exist")
    text = path.read_text()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("<file>", f"not valid TOML: {exc}", source) from exc
    _known(data, "", SWEEP_KEYS, source)
    mode = data.get("mode", "cross")
    if mode not in MODES:
        raise ConfigError("mode", f"must be one of {', '.join(MODES)}, got {mode!r}", source)
    base_name = data.get("base", BUNDLED_BASE)
    if not isinstance(base_name, str):
        raise ConfigError("base", f"expected a config path or {BUNDLED_BASE!r}", source)
    base_path = None if base_name == BUNDLED_BASE else path.parent / base_name
    if base_path is not None and not base_path.is_file():
        raise ConfigError("base", f"config {base_path} does not exist", source)
    base, base_source, base_dir = read_toml(base_path)
    fixed = _flatten(_table(data, "set", source), "set", source, leaf_lists=False)
    axes = _flatten(_table(data, "axes", source), "axes", source, leaf_lists=True)
    seeds = _seeds(axes.pop(SEEDS_AXIS, None), base, source)
    _check_axes(axes, mode, source)
    executor = _table(data, "executor", source)
    _known(executor, "executor", EXECUTOR_KEYS, source)
    jobs = executor.get("jobs", 1)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ConfigError("executor.jobs", f"expected a number of processes >= 1, got "
                                           f"{jobs!r}", source)
    if not isinstance(executor.get("address", ""), str):
        raise ConfigError("executor.address", f"expected a scheduler address such as "
                                              f"tcp://host:8786, got "
                                              f"{executor['address']!r}", source)
    return SweepSpec(source, text, base, base_source, base_dir, fixed,
                     {k: tuple(v) for k, v in axes.items()}, seeds, mode, executor)


# ---------------------------------------------------------------- helpers
def _known(data: dict, key: str, allowed: set[str], source: str) -> None:
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(f"{key}.{unknown[0]}" if key else unknown[0],
                          f"unknown key (allowed: {', '.join(sorted(allowed))})", source)


def _table(data: dict, key: str, source: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(key, f"expected a table, got {value!r}", source)
    return value


def _flatten(table: dict, prefix: str, source: str, *, leaf_lists: bool) -> dict[str, Any]:
    """{"controller": {"alpha": x}} -> {"controller.alpha": x}: TOML spells a dotted key as
    nested tables; a quoted key with dots ("controller.alpha") means the same."""
    out: dict[str, Any] = {}

    def walk(node: dict, path: str) -> None:
        for name, value in node.items():
            key = f"{path}.{name}" if path else name
            if isinstance(value, dict):
                walk(value, key)
            elif key in out:
                raise ConfigError(f"{prefix}.{key}", "given twice", source)
            else:
                out[key] = value
    walk(table, "")
    if leaf_lists:
        for key, value in out.items():
            if key == SEEDS_AXIS:
                continue
            if not isinstance(value, list):
                raise ConfigError(f"{prefix}.{key}", f"an axis is a list of values, got "
                                                     f"{value!r}", source)
    return out


def _seeds(value: Any, base: dict, source: str) -> tuple[int, ...]:
    """`seeds = N`: N seeds from the base's experiment.seed on; a list: those seeds."""
    first = base.get("experiment", {}).get("seed", 1)
    if value is None:
        return (first,)
    if isinstance(value, bool) or not isinstance(value, (int, list)):
        raise ConfigError("axes.seeds", f"expected a count or a list of seeds, got {value!r}",
                          source)
    if isinstance(value, int):
        if value < 1:
            raise ConfigError("axes.seeds", f"must be at least 1, got {value}", source)
        return tuple(range(first, first + value))
    if not value:
        raise ConfigError("axes.seeds", "empty list of seeds", source)
    if any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in value):
        raise ConfigError("axes.seeds", f"seeds are integers >= 0, got {value!r}", source)
    if len(set(value)) != len(value):
        raise ConfigError("axes.seeds", f"a seed is repeated in {value!r}", source)
    return tuple(value)


def _check_axes(axes: dict[str, list], mode: str, source: str) -> None:
    for key, values in axes.items():
        if key in ("experiment.seed", "experiment.name"):
            raise ConfigError(f"axes.{key}", "seeds go in axes.seeds; the run name is the "
                                             "base's", source)
        if not values:
            raise ConfigError(f"axes.{key}", "empty axis: give at least one value", source)
        if any(values.count(v) > 1 for v in values):
            raise ConfigError(f"axes.{key}", f"a value is repeated in {values!r}", source)
    if mode == "zip" and len({len(v) for v in axes.values()}) > 1:
        lengths = ", ".join(f"axes.{k} has {len(v)}" for k, v in axes.items())
        longest = max(axes, key=lambda k: len(axes[k]))
        raise ConfigError(f"axes.{longest}", f"mode = \"zip\" needs axes of equal length "
                                             f"({lengths})", source)


def _set(data: dict, dotted: str, value: Any, key: str, source: str) -> None:
    *tables, leaf = dotted.split(".")
    node = data
    for name in tables:
        node = node.setdefault(name, {})
        if not isinstance(node, dict):
            raise ConfigError(key, f"{name} is not a table of the config", source)
    node[leaf] = copy.deepcopy(value)


def _variant(variants: list, name: Any, source: str) -> dict:
    for v in variants:
        if isinstance(v, dict) and v.get("name") == name:
            return v
    names = ", ".join(str(v.get("name")) for v in variants if isinstance(v, dict))
    raise ConfigError(f"axes.{VARIANT_AXIS}", f"no [[variants]] named {name!r} in the base "
                                              f"config (it has: {names or 'none'})", source)


def _fleet(data: dict, n: Any, source: str, base_dir: Path, sweep_source: str) -> None:
    """n robots like the base's first (names r1..rN, markers 1..N), on a paper circle
    grown, if need be, so that neighbours stay FLEET_SPACING footprints apart."""
    key = f"axes.{FLEET_AXIS}"
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ConfigError(key, f"a fleet size is a number of robots >= 1, got {n!r}",
                          sweep_source)
    formation = data.setdefault("formation", {})
    if formation.get("kind", "paper_circle") != "paper_circle":
        raise ConfigError(key, "needs formation.kind = \"paper_circle\" (offsets are "
                               "given per robot)", sweep_source)
    first = dict((data.get("robots") or [{}])[0])
    template = {k: v for k, v in first.items() if k == "description"}
    data["robots"] = [{**template, "name": f"r{i}", "marker_id": i, "port": f"sim://r{i}"}
                      for i in range(1, n + 1)]
    if n > 1:
        probe = parse_config({**data, "variants": []}, source, base_dir)
        footprint = 2 * probe.robots[0].description.geometry.body_radius_m
        fit = FLEET_SPACING * footprint / (2 * math.sin(math.pi / n))
        formation["radius_m"] = max(probe.formation.radius_m, fit)


def _culprit(config_key: str, fixed: dict, values: dict) -> str:
    """The sweep key behind a config error: the axis or fixed key that set it, if any."""
    if FLEET_AXIS in values and config_key.split("[")[0].split(".")[0] in ("robots",
                                                                           "formation"):
        return f"axes.{FLEET_AXIS}"
    for prefix, keys in (("axes", values), ("set", fixed)):
        for key in keys:
            if config_key == key or config_key.startswith(key + ".") or \
                    key.startswith(config_key + "."):
                return f"{prefix}.{key}"
    return "base"


def _describe(cell: Cell) -> str:
    values = ", ".join(f"{k} = {v!r}" for k, v in cell.values.items())
    return f"the cell ({values}{', ' if values else ''}seed {cell.seed})"
