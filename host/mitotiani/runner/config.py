"""An experiment config for a run: the file's model (mitotiani.config) and then the checks
against the rest of the system (mitotiani.runner.checks), so that nothing moves on a bad
config. Every refusal is a ConfigError naming the dotted key and the reason."""
from __future__ import annotations

from pathlib import Path

from mitotiani.config import (MAX_DURATION_S, ConfigError, ExperimentConfig, config_to_dict,
                              parse_config, read_toml)
from mitotiani.runner.checks import check_config

__all__ = ["MAX_DURATION_S", "ConfigError", "ExperimentConfig", "config_to_dict", "load_config",
           "parse_config", "read_toml"]


def load_config(path: str | Path | None = None, *, simulated: bool = True) -> ExperimentConfig:
    """Read, parse and fully check a config (the paper's when path is None)."""
    data, source, base = read_toml(path)
    cfg = parse_config(data, source, base)
    check_config(cfg, simulated=simulated)
    return cfg
