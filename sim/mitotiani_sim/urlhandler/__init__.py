"""pyserial URL handlers of the simulator: `sim://<robot-name>` (module protocol_sim).

pyserial finds them through `serial.protocol_handler_packages`; importing
`mitotiani_sim` appends this package there."""
