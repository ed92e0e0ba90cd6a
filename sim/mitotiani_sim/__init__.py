"""Mitotiani simulator: plant models, rendered camera, firmware in the loop."""
