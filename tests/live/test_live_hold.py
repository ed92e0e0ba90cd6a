"""The run loop with a live observer, without a browser: the operator's stop and resume, as
the server thread files them, stop the robots and are logged; the page's frames are the
logged ones."""
from __future__ import annotations

import numpy as np

from livecases import check_held, config, operator_events, run_watched
from mitotiani.links.robot_link import RobotLink
from mitotiani.live.observer import LiveObserver


def test_stop_all_holds_every_robot_at_zero_until_resumed(tmp_path, monkeypatch):
    stops = []
    real_stop = RobotLink.stop
    monkeypatch.setattr(RobotLink, "stop", lambda self: stops.append(self.name) or real_stop(self))
    live = LiveObserver()
    cfg = config(3.0)
    asked = {}

    def operator(t):                          # what the page's thread would do
        if t >= 1.0 and "stop" not in asked:
            asked["stop"] = live.state.latest_t
            live.hold.request(True, None, live.state.latest_t)
            stops.clear()
        if t >= 2.2 and "resume" not in asked:
            asked["resume"] = t
            live.hold.request(False, None, live.state.latest_t)

    data = run_watched(cfg, tmp_path, live, on_frame=operator)
    (stop,), (resume,) = operator_events(data, "operator_stop"), operator_events(data, "operator_resume")
    assert stop["robot"] is None and stop["robots"] == ["r1", "r2", "r3", "r4"]
    assert stop["requested_t"] == asked["stop"]
    check_held(data, stop, resume)
    # a stop frame went to every robot when the stop was taken (the end's stop_all after)
    assert stops[:4] == ["r1", "r2", "r3", "r4"]


def test_one_robot_stopped_the_others_go_on(tmp_path):
    live = LiveObserver()
    cfg = config(2.5)

    def operator(t):
        if t >= 0.8 and not live.hold.held.any():
            live.hold.request(True, "r3", live.state.latest_t)

    data = run_watched(cfg, tmp_path, live, on_frame=operator)
    (stop,) = operator_events(data, "operator_stop")
    assert stop["robot"] == "r3" and stop["robots"] == ["r3"]
    check_held(data, stop, None)
    after = data.t > stop["t"]
    others = np.abs(data.col("wl_cmd")[after][:, [0, 1, 3]])
    assert (others > 0).mean() > 0.9


def test_the_mailbox_holds_the_latest_logged_frame(tmp_path):
    live = LiveObserver()
    cfg = config(1.0)
    data = run_watched(cfg, tmp_path, live)
    frame_id, text = live.state.frame_json()
    assert frame_id == len(data.t)             # one post per frame
    import json
    msg = json.loads(text)
    assert msg["t"] == round(float(data.t[-1]), 4)
    np.testing.assert_allclose(msg["x"], data.col("x")[-1], atol=1e-5)
    np.testing.assert_allclose(msg["y"], data.col("y")[-1], atol=1e-5)
    header, _, _ = live.state.updates(0)
    assert header["robots"] == data.robots and header["ended"]["frames"] == len(data.t)
