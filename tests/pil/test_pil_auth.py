"""Authenticated frames on the real AVR image in simavr: its key comes from the EEPROM
(the image's .eeprom section holds the test key), the host's signer moves the robot, and a
client that knows the public fingerprint but not the key cannot."""
import numpy as np

from mitotiani import protocol as P
from mitotiani_sim.world import World

from .host import Host


def test_a_client_without_the_key_cannot_move_the_robot_and_one_with_it_can():
    with World([[0, 0, 0]], names=["auth"], backend="pil") as world:
        host = Host(world)
        host.hello()
        host.run(0.2)
        assert host.signer is not None                  # identity carried the session nonce
        key_holder, host.signer = host.signer, None     # the hijacker: same hello, no key
        host.run(0.5, setpoint=(10.0, 10.0))
        assert np.all(np.array(host.duty) == 0.0)
        tel = host.messages(P.Telemetry)[-1]
        assert tel.rx_bad_mac >= 4                      # refused, counted, then backed off
        assert tel.status & P.Status.AUTH_BACKOFF
        host.signer = key_holder
        host.run(8.5)                                   # the longest pause, without tries
        host.run(0.5, setpoint=(10.0, 10.0))
        assert np.array(host.duty)[-1, 0] > 0
