"""The typed model of a config file (pydantic dataclasses) and its one error, ConfigError.

mitotiani.runner.config loads an experiment config for a run (this model, then the checks
against the rest of the system); mitotiani.links.fleet_config reads only its [[robots]].
The tables' models and their constants are in the submodules, one table each.
"""
from mitotiani.config.errors import ConfigError
from mitotiani.config.experiment import MAX_DURATION_S, ExperimentConfig
from mitotiani.config.files import parse_config, read_toml, validate
from mitotiani.config.record import config_to_dict
from mitotiani.config.robots import RobotConfig, Robots

__all__ = ["MAX_DURATION_S", "ConfigError", "ExperimentConfig", "RobotConfig", "Robots",
           "config_to_dict", "parse_config", "read_toml", "validate"]
