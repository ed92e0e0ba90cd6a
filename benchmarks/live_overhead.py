"""What the live page costs the run loop: the loop's frame time (Experiment._step: observe,
control, send, log, and with a page the post to its mailbox) of a 16-robot simulated run in
fast pose mode, unpaced, in three set-ups measured in this run, interleaved:

  baseline     no live observer (the loop as without --live)
  served       the observer and its server, no page connected
  page         the same with a page connected: headless chromium when the Debian package
               is installed, else a websocket client in this process (the worse case: it
               takes the same interpreter lock as the loop)

It prints the median and 95th percentile frame time of each, their ratio to the baseline,
and the rate at which the page received frames (the target: >= 10 Hz with 16 robots): in
the unpaced runs the page can get no more frames than the loop makes, so a last run is
paced to real time (30 frames/s, as `mitotiani sim --live` runs) with the page watching.

    .venv/bin/python benchmarks/live_overhead.py [--socket]   (--socket: no browser)
"""
from __future__ import annotations

import asyncio
import copy
import shutil
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from mitotiani.live.observer import LiveObserver
from mitotiani.live.server import LiveServer
from mitotiani.runner.checks import check_config
from mitotiani.runner.config import parse_config, read_toml
from mitotiani.runner.experiment import Experiment
from mitotiani.runner.log import RunLog
from mitotiani.runner.starts import random_starts
from mitotiani.simulator import load_simulator

N_ROBOTS = 16
DURATION_S = 6.0
ROUNDS = 3


def config16():
    d = copy.deepcopy(read_toml(None)[0])
    d.pop("variants", None)
    d["experiment"].update(duration_s=DURATION_S, name="live16", seed=5)
    d["stages"]["converge_s"] = DURATION_S / 2
    d["simulation"]["pose_mode"] = "fast"
    d["formation"].update(radius_m=0.45, center_amplitude_m=0.5)  # 16 robots: a wider circle
    # fully connected, 16 robots (degree 15) fail the 30 Hz sampled-loop stability check
    d["controller"]["topology"] = "ring"
    d["robots"] = [{"name": f"r{i}", "port": f"sim://r{i}", "marker_id": i,
                    "description": "mitotiani_v1"} for i in range(1, N_ROBOTS + 1)]
    cfg = parse_config(d, "live16.toml")
    check_config(cfg, simulated=True)
    return cfg


class TimedExperiment(Experiment):
    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.step_s: list[float] = []

    def _step(self, *args):
        start = time.perf_counter()
        super()._step(*args)
        self.step_s.append(time.perf_counter() - start)


def one_run(cfg, out: Path, live: LiveObserver | None) -> tuple[list[float], float]:
    """Frame times after warm-up, and the frames per wall second of the whole run."""
    sim = load_simulator()
    starts = random_starts(cfg)
    session = sim.open_session(cfg, starts)
    start = time.perf_counter()
    try:
        with RunLog(out, cfg.name) as log:
            exp = TimedExperiment(cfg, session.source, session.observe, session.links, log,
                                  after_stop=session.after_stop, lockstep=session.lockstep,
                                  time_origin=session.time_origin, live=live)
            exp.run()
    finally:
        session.close()
    rate = len(exp.step_s) / (time.perf_counter() - start)
    return exp.step_s[10:], rate    # the first frames pay for warm-up


def frame_rate(stamps: list[float]) -> float:
    """Frames per second between the first and the last frame received [s stamps]."""
    return (len(stamps) - 1) / (stamps[-1] - stamps[0]) if len(stamps) > 1 else 0.0


class SocketPage:
    """A websocket client in a thread, noting when each frame arrives."""

    def __init__(self, url: str):
        self.url, self.stamps, self.stop = url.replace("http://", "ws://") + "ws", [], False
        self.ready = threading.Event()
        self.thread = threading.Thread(target=lambda: asyncio.run(self._run()), daemon=True)
        self.thread.start()
        self.ready.wait(10)

    async def _run(self):
        import websockets
        async with websockets.connect(self.url) as ws:
            self.ready.set()
            while not self.stop:
                try:
                    msg = await asyncio.wait_for(ws.recv(), 0.2)
                except TimeoutError:
                    continue
                if msg.startswith('{"type":"frame"'):
                    self.stamps.append(time.perf_counter())

    def frame_stamps(self) -> list[float]:
        return list(self.stamps)

    def close(self):
        self.stop = True
        self.thread.join(5)


class BrowserPage:
    """Headless chromium showing the page; the page notes when each frame arrives."""

    def __init__(self, url: str, chromium: str):
        from playwright.sync_api import sync_playwright
        self._p = sync_playwright().start()
        self.browser = self._p.chromium.launch(executable_path=chromium)
        self.page = self.browser.new_page(viewport={"width": 1280, "height": 820})
        self.page.add_init_script("window.__frames = []; const _ws = window.WebSocket;"
                                  "window.WebSocket = function (u) { const w = new _ws(u);"
                                  "w.addEventListener('message', e => { if (e.data.startsWith("
                                  "'{\"type\":\"frame\"')) window.__frames.push("
                                  "performance.now() / 1000); }); return w; };"
                                  "window.WebSocket.OPEN = _ws.OPEN;")
        self.page.goto(url)
        self.page.wait_for_function("() => window.live && live.connected")

    def frame_stamps(self) -> list[float]:
        return self.page.evaluate("window.__frames")

    def close(self):
        self.browser.close()
        self._p.stop()


def main() -> None:
    cfg = config16()
    chromium = None if "--socket" in sys.argv else shutil.which("chromium")
    page_kind = "headless chromium" if chromium else "websocket client (no chromium)"
    times: dict[str, list[float]] = {"baseline": [], "served": [], "page": []}
    received = []                               # (page frames/s, loop frames/s)

    def watched(out: Path, pace: float | None) -> list[float]:
        live = LiveObserver(pace=pace)
        with LiveServer(live.state, live.hold, port=0) as server:
            page = BrowserPage(server.url, chromium) if chromium else SocketPage(server.url)
            try:
                steps, loop_rate = one_run(cfg, out, live)
                time.sleep(0.2)                       # the last push reaches the page
                received.append((frame_rate(page.frame_stamps()), loop_rate))
            finally:
                page.close()
        return steps

    with tempfile.TemporaryDirectory() as tmp:
        one_run(cfg, Path(tmp) / "warm", None)        # firmware build, numba, caches
        for k in range(ROUNDS):
            times["baseline"] += one_run(cfg, Path(tmp) / f"a{k}", None)[0]
            live = LiveObserver()
            with LiveServer(live.state, live.hold, port=0):
                times["served"] += one_run(cfg, Path(tmp) / f"b{k}", live)[0]
            times["page"] += watched(Path(tmp) / f"c{k}", None)
        watched(Path(tmp) / "paced", 1.0)
    base = statistics.median(times["baseline"])
    base95 = float(np.percentile(times["baseline"], 95))
    print(f"live page overhead on the run loop: {N_ROBOTS} robots, fast poses, "
          f"{ROUNDS} x {DURATION_S:g} s per set-up, page = {page_kind}")
    print(f"{'set-up':10s} {'frames':>7s} {'median ms':>10s} {'p95 ms':>8s} "
          f"{'median/base':>12s} {'p95/base':>9s}")
    for name, samples in times.items():
        med, p95 = statistics.median(samples), float(np.percentile(samples, 95))
        print(f"{name:10s} {len(samples):7d} {med * 1e3:10.3f} {p95 * 1e3:8.3f} "
              f"{med / base:12.2f} {p95 / base95:9.2f}")
    for (page_rate, loop_rate), what in zip(received, ["unpaced"] * ROUNDS + ["paced 1x"]):
        print(f"page received {page_rate:5.1f} frames/s, the loop made {loop_rate:5.1f} "
              f"({what}; push rate 20 Hz, target >= 10)")


if __name__ == "__main__":
    main()
