"""Mitotiani host: formation control, localization, robot links, experiments."""

__version__ = "0.1.0"
