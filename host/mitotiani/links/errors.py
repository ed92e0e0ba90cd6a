"""Errors a robot link reports. Each message names the robot, the URL and what to do."""
from __future__ import annotations


class LinkError(Exception):
    """Base class of every robot-link error."""


class PortOpenError(LinkError):
    """The byte stream behind a URL does not exist or cannot be opened."""


class HandshakeTimeout(LinkError):
    """The robot did not answer hello with identity."""


class FingerprintMismatch(LinkError):
    """The robot's firmware was built from another protocol schema than this host."""

    def __init__(self, message: str, host_fingerprint: int, robot_fingerprint: int):
        super().__init__(message)
        self.host_fingerprint = host_fingerprint
        self.robot_fingerprint = robot_fingerprint


class HandshakeRefused(LinkError):
    """The robot answered hello but refused the session (identity.accepted = 0)."""


class RobotIdMismatch(LinkError):
    """The robot on a port is not the one the config binds to it (its id differs)."""

    def __init__(self, message: str, expected_id: int, robot_id: int):
        super().__init__(message)
        self.expected_id = expected_id
        self.robot_id = robot_id


class PortShared(LinkError):
    """Two robots of one fleet were given the same port."""


class ConfigRejected(LinkError):
    """The robot refused a config message; ``field`` is the schema name of the culprit."""

    def __init__(self, message: str, field: str, result: str):
        super().__init__(message)
        self.field = field
        self.result = result


class ConfigTimeout(LinkError):
    """No config_reply arrived in time."""


class LinkNotReady(LinkError):
    """An operation needs a link in the ready state."""


class WrongKey(LinkError):
    """The robot refuses our MACs: the key the host has is not the robot's."""

    def __init__(self, message: str, robot: str, key_source: str):
        super().__init__(message)
        self.robot = robot
        self.key_source = key_source
