"""The live page in a real browser: Debian's chromium driven by Playwright. The page must
show the robots where the log says they are, stop them (space, STOP ALL, per robot), come
back after the host moves to the next run or restarts, and refuse a wrong token.

Skipped, with the reason, only when chromium or Playwright is missing (scripts/setup.sh
installs both)."""
from __future__ import annotations

import os
import shutil
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from livecases import check_held, config, operator_events, run_watched
from mitotiani.live.hold import OperatorHold
from mitotiani.live.observer import LiveObserver
from mitotiani.live.server import LiveServer
from mitotiani.live.state import LiveState
from mitotiani.runner.suite import run_suite
from mitotiani_sim.session import open_sim_session

sync_api = pytest.importorskip("playwright.sync_api",
                               reason="the Python package 'playwright' is not installed (dev extra)")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None:
    pytest.skip("the Debian package 'chromium' is not installed (scripts/apt-packages.txt)",
                allow_module_level=True)

WAIT_MS = 60_000          # a loaded machine runs the simulation slower than real time
# Where the documentation's picture of the page goes when asked for (docs/live.md).
SCREENSHOT = os.environ.get("MITOTIANI_LIVE_SCREENSHOT")


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM)   # never Playwright's own download
        yield b
        b.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1280, "height": 820})
    yield context.new_page()
    context.close()


class Background(threading.Thread):
    """The run in a thread while the test drives the browser; its error is raised on join."""

    def __init__(self, target):
        super().__init__(daemon=True)
        self.target_fn, self.error, self.value = target, None, None
        self.start()

    def run(self):
        try:
            self.value = self.target_fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            self.error = exc

    def result(self, timeout=300):
        self.join(timeout)
        assert not self.is_alive(), "the run did not finish"
        if self.error is not None:
            raise self.error
        return self.value


def wait_t(page, t: float, run: str | None = None) -> None:
    cond = f"() => live.frame && live.frame.t >= {t!r}"
    if run is not None:
        cond += f" && live.run && live.run.name === {run!r}"
    page.wait_for_function(cond, timeout=WAIT_MS)


SHOWN = """() => ({t: Number(document.getElementById('workspace').dataset.t),
  robots: [...document.querySelectorAll('#robots-layer .robot')].map(g => ({
    name: g.dataset.robot, x: g.dataset.x === '' ? null : Number(g.dataset.x),
    y: g.dataset.y === '' ? null : Number(g.dataset.y), held: g.dataset.held === '1'}))})"""


def test_the_page_shows_the_robots_where_the_log_says(page, tmp_path):
    live = LiveObserver(pace=1.0)
    with LiveServer(live.state, live.hold, port=0) as server:
        run = Background(lambda: run_watched(config(4.0), tmp_path, live))
        page.goto(server.url)
        wait_t(page, 1.0)
        shown = []
        for _ in range(6):
            shown.append(page.evaluate(SHOWN))
            time.sleep(0.25)
        page.screenshot(path=str(tmp_path / "live.png"))
        if SCREENSHOT:
            Path(SCREENSHOT).write_bytes((tmp_path / "live.png").read_bytes())
        data = run.result()
    assert len({s["t"] for s in shown}) > 1, "the page did not move"
    for s in shown:
        assert [r["name"] for r in s["robots"]] == data.robots
        (k,) = np.flatnonzero(np.abs(data.t - s["t"]) < 1e-3)    # the frame the page showed
        for i, r in enumerate(s["robots"]):
            assert r["x"] == pytest.approx(data.col("x")[k, i], abs=1e-4)
            assert r["y"] == pytest.approx(data.col("y")[k, i], abs=1e-4)


def test_space_stops_all_resume_releases_and_one_robot_stops_alone(page, tmp_path):
    live = LiveObserver(pace=1.0)
    with LiveServer(live.state, live.hold, port=0) as server:
        run = Background(lambda: run_watched(config(5.5), tmp_path, live))
        page.goto(server.url)
        wait_t(page, 1.0)
        page.keyboard.press("Space")
        page.wait_for_function("() => live.frame.held.every(h => h)", timeout=WAIT_MS)
        assert page.locator("#robots tbody tr.held").count() == 4
        wait_t(page, page.evaluate("live.frame.t") + 1.2)
        page.click("#resume-all")
        page.wait_for_function("() => live.frame.held.every(h => !h)", timeout=WAIT_MS)
        wait_t(page, page.evaluate("live.frame.t") + 0.6)
        page.click("#robots tr[data-robot='r2'] button")
        page.wait_for_function("() => live.frame.held[1] && !live.frame.held[0]", timeout=WAIT_MS)
        page.wait_for_function("() => live.events.some(e => e.kind === 'operator_stop' && e.robot === 'r2')",
                               timeout=WAIT_MS)
        data = run.result()
    stop_all, stop_r2 = operator_events(data, "operator_stop")
    (resume_all,) = operator_events(data, "operator_resume")
    assert stop_all["robot"] is None and stop_r2["robot"] == "r2"
    check_held(data, stop_all, resume_all)
    check_held(data, stop_r2, None)


def test_the_page_follows_the_next_run_of_a_suite(page, tmp_path):
    cfg = config(2.0, variants=("full", "ring"))
    live = LiveObserver(pace=1.0, runs=2)
    with LiveServer(live.state, live.hold, port=0) as server:
        suite = Background(lambda: run_suite(cfg, open_sim_session, tmp_path, live=live,
                                             show_progress=False))
        page.goto(server.url)
        wait_t(page, 0.5, run="full")
        wait_t(page, 0.5, run="ring")
        assert page.locator("#robots-layer .robot").count() == 4
        assert "(2/2)" in page.inner_text("#run")
        suite.result()


def test_the_page_reconnects_after_the_server_restarts(page):
    state, hold = LiveState(), OperatorHold()
    state.begin_run({"name": "before", "robots": ["r1"], "index": 0, "count": 1,
                     "duration_s": 10.0, "converge_s": 5.0, "workspace_m": [4.13, 2.32]})
    server = LiveServer(state, hold, port=0).start()
    port, token = server.port, server.token
    try:
        page.goto(server.url)
        page.wait_for_function("() => live.connected && live.run.name === 'before'", timeout=WAIT_MS)
    finally:
        server.stop()
    page.wait_for_function("() => !live.connected", timeout=WAIT_MS)
    assert "reconnecting" in page.inner_text("#connection")
    state.begin_run({"name": "after", "robots": ["r1", "r2"], "index": 0, "count": 1,
                     "duration_s": 10.0, "converge_s": 5.0, "workspace_m": [4.13, 2.32]})
    with LiveServer(state, hold, port=port, token=token):
        page.wait_for_function("() => live.connected && live.run.name === 'after'", timeout=WAIT_MS)
        assert page.locator("#robots tbody tr").count() == 2


PROBE = """url => new Promise(done => {
  const ws = new WebSocket(url);
  ws.onopen = () => { ws.close(); done('open'); };
  ws.onerror = () => done('refused');
})"""


def test_a_wrong_token_or_another_origin_is_refused(page):
    state, hold = LiveState(), OperatorHold()
    with LiveServer(state, hold, port=0) as server:
        root = f"http://127.0.0.1:{server.port}/"
        assert page.goto(root + "not-the-token/").status == 403
        assert page.goto(root).status == 403
        ws = f"ws://127.0.0.1:{server.port}/"
        assert page.evaluate(PROBE, ws + "not-the-token/ws") == "refused"
        assert page.goto(server.url).status == 200           # same origin, right token
        assert page.evaluate(PROBE, ws + server.token + "/ws") == "open"
        page.goto("about:blank")                              # another origin, right token
        assert page.evaluate(PROBE, ws + server.token + "/ws") == "refused"
