"""A bad sweep file is refused before anything runs, naming the key."""
from __future__ import annotations

import numpy as np
import pytest

from mitotiani.cli.main import main
from mitotiani.runner.config import ConfigError
from mitotiani.sweep.spec import read_sweep

from sweepcases import sweep_file


def refusal(tmp_path, axes: str, extra: str = "") -> ConfigError:
    spec_path = sweep_file(tmp_path, axes, extra=extra)
    with pytest.raises(ConfigError) as info:
        spec = read_sweep(spec_path)
        for cell in spec.cells():
            spec.resolve(cell)
    return info.value


@pytest.mark.parametrize("axes, extra, key", [
    ('controller.alpah = [0.1, 0.2]\n', "", "axes.controller.alpah"),
    ('controller.alpha = []\n', "", "axes.controller.alpha"),
    ('controller.alpha = [0.1, 0.2]\ncontroller.topology = ["full"]\n', 'mode = "zip"\n',
     "axes.controller.alpha"),
    ('controller.alpha = 0.5\n', "", "axes.controller.alpha"),
    ('controller.alpha = [0.1]\n', 'bogus = 1\n', "bogus"),
    ('controller.alpha = [0.1]\n', 'mode = "diagonal"\n', "mode"),
    ('seeds = 0\n', "", "axes.seeds"),
    ('controller.topology = ["full", "hexagon"]\n', "", "axes.controller.topology"),
    ('variant = ["nope"]\n', "", "axes.variant"),
    ('controller.alpha = [0.1]\n', '[executor]\njobs = 0\n', "executor.jobs"),
])
def test_a_bad_sweep_file_is_refused_naming_the_key(tmp_path, axes, extra, key):
    assert refusal(tmp_path, axes, extra).key == key


def test_the_sweep_command_refuses_before_running_anything(tmp_path, capsys):
    spec_path = sweep_file(tmp_path, 'controller.alpha = [0.5]\ncontroller.alpah = [1]\n')
    out = tmp_path / "out"
    assert main(["sweep", "--config", str(spec_path), "--out", str(out), "--jobs", "1"]) == 2
    assert "axes.controller.alpah" in capsys.readouterr().err
    assert not out.exists()


def test_cells_cross_by_default_zip_on_request_and_seeds_cross_both(tmp_path):
    axes = 'controller.alpha = [0.5, 1.0]\ncontroller.topology = ["full", "ring"]\nseeds = 2\n'
    crossed = read_sweep(sweep_file(tmp_path, axes)).cells()
    zipped = read_sweep(sweep_file(tmp_path, axes, extra='mode = "zip"\n')).cells()
    assert len(crossed) == 8 and len(zipped) == 4
    assert [(c.values["controller.alpha"], c.values["controller.topology"], c.seed)
            for c in zipped] == [(0.5, "full", 1), (0.5, "full", 2), (1.0, "ring", 1),
                                 (1.0, "ring", 2)]


def test_a_cell_resolves_to_the_base_with_its_values(tmp_path):
    spec = read_sweep(sweep_file(tmp_path, 'controller.alpha = [0.75]\nseeds = [7]\n'
                                           'variant = ["ring"]\n'))
    run = spec.resolve(spec.cells()[0])
    assert (run.controller.alpha, run.seed, run.name, run.controller.topology) == \
        (0.75, 7, "ring", "ring")
    assert run.simulation.pose_mode == "fast" and run.duration_s == 2.0


def test_a_fleet_size_axis_makes_robots_like_the_first_on_a_circle_grown_to_fit(tmp_path):
    # 12, not more: the base's fully connected graph of 16 robots (degree 15) is refused
    # by the sampled-data stability check at 30 Hz with the camera latency; stage 1's own
    # gain (2 1/s) on degree 11 is past that bound too, so this sweep keeps one gain (α)
    spec = read_sweep(sweep_file(tmp_path, "fleet_size = [3, 12]\n"
                                           "stages.converge_alpha = [0.25]\n"))
    small, large = (spec.resolve(c) for c in spec.cells())
    assert [r.name for r in small.robots] == ["r1", "r2", "r3"]
    assert [r.marker_id for r in large.robots] == list(range(1, 13))
    assert large.robots[5].description == small.robots[0].description
    assert small.formation.radius_m == 0.3            # the base's circle has room for 3
    footprint = 2 * large.robots[0].description.geometry.body_radius_m
    chord = 2 * large.formation.radius_m * np.sin(np.pi / 12)
    assert chord == pytest.approx(1.5 * footprint)


def test_a_fleet_too_large_for_the_workspace_is_refused_naming_the_axis(tmp_path):
    err = refusal(tmp_path, "fleet_size = [4, 40]\n")
    assert err.key == "axes.fleet_size" and "outside" in str(err)
