"""Formation control: topologies, time-varying formations, the consensus controller and the
mapping from control-point velocities to differential-drive wheel speeds (docs/control.md)."""
from mitotiani.control.consensus import (ConsensusController, Perturbation,
                                         apply_perturbations, consensus_control)
from mitotiani.control.ddr import DdrGeometry, DdrMapper, WheelCommand
from mitotiani.control.errors import ConfigError
from mitotiani.control.formation import (Formation, check_spacing, circle_formation,
                                         paper_circle)
from mitotiani.control.signals import Signal
from mitotiani.control.stability import Stability, check_stability
from mitotiani.control.step import ControlStep
from mitotiani.control.topology import Topology

__all__ = ["ConfigError", "ConsensusController", "ControlStep", "DdrGeometry", "DdrMapper", "Formation",
           "Perturbation", "Signal", "Stability", "Topology", "WheelCommand",
           "apply_perturbations", "check_spacing", "check_stability", "circle_formation",
           "consensus_control", "paper_circle"]
