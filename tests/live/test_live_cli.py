"""`mitotiani sim --live` end to end without a browser: the page's address with its token is
printed, the page answers while the run goes on, and the run's results are written."""
from __future__ import annotations

import re
import threading
import urllib.error
import urllib.request

from mitotiani.cli.main import main

TINY = """
[experiment]
name = "tiny"
duration_s = 6.0
seed = 5

[simulation]
pose_mode = "fast"

[[robots]]
name = "a"
marker_id = 7
[[robots]]
name = "b"
marker_id = 8
"""


def test_sim_live_serves_the_page_while_it_runs(tmp_path, capsys, monkeypatch):
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    answers = {}
    from mitotiani.live import server as live_server
    started = live_server.LiveServer.start

    def start_and_probe(self, *args, **kw):       # ask the page while the run goes on
        out = started(self, *args, **kw)
        def probe():
            answers["page"] = urllib.request.urlopen(self.url, timeout=30).status
            try:
                urllib.request.urlopen(self.url.replace(self.token, "wrong"), timeout=30)
            except urllib.error.HTTPError as exc:
                answers["wrong"] = exc.code
        threading.Thread(target=probe, daemon=True).start()
        return out

    monkeypatch.setattr(live_server.LiveServer, "start", start_and_probe)
    code = main(["sim", "--config", str(config), "--out", str(tmp_path / "out"), "--quiet",
                 "--live", "--live-port", "0", "--live-speed", "3"])
    assert code == 0
    err = capsys.readouterr().err
    url = re.search(r"live page: (http://127\.0\.0\.1:\d+/[\w-]{20,}/)", err)
    assert url, err
    assert answers == {"page": 200, "wrong": 403}
    assert (tmp_path / "out" / "logs" / "tiny.csv").is_file()


def test_live_speed_must_be_positive(tmp_path, capsys):
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    assert main(["sim", "--config", str(config), "--out", str(tmp_path / "out"), "--quiet",
                 "--live", "--live-port", "0", "--live-speed", "0"]) == 2
    assert "--live-speed must be > 0" in capsys.readouterr().err
