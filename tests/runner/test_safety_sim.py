"""The safety filter in the run loop, against the simulated world's true poses."""
from __future__ import annotations

import numpy as np
import pytest

from mitotiani.robot import load_robot

from safetycases import centre_distances, offsets_config, run_from

ROBOT = load_robot()
BODY = ROBOT.geometry.body_radius_m
HEAD_ON = [(-0.5, 0.0, 0.0), (0.5, 0.0, np.pi)]      # each robot's goal is the other's start
SWAP = [(0.5, 0.0), (-0.5, 0.0)]


@pytest.fixture(scope="module")
def head_on(tmp_path_factory):
    out = tmp_path_factory.mktemp("head_on")
    on = run_from(offsets_config(SWAP, 8.0, safety={"enabled": True}), HEAD_ON, out / "on")
    off = run_from(offsets_config(SWAP, 8.0), HEAD_ON, out / "off")
    return on, off


def test_head_on_robots_never_overlap_and_both_stop(head_on):
    on, off = head_on
    assert centre_distances(off.poses).min() < 2 * BODY      # without it they drive through
    assert centre_distances(on.poses).min() >= 2 * BODY
    # Deadlock, symmetric: both stop short of each other and wait.
    late = on.t >= on.t[-1] - 2.0
    assert np.abs(on.wheels[late]).max() < 1.0
    assert any(e["kind"] == "safety_filter" for e in on.data.events)


def test_robots_driven_at_a_wall_stay_inside(tmp_path):
    width, height = 2.0, 1.2
    # Goals beyond the right wall and the top wall (past the checks a config gets, as a
    # perturbation could put them): the filter keeps each body a margin inside.
    offs, starts = [(1.3, 0.0), (0.0, 0.9)], [(0.6, 0.0, 0.0), (-0.1, 0.3, np.pi / 2)]
    runs = {on: run_from(offsets_config(offs, 6.0, safety={"enabled": on}, check=False,
                                        width_m=width, height_m=height), starts, tmp_path / str(on))
            for on in (True, False)}

    def outside(rec):
        x, y = rec.poses[..., 0], rec.poses[..., 1]
        return (np.abs(x) + BODY > width / 2) | (np.abs(y) + BODY > height / 2)

    assert outside(runs[False]).any()
    rec = runs[True]
    assert not outside(rec).any()
    assert np.abs(rec.wheels[rec.t >= rec.t[-1] - 0.5]).max() < 1.0     # stopped at the walls
    assert any(e["kind"] == "safety_filter" for e in rec.data.events)


def test_off_is_the_run_without_the_table_bit_for_bit(tmp_path):
    absent = run_from(offsets_config(SWAP, 3.0), HEAD_ON, tmp_path / "a")
    off = run_from(offsets_config(SWAP, 3.0, safety={"enabled": False, "margin_m": 0.2}),
                   HEAD_ON, tmp_path / "b")
    assert absent.data.path.read_bytes() == off.data.path.read_bytes()
    assert not any(e["kind"] == "safety_filter" for e in off.data.events)


def test_on_changes_nothing_while_no_barrier_binds(tmp_path):
    # Far apart, each driven gently along its own lane: the filter never acts, so the
    # run is the run without it, record for record.
    offs, starts = [(0.6, 0.5), (0.6, -0.5)], [(0.0, 0.5, 0.0), (0.0, -0.5, 0.0)]
    off = run_from(offsets_config(offs, 3.0), starts, tmp_path / "off")
    on = run_from(offsets_config(offs, 3.0, safety={"enabled": True}), starts, tmp_path / "on")
    assert not any(e["kind"] == "safety_filter" for e in on.data.events)
    assert off.data.path.read_bytes() == on.data.path.read_bytes()


def test_the_report_counts_collisions_and_filter_frames(head_on, tmp_path):
    from mitotiani.report import write_report
    from mitotiani.report.safety import safety_row
    on, off = head_on
    bad, good = safety_row(off.data), safety_row(on.data)
    assert bad.collisions >= 1 and bad.collision_frames > 0 and bad.min_clearance_m < 0
    assert bad.filtered_frames == 0
    assert good.collisions == 0 and good.collision_frames == 0 and good.min_clearance_m > 0
    assert good.filtered_frames == sum(e["kind"] == "safety_filter" for e in on.data.events) > 0
    assert good.boundary_frames == bad.boundary_frames == 0
    # The true poses agree with what the report found in the measured ones: to the pose
    # noise (2 mm), and to how far the true distance moves in the frames around its
    # least (the measured poses are of a moment a little before the frame's own).
    true = centre_distances(on.poses)[:, 0]
    near = true[max(true.argmin() - 5, 0):true.argmin() + 6]
    assert (true.min() - 2 * BODY) == pytest.approx(good.min_clearance_m,
                                                    abs=0.002 + 2 * np.abs(np.diff(near)).max())
    md = write_report(tmp_path, [on.data, off.data])["table_md"].read_text()
    assert "## Safety" in md and "| collisions |" in md


def test_with_contacts_head_on_robots_push_but_never_overlap(tmp_path):
    from mitotiani.report.safety import safety_row
    cfg = offsets_config(SWAP, 6.0, simulation={"contacts": True})
    rec = run_from(cfg, HEAD_ON, tmp_path)
    assert centre_distances(rec.poses).min() >= 2 * BODY - 1e-9
    contacts = [e for e in rec.data.events if e["kind"] == "contact"]
    assert contacts and {e["robot"] for e in contacts} <= {"r1", "r2"}
    assert contacts[0]["other"] in ("r1", "r2") and 0 < contacts[0]["t"] < 6.0
    row = safety_row(rec.data)
    assert row.contacts == len(contacts)
    # The logged poses are the controller's, predicted across the camera latency with the
    # commands sent: a robot held by the other is believed to have driven on into it.
    assert row.collisions >= 1


def test_walls_hold_a_robot_driven_through_them(tmp_path):
    cfg = offsets_config([(1.3, 0.0), (0.0, 0.9)], 4.0, simulation={"walls": True},
                         check=False, width_m=2.0, height_m=1.2)
    rec = run_from(cfg, [(0.6, 0.0, 0.0), (-0.1, 0.3, np.pi / 2)], tmp_path)
    x, y = rec.poses[..., 0], rec.poses[..., 1]
    assert (np.abs(x) + BODY <= 1.0 + 1e-9).all() and (np.abs(y) + BODY <= 0.6 + 1e-9).all()
    walls = {e.get("wall") for e in rec.data.events if e["kind"] == "contact"}
    assert {"x+", "y+"} <= walls
