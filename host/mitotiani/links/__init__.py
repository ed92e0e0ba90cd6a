"""Robot links over pyserial URLs: handshake, config, setpoint stream, telemetry, RTT, reconnection.

See docs/links.md for URLs, pairing an HC-05 and what every counter means.
"""
from mitotiani.links.errors import (ConfigRejected, ConfigTimeout, FingerprintMismatch,
                                    HandshakeRefused, HandshakeTimeout, LinkError, LinkNotReady,
                                    PortOpenError, PortShared, RobotIdMismatch)
from mitotiani.links.fleet import FleetError, LinkManager
from mitotiani.links.fleet_config import FleetConfigError, RobotEntry, load_robots, robots_from_urls
from mitotiani.links.robot_link import RobotLink
from mitotiani.links.settings import LinkSettings
from mitotiani.links.state import LinkState, StateChange

__all__ = [
    "ConfigRejected", "ConfigTimeout", "FingerprintMismatch", "FleetConfigError", "FleetError",
    "HandshakeRefused", "HandshakeTimeout", "LinkError", "LinkManager", "LinkNotReady",
    "LinkSettings", "LinkState", "PortOpenError", "PortShared", "RobotEntry", "RobotIdMismatch", "RobotLink", "StateChange",
    "load_robots", "robots_from_urls",
]
