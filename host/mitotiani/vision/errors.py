"""Errors of the vision package: each names what is wrong and what to do about it."""


class VisionError(ValueError):
    """Bad vision input: a missing camera or file, an unreadable calibration, a bad config."""
