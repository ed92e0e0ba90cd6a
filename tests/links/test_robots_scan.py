"""`mitotiani robots --scan`: every listed serial port, and which robot answers on it."""
from __future__ import annotations

import pytest
from serial.tools.list_ports_common import ListPortInfo

from mitotiani.cli.main import main
from mitotiani.links import port_scan


def _listed(device: str, description: str, hwid: str) -> ListPortInfo:
    info = ListPortInfo(device, skip_link_detection=True)
    info.description, info.hwid = description, hwid
    return info


@pytest.fixture
def listed_ports(monkeypatch):
    """Make pyserial's list_ports return the given ports."""
    def use(*infos: ListPortInfo) -> None:
        monkeypatch.setattr(port_scan.list_ports, "comports", lambda: list(infos))
    return use


def _row(out: str, device: str) -> str:
    return next(line for line in out.splitlines() if line.startswith(device + " "))


def test_scan_names_the_robot_on_each_port_and_the_silent_ones(peers, listed_ports, capsys):
    robot, silent = peers(robot_id=21), peers(answer_hello=False)
    listed_ports(_listed(robot.url, "Bluetooth SPP r1", "BTH\\98:D3:31:00:00:15"),
                 _listed(silent.url, "USB-Serial CH340", "USB VID:PID=1A86:7523"))
    code = main(["robots", "--scan", "--scan-timeout", "1.0"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "robot id 21 (firmware 1.2.3)" in _row(out, robot.url)
    assert "Bluetooth SPP r1" in _row(out, robot.url) and "98:D3:31:00:00:15" in _row(out, robot.url)
    quiet = _row(out, silent.url)
    assert "no answer to hello within 1 s" in quiet and "CH340" in quiet and "1A86:7523" in quiet
    assert silent.hellos >= 1 and robot.hellos >= 1     # the links' own handshake was sent


def test_scan_adds_port_urls_and_reports_a_port_that_cannot_open(peers, listed_ports, capsys):
    robot = peers(robot_id=7)
    listed_ports(_listed("/dev/rfcomm-gone", "n/a", "n/a"))
    code = main(["robots", "--scan", "--port", robot.url, "--scan-timeout", "1.0"])
    out = capsys.readouterr().out
    assert code == 0
    assert "no such port /dev/rfcomm-gone" in _row(out, "/dev/rfcomm-gone")
    assert "robot id 7" in _row(out, robot.url)


def test_scan_without_any_robot_answering_exits_1(peers, listed_ports, capsys):
    listed_ports(_listed(peers(mute=True).url, "n/a", "n/a"))
    assert main(["robots", "--scan", "--scan-timeout", "0.3"]) == 1
    assert "no answer" in capsys.readouterr().out


def test_scan_with_no_ports_says_so(listed_ports, capsys):
    listed_ports()
    assert main(["robots", "--scan", "--scan-timeout", "0.3"]) == 1
    assert "no serial ports found" in capsys.readouterr().out


@pytest.mark.parametrize("extra", [["--config", "lab.toml"], ["--simulate"], ["--scan-timeout", "0"],
                                   ["--scan-timeout", "inf"], ["--scan-timeout", "nan"],
                                   ["--scan-timeout", "61"]])
def test_scan_refuses_fleet_options_and_a_timeout_out_of_range(extra, capsys):
    assert main(["robots", "--scan", *extra]) == 2
    assert "--scan" in capsys.readouterr().err


def test_scan_finds_a_simulated_robot_behind_the_socket_bridge(listed_ports, capsys):
    """The SIL firmware in a real-time world answers the scan's hello with its own id."""
    bridge_mod = pytest.importorskip("mitotiani_sim.bridge")
    from mitotiani_sim.world import World
    with World([[0.0, 0.0, 0.0]], names=["scan0"], robot_ids=[42], realtime=True) as world:
        bridge = bridge_mod.SocketBridge(world, base_port=0).start()
        try:
            url = bridge.urls()[0]
            listed_ports(_listed(url, "simulated robot scan0", "n/a"))
            # a generous limit: a loaded machine slows the real-time world, not the result
            code = main(["robots", "--scan", "--scan-timeout", "10"])
        finally:
            bridge.stop()
    out = capsys.readouterr().out
    assert code == 0, out
    assert "robot id 42" in _row(out, url)
