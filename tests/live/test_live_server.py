"""The live page's server without a browser: the token and Origin guards, the snapshot JSON
and the stop/resume requests, through starlette's TestClient."""
from __future__ import annotations

import json

import numpy as np
import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from mitotiani.live.app import live_app
from mitotiani.live.hold import OperatorHold
from mitotiani.live.snapshot import formation_error, frame_message
from mitotiani.live.state import LiveState
from mitotiani.runner.log import COLUMNS

TOKEN = "t0ken-for-tests"
ORIGIN = "http://testserver"
C = {name: i for i, name in enumerate(COLUMNS)}


def table(n: int, t: float) -> np.ndarray:
    rows = np.zeros((n, len(COLUMNS)))
    rows[:, C["t"]] = t
    rows[:, C["x"]] = np.arange(n) * 0.1
    rows[:, C["y"]] = -np.arange(n) * 0.2
    rows[:, C["err"]] = 0.01 * (1 + np.arange(n))
    rows[:, C["seen"]] = 1
    rows[1, [C["x"], C["y"], C["err"]]] = np.nan     # robot 1 not seen
    rows[1, C["seen"]] = 0
    rows[:, C["rtt_ms"]] = 31.25
    return rows


def frame(n: int = 3, t: float = 1.5) -> dict:
    rows = table(n, t)
    return {"t": t, "table": rows, "held": np.array([False, True] + [False] * (n - 2)),
            "links": ["ready"] * n, "battery_mv": [7400] + [0] * (n - 1),
            "formation_err": formation_error(rows)}


@pytest.fixture
def live():
    state, hold = LiveState(), OperatorHold()
    state.begin_run({"name": "full", "robots": ["r1", "r2", "r3"], "index": 0, "count": 1,
                     "duration_s": 10.0, "converge_s": 5.0, "workspace_m": [4.13, 2.32]})
    hold.begin(["r1", "r2", "r3"])
    client = TestClient(live_app(state, hold, TOKEN, origins=frozenset({ORIGIN}), push_hz=200))
    return state, hold, client


def test_the_page_and_its_assets_need_the_token(live):
    _, _, client = live
    page = client.get(f"/{TOKEN}/")
    assert page.status_code == 200 and "STOP ALL" in page.text
    assert page.headers["x-frame-options"] == "DENY"
    for asset in ("live.js", "live.css"):
        assert client.get(f"/{TOKEN}/{asset}").status_code == 200
    for path in ("/", "/live.js", f"/{TOKEN}x/", f"/{TOKEN[:-1]}/", f"/wrong/{TOKEN}/",
                 "/favicon.ico"):
        assert client.get(path).status_code == 403, path


def test_another_origin_is_refused(live):
    _, _, client = live
    assert client.get(f"/{TOKEN}/", headers={"Origin": ORIGIN}).status_code == 200
    assert client.get(f"/{TOKEN}/", headers={"Origin": "http://evil.example"}).status_code == 403


@pytest.mark.parametrize("path,headers", [
    ("/wrong/ws", {"Origin": ORIGIN}),
    ("/ws", {}),
    (f"/{TOKEN}/ws", {"Origin": "http://evil.example"}),
    (f"/{TOKEN}/ws", {"Origin": "http://127.0.0.1:1"}),
])
def test_a_websocket_without_the_token_or_from_another_origin_is_refused(live, path, headers):
    _, _, client = live
    with pytest.raises(WebSocketDisconnect) as refused:
        with client.websocket_connect(path, headers=headers):
            pass
    assert refused.value.code == 1008    # closed before accepting: the server answers 403


def test_the_websocket_pushes_the_run_its_events_and_the_latest_frame(live):
    state, _, client = live
    state.event({"t": 0.5, "kind": "marker_lost", "robot": "r2", "rtt": float("nan")})
    state.post(frame())
    with client.websocket_connect(f"/{TOKEN}/ws", headers={"Origin": ORIGIN}) as ws:
        got = {}
        while len(got) < 3:
            msg = json.loads(ws.receive_text())     # strict JSON: NaN would not parse in JS
            got.setdefault(msg["type"], msg)
    run, events, f = got["run"], got["events"]["events"], got["frame"]
    assert run["robots"] == ["r1", "r2", "r3"] and run["workspace_m"] == [4.13, 2.32]
    assert events == [{"t": 0.5, "kind": "marker_lost", "robot": "r2", "rtt": None}]
    assert f["t"] == 1.5
    assert f["x"] == [0.0, None, 0.2] and f["y"] == [-0.0, None, -0.4]
    assert f["seen"] == [1, 0, 1] and f["held"] == [False, True, False]
    assert f["battery_v"] == [7.4, None, None] and f["link"] == ["ready"] * 3
    assert f["rtt_ms"] == [31.2, 31.2, 31.2] or f["rtt_ms"] == [31.3, 31.3, 31.3]
    assert f["formation_err"] == pytest.approx((0.01 + 0.03) / 2)   # robots seen only


def test_stop_and_resume_requests_reach_the_hold_with_the_time_shown(live):
    state, hold, client = live
    state.post(frame(t=2.25))
    with client.websocket_connect(f"/{TOKEN}/ws", headers={"Origin": ORIGIN}) as ws:
        ws.send_text(json.dumps({"type": "stop", "robot": None}))
        ws.send_text(json.dumps({"type": "stop", "robot": "r2"}))
        ws.send_text("not json")
        ws.send_bytes(b"\x00stop")
        ws.send_text(json.dumps({"type": "launch", "robot": "r1"}))
        ws.send_text(json.dumps({"type": "resume", "robot": "r1"}))
        ws.receive_text()
    changes = []
    for _ in range(100):                      # the requests are handled in the app's loop
        changes += hold.changes()
        if len(changes) == 3:
            break
    assert [(c.kind, c.robot, c.robots) for c in changes] == [
        ("operator_stop", None, (0, 1, 2)), ("operator_stop", "r2", (1,)),
        ("operator_resume", "r1", (0,))]
    assert all(c.requested_t == 2.25 for c in changes)
    assert hold.held.tolist() == [False, True, True]


def test_frames_are_serialised_once_and_the_mailbox_keeps_only_the_latest():
    state = LiveState()
    assert state.frame_json() == (0, None)
    state.post(frame(t=1.0))
    state.post(frame(t=2.0))
    first = state.frame_json()
    assert first[0] == 2 and json.loads(first[1])["t"] == 2.0
    assert state.frame_json()[1] is first[1]          # cached, not serialised again
    assert frame_message(frame())["stage"] == 0


def test_a_held_robot_stays_held_in_the_next_run():
    hold = OperatorHold()
    hold.begin(["r1", "r2"])
    hold.request(True, "r2", 1.0)
    hold.changes()
    hold.begin(["r1", "r2"])
    (change,) = hold.changes()
    assert change.stop and change.robots == (1,) and "previous run" in change.reason
    assert hold.held.tolist() == [False, True]


def test_a_page_that_connects_late_gets_the_formation_error_so_far(live):
    state, _, client = live
    for k in range(10):                          # 30 frames/s: history at most every 50 ms
        state.post(frame(t=k / 30))
    with client.websocket_connect(f"/{TOKEN}/ws", headers={"Origin": ORIGIN}) as ws:
        run = json.loads(ws.receive_text())
    assert run["type"] == "run"
    times = [t for t, _ in run["errors"]]
    assert times == [round(k / 30, 4) for k in (0, 2, 4, 6, 8)]
    assert all(e == pytest.approx(0.02) for _, e in run["errors"])


def test_a_busy_port_fails_at_once_naming_the_option():
    from mitotiani.live.server import LiveServer
    with LiveServer(LiveState(), OperatorHold(), port=0) as first:
        assert first.url.startswith(f"http://127.0.0.1:{first.port}/{first.token}/")
        with pytest.raises(OSError, match="--live-port"):
            LiveServer(LiveState(), OperatorHold(), port=first.port)


def _upgrade_status(port: int, path: str, origin: str | None) -> bytes:
    """The status line a real server answers a websocket upgrade with."""
    import base64
    import os
    import socket
    with socket.create_connection(("127.0.0.1", port), timeout=10) as c:
        key = base64.b64encode(os.urandom(16)).decode()
        c.sendall((f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                   f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                   "Sec-WebSocket-Version: 13\r\n" +
                   (f"Origin: {origin}\r\n" if origin else "") + "\r\n").encode())
        return c.recv(200).split(b"\r\n")[0]


def test_the_real_server_answers_a_refused_websocket_with_403():
    from mitotiani.live.server import LiveServer
    with LiveServer(LiveState(), OperatorHold(), port=0) as s:
        ours = f"http://127.0.0.1:{s.port}"
        assert _upgrade_status(s.port, "/wrong/ws", ours) == b"HTTP/1.1 403 Forbidden"
        assert _upgrade_status(s.port, f"/{s.token}/ws", "http://evil.example") == \
            b"HTTP/1.1 403 Forbidden"
        assert _upgrade_status(s.port, f"/{s.token}/ws", ours) == b"HTTP/1.1 101 Switching Protocols"
