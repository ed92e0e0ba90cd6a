"""Run length limits: the value the user changed is the one named (cases hypothesis found
in test_config's mutation fuzz)."""
from __future__ import annotations

import copy

import pytest

from mitotiani.runner.checks import check_config
from mitotiani.runner.config import MAX_DURATION_S, ConfigError, parse_config, read_toml


def paper() -> dict:
    d, _, _ = read_toml(None)
    return copy.deepcopy(d)


def refusal(d: dict) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        check_config(parse_config(d, "limits.toml"))
    return info.value


@pytest.mark.parametrize("duration", [5.060750031609134e-244, 1.0, 5.0, 10.0])
def test_a_run_shorter_than_the_paper_convergence_names_the_duration(duration):
    d = paper()
    d["experiment"]["duration_s"] = duration
    err = refusal(d)
    assert err.key == "experiment.duration_s"
    assert f"stages.converge_s = {d['stages']['converge_s']:g} s" in str(err)


def test_a_convergence_stage_longer_than_the_run_names_the_stage():
    d = paper()
    d["stages"]["converge_s"] = d["experiment"]["duration_s"] + 1.0
    assert refusal(d).key == "stages.converge_s"


@pytest.mark.parametrize("duration", [MAX_DURATION_S * 1.001, 2_147_483_647.0])
def test_a_run_longer_than_the_limit_is_refused_before_any_check_samples_it(duration):
    d = paper()
    d["experiment"]["duration_s"] = duration
    err = refusal(d)
    assert err.key == "experiment.duration_s" and "split" in str(err)

