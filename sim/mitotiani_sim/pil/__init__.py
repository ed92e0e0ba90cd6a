"""Processor in the loop: the real AVR image on simavr, registered as firmware backend
"pil" (`mitotiani_sim.backends.create("pil", robot_id=0)`). See docs/pil.md."""
from mitotiani_sim.backends import register

from .backend import PilBackend, TickCycles

register("pil", PilBackend)

__all__ = ["PilBackend", "TickCycles"]
