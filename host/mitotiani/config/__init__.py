"""The typed model of a config file (pydantic dataclasses) and its one error, ConfigError.

mitotiani.runner.config loads an experiment config for a run (this model, then the checks
against the rest of the system); mitotiani.links.fleet_config reads only its [[robots]].
"""
from mitotiani.config.camera import DEFAULT_CAMERA_LATENCY_S, MAX_CAMERA_LATENCY_S, CameraConfig
from mitotiani.config.controller import ControllerConfig, Variant
from mitotiani.config.errors import ConfigError
from mitotiani.config.experiment import (DEFAULT_CONVERGE_S, MAX_DURATION_S, ExperimentConfig,
                                         ExperimentSection, Stages, Workspace)
from mitotiani.config.files import DEFAULT_CONFIG, parse_config, read_toml, validate
from mitotiani.config.formation import FORMATIONS, FormationConfig
from mitotiani.config.graph import TOPOLOGIES
from mitotiani.config.record import config_to_dict
from mitotiani.config.robots import RobotConfig, Robots
from mitotiani.config.simulation import BACKENDS, LINK_KEYS, POSE_MODES, SimulationConfig
from mitotiani.config.timed import FAULT_KINDS, Fault, Perturbation

__all__ = [
    "BACKENDS", "DEFAULT_CAMERA_LATENCY_S", "DEFAULT_CONFIG", "DEFAULT_CONVERGE_S", "FAULT_KINDS",
    "FORMATIONS", "LINK_KEYS", "MAX_CAMERA_LATENCY_S", "MAX_DURATION_S", "POSE_MODES",
    "TOPOLOGIES", "CameraConfig", "ConfigError", "ControllerConfig", "ExperimentConfig",
    "ExperimentSection", "Fault", "FormationConfig", "Perturbation", "RobotConfig", "Robots",
    "SimulationConfig", "Stages", "Variant", "Workspace", "config_to_dict", "parse_config", "read_toml",
    "validate",
]
