"""`mitotiani robots` against scripted robots."""
from __future__ import annotations

import pytest

from mitotiani import protocol
from mitotiani.cli.main import main


def test_lists_each_robot_with_identity_rtt_and_status(peers, capsys, tmp_path):
    a, b = peers(robot_id=21, telemetry_hz=40), peers(robot_id=22)
    lab = tmp_path / "lab.toml"
    lab.write_text(f'[[robots]]\nname = "alpha"\nport = "{a.url}"\nmarker_id = 21\n')
    code = main(["robots", "--config", str(lab), "--port", b.url, "--listen", "0.5"])
    out = capsys.readouterr().out
    assert code == 0, out
    alpha, beta = [line for line in out.splitlines() if line.startswith(("alpha", "robot1"))]
    assert " 21 " in alpha and "1.2.3" in alpha and "ok" in alpha and "handshake_done" in alpha
    assert " 22 " in beta and "ready" in beta
    assert "/" in alpha.split("ok", 1)[1]  # an RTT median/p95 pair was measured


def test_wrong_firmware_is_shown_and_the_exit_code_says_so(peers, capsys):
    bad = peers(fingerprint=protocol.FINGERPRINT ^ 0xFF)
    code = main(["robots", "--port", bad.url, "--listen", "0"])
    out = capsys.readouterr().out
    assert code == 1
    assert "MISMATCH" in out and "mitotiani flash" in out


def test_missing_port_is_reported_in_its_row(capsys):
    code = main(["robots", "--port", "/dev/rfcomm-nope", "--listen", "0"])
    out = capsys.readouterr().out
    assert code == 1 and "no such port /dev/rfcomm-nope" in out and "failed" in out


def test_nothing_to_list_is_a_usage_error(capsys):
    assert main(["robots"]) == 2
    assert "--port" in capsys.readouterr().err


def test_simulate_serves_sim_ports_from_the_sil_firmware(capsys):
    pytest.importorskip("mitotiani_sim.world")
    code = main(["robots", "--port", "sim://alpha", "--port", "sim://beta", "--simulate",
                 "--configure", "--listen", "1.0"])
    captured = capsys.readouterr()
    if code == 2 and "cannot start the simulated world" in captured.err:
        pytest.skip(captured.err.strip().splitlines()[0])
    assert code == 0, captured.out + captured.err
    rows = [line for line in captured.out.splitlines() if line.startswith("robot")][1:]
    assert len(rows) == 2
    for row in rows:
        assert "ready" in row and f"0x{protocol.FINGERPRINT:08X} ok" in row and "handshake_done" in row


def test_simulate_refuses_real_ports(capsys):
    assert main(["robots", "--port", "/dev/rfcomm0", "--simulate"]) == 2
    assert "sim://" in capsys.readouterr().err
