"""Mitotiani simulator: plant models, rendered camera, firmware in the loop."""
import serial as _serial

# Let serial.serial_for_url("sim://<robot-name>") find urlhandler/protocol_sim.py.
if "mitotiani_sim.urlhandler" not in _serial.protocol_handler_packages:
    _serial.protocol_handler_packages.append("mitotiani_sim.urlhandler")
