"""The runs of a job (runner.suite.plan_runs): every variant on the same seeds, the
statistics in fast pose mode, rendered twins of the first seeds, unique run names."""
from __future__ import annotations

import copy

from hypothesis import given, settings, strategies as st

from mitotiani.runner.config import parse_config
from mitotiani.runner.suite import plan_runs

from simcases import PAPER

# Variant names as a config may give them (file names: no '/', no NUL), names that look
# like the suffixes included.
names = st.lists(st.one_of(st.text(st.characters(blacklist_characters="/\0"), min_size=1,
                                   max_size=12),
                           st.sampled_from(["a", "a_seed1", "a_seed1_rendered", "a_seed12",
                                            "seed", "_seed2"])),
                 min_size=1, max_size=5, unique=True)


@settings(max_examples=60, deadline=None)
@given(names, st.integers(1, 6), st.integers(0, 8), st.integers(0, 100),
       st.sampled_from(["rendered", "fast"]), st.booleans())
def test_every_variant_runs_on_the_same_seeds(variants, k, rendered_seeds, first, mode, twins):
    d = copy.deepcopy(PAPER)
    d["experiment"].update(seed=first, seeds=k, rendered_seeds=rendered_seeds)
    d["simulation"]["pose_mode"] = mode
    d["variants"] = [{"name": v} for v in variants]
    cfg = parse_config(d, "plan.toml")
    plan = plan_runs(cfg, twins=twins)
    assert len({p.run.name for p in plan}) == len(plan)
    assert [p.order for p in plan] == list(range(len(plan)))
    with_twins = twins and k > 1 and mode == "rendered"
    for v in variants:
        mine = [p for p in plan if p.variant == v]
        samples = [p for p in mine if p.sample]
        assert [p.run.seed for p in samples] == list(range(first, first + k))
        assert {p.run.simulation.pose_mode for p in samples} == {"fast" if with_twins else mode}
        shown = [p for p in mine if not p.sample]
        assert [p.run.seed for p in shown] == \
            (list(range(first, first + min(k, rendered_seeds))) if with_twins else [])
        assert all(p.run.simulation.pose_mode == "rendered" for p in shown)
        if k == 1:
            assert [p.run.name for p in mine] == [v]
        # nothing but the name, the seed and the pose mode differs from the variant's run
        base = next(r for r in cfg.runs() if r.name == v)
        for p in mine:
            assert p.run.controller == base.controller and p.run.perturbations == base.perturbations
            assert p.run.robots == base.robots and p.run.stages == base.stages
    # the longest runs first
    assert [p.sample for p in plan] == sorted(p.sample for p in plan)
