"""pyserial URL handlers of the simulator: `sim://<robot-name>` (module protocol_sim) and
`hc05://<module-name>` (protocol_hc05).

pyserial finds them through `serial.protocol_handler_packages`; importing
`mitotiani_sim` appends this package there."""
