"""Link faults in simulated runs (SIL firmware behind lossy simulated radios): robots on the
wrong ports, links that start under loss, consensus while a link is lost, and how fast a
lost link is noticed."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from mitotiani.links.errors import LinkError
from mitotiani.runner.checks import check_config
from mitotiani.runner.config import parse_config
from mitotiani.runner.starts import random_starts
from mitotiani_sim.session import open_sim_session

from simcases import PAPER, TEST_CONVERGE_S


def config_with(duration_s: float, *, ports=None, link=None, faults=(), seed: int = 3):
    """The paper's set-up, short, with the robots' ports and the simulated radio changed."""
    d = copy.deepcopy(PAPER)
    d.pop("variants")
    d["experiment"].update(duration_s=duration_s, seed=seed, name="test")
    d["stages"]["converge_s"] = TEST_CONVERGE_S
    d["simulation"]["pose_mode"] = "fast"
    d["simulation"]["faults"] = [dict(f) for f in faults]
    if link:
        d["simulation"]["link"] = dict(link)
    for robot, port in zip(d["robots"], ports or ()):
        robot["port"] = port
    cfg = parse_config(d, "test.toml")
    check_config(cfg, simulated=True)
    return cfg


def test_swapped_ports_refuse_the_run_before_motion_naming_both():
    cfg = config_with(6.0, ports=["sim://r2", "sim://r1", "sim://r3", "sim://r4"])
    with pytest.raises(LinkError) as info:
        open_sim_session(cfg, random_starts(cfg))
    text = str(info.value)
    assert "r1 at sim://r2" in text and "r2 at sim://r1" in text and "swapped" in text
    assert "r3" not in text and "r4" not in text


def test_two_robots_on_one_port_refuse_the_run_naming_both():
    cfg = config_with(6.0, ports=["sim://r1", "sim://r1", "sim://r3", "sim://r4"])
    with pytest.raises(LinkError, match=r"robots r1, r2 are given one port sim://r1"):
        open_sim_session(cfg, random_starts(cfg))


def test_a_run_whose_links_drop_one_byte_in_a_hundred_from_the_start_completes(tmp_path):
    from simcases import run_recorded
    cfg = config_with(7.0, link={"drop_prob": 0.01})
    rec = run_recorded(cfg, tmp_path)
    data = rec.data
    assert data.t[-1] > 6.9
    # configured despite the loss: every robot answered, and tracks
    assert np.all(data.col("telemetry_rx")[-1] > 50)
    # (the first recorded second: with this seed's byte losses one robot needs four configs,
    # so recording starts at ~1.9 s since frames carry a MAC)
    assert np.nanmean(data.err[data.t > 6.0]) < 0.5 * np.nanmean(data.err[data.t < data.t[0] + 1.0])


@pytest.mark.parametrize("seed", [1, 2])
def test_hello_gets_through_when_five_bytes_in_a_hundred_are_lost(seed):
    # (the config's retries are shown under 1 % loss above and against a scripted robot in
    # tests/links; at 5 % loss telemetry mostly fails its CRC and the link drops anyway)
    from mitotiani.links import LinkManager, LinkState
    from mitotiani.robot import load_robot
    from mitotiani_sim.link import LinkConfig
    from mitotiani_sim.world import World
    names = ["r1", "r2", "r3", "r4"]
    lossy = LinkConfig(drop_prob=0.05, corrupt_prob=0.01)
    with World([[0.3 * i, 0.0, 0.0] for i in range(4)], names=names, robot_ids=[1, 2, 3, 4],
               link=lossy, seed=seed) as world:
        from mitotiani.links import RobotEntry
        fleet = LinkManager([RobotEntry(n, f"sim://{n}", i + 1, load_robot()) for i, n in enumerate(names)],
                            clock=world.now)
        step = lambda: world.advance(0.01)  # noqa: E731
        fleet.connect_all(step=step)
        # each robot answered hello with its identity (it may have dropped again since: at
        # this loss few frames pass their check, and the link reconnects by itself)
        assert all(link.has_connected and link.state != LinkState.FAILED for link in fleet.links)
        assert [link.identity.robot_id for link in fleet.links] == [1, 2, 3, 4]
        assert max(link._hello_tries for link in fleet.links) > 1   # the loss really bit
        fleet.close()


@pytest.mark.parametrize("drop_s", [4.0, 12.0])
def test_a_lost_link_leaves_the_consensus_and_rejoins_without_a_step(tmp_path, drop_s):
    """Like a lost marker: while r2's link is down its error is out of its neighbours' term;
    back, it is let in only once its error is near theirs, and then gradually."""
    from simcases import config, events, run_recorded
    t0 = 22.0                      # converged by then (test_experiment_sim: 22 s)
    t1 = t0 + drop_s
    rec = run_recorded(config(t1 + 8.0, faults=[{"kind": "link_drop", "agent": "r2", "t0": t0, "t1": t1}]),
                       tmp_path)
    data, t = rec.data, rec.data.t
    others = np.delete(data.err, 1, axis=1)
    before = np.nanmax(others[(t > t0 - 2.0) & (t < t0)])
    assert before < 0.015
    # the others keep their formation error once r2's loss is noticed, and after it is back
    lost = [e["t"] for e in events(data, "link_lost", "r2")]
    ready = [e["t"] for e in events(data, "link_ready", "r2") if e["t"] > t0]
    assert lost and ready
    # (what r2 pulled before its loss was noticed decays at the rate alpha + degree)
    assert np.nanmax(others[(t >= lost[0] + 1.0) & (t < t1)]) < 0.015
    assert np.nanmax(others[t >= t1]) < 0.02
    # noticed within three telemetry periods, r2 barely pulls them at all
    assert np.nanmax(others[(t >= t0) & (t < t1)]) < 0.015
    # no step in the others' commands when r2 comes back
    du = np.abs(np.diff(np.delete(np.stack([data.col("ux"), data.col("uy")], -1), 1, axis=1), axis=0)).max(axis=(1, 2))
    steady = du[(t[1:] > t0 - 3.0) & (t[1:] < t0)].max()
    around = du[(t[1:] > ready[0] - 0.2) & (t[1:] < t1 + 6.0)].max()
    assert around < 3 * steady + 0.01, (around, steady)
    # and r2 itself converges back to the formation
    assert data.err[-1, 1] < 0.3 * np.nanmax(data.err[(t > t1) & (t < t1 + 1.0), 1])


@pytest.mark.parametrize("t0", [6.0, 6.37, 6.71])   # drops at three phases of the telemetry
def test_a_dropped_link_is_noticed_within_three_telemetry_periods(tmp_path, t0):
    from mitotiani.robot import load_robot
    from simcases import config, events, run_recorded
    period = 1.0 / load_robot().link.telemetry_hz
    rec = run_recorded(config(8.0, faults=[{"kind": "link_drop", "agent": "r2", "t0": t0, "t1": t0 + 1.0}]),
                       tmp_path)
    data = rec.data
    lost = [e["t"] for e in events(data, "link_lost", "r2")]
    assert lost, "the drop was not noticed"
    # within three telemetry periods of the last telemetry heard (before: 1 s of silence) ...
    heard = data.t[1:][np.diff(data.col("telemetry_rx")[:, 1]) > 0]
    last_heard = heard[heard <= lost[0]].max()
    assert lost[0] - last_heard <= 3 * period, lost[0] - last_heard
    # ... which is at most one radio latency (40 ms) after the drop: what was on its way
    # when the radio went down still arrives, and reads come once a camera frame
    assert t0 < lost[0] <= t0 + 3 * period + 0.040 + 1 / 30, lost[0] - t0
    # no drop but the real one: the usual jitter of telemetry is not a loss
    assert len(lost) == 1 and rec.data.col("drops")[-1].tolist() == [0, 1, 0, 0]
