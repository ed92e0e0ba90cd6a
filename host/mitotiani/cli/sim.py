"""`mitotiani sim`: run an experiment config in the simulator (default: the paper's
experiments) and write the results folder: table, figures, video, logs, inputs."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mitotiani.cli._executor import add_executor_arguments, executor_from
from mitotiani.cli.live_options import add_live_arguments, live_page
from mitotiani.cli.main import CommandError
from mitotiani.cli.run import run_and_report
from mitotiani.runner.config import ConfigError, parse_config, read_toml


def register(subparsers) -> None:
    p = subparsers.add_parser("sim", help="run experiments in the simulator (default: the paper's)",
                              description=__doc__.splitlines()[0])
    p.add_argument("--config", type=Path, help="experiment TOML (default: the paper's set-up)")
    p.add_argument("--out", type=Path, default=Path("results"), help="results folder (default: results)")
    p.add_argument("--backend", choices=("sil", "pil"), help="firmware backend (default: from the config, sil)")
    p.add_argument("--fast", action="store_true",
                   help="fast pose mode: noisy true poses instead of rendered frames and the detector")
    p.add_argument("--duration", type=float, help="override experiment.duration_s [s]")
    p.add_argument("--seed", type=int, help="override experiment.seed (the first seed)")
    p.add_argument("--seeds", type=int, metavar="K",
                   help="override experiment.seeds: every variant on K seeds from --seed on")
    p.add_argument("--only", action="append", metavar="RUN", help="run only this variant (repeatable)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--force", action="store_true", help="replace the results already in --out")
    add_live_arguments(p, simulated=True)
    add_executor_arguments(p)
    p.set_defaults(func=run)


def apply_overrides(data: dict, args) -> dict:
    """The command-line overrides, applied to the TOML before it is parsed and checked."""
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    exp = data.setdefault("experiment", {})
    sim = data.setdefault("simulation", {})
    if args.backend:
        sim["backend"] = args.backend
    if args.fast:
        sim["pose_mode"] = "fast"
    if args.duration is not None:
        exp["duration_s"] = args.duration
    if args.seed is not None:
        exp["seed"] = args.seed
    if args.seeds is not None:
        exp["seeds"] = args.seeds
    if args.only:
        variants = data.get("variants") or []
        names = [v.get("name") for v in variants if isinstance(v, dict)]
        unknown = [o for o in args.only if o not in names]
        if unknown:
            raise CommandError(f"--only {unknown[0]}: no such run; runs are "
                               f"{', '.join(map(str, names)) or '(none: the config has no [[variants]])'}")
        data["variants"] = [v for v in variants if v.get("name") in args.only]
    return data


def run(args: argparse.Namespace) -> int:
    from mitotiani.runner.checks import check_config
    from mitotiani.runner.suite import plan_runs
    from mitotiani.simulator import load_simulator
    try:
        data, source, base = read_toml(args.config)
        cfg = parse_config(apply_overrides(data, args), source, base)
        check_config(cfg, simulated=True)
        plan = plan_runs(cfg, twins=True)
    except ConfigError as exc:
        raise CommandError(str(exc)) from exc
    simulator = load_simulator()
    config_text = args.config.read_text() if args.config else _bundled_text()
    print(f"mitotiani sim: {len(plan)} run(s) of {cfg.duration_s:g} s ({_plan_text(cfg, plan)}), "
          f"{cfg.n} robots, {cfg.simulation.backend} firmware -> {args.out}", file=sys.stderr)
    # The live page watches runs in this process, so it takes them one at a time.
    with live_page(args, runs=len(plan)) as live, \
            executor_from(args, len(plan), jobs=1 if live is not None else None) as executor:
        return run_and_report(cfg, simulator.open_session, args.out, quiet=args.quiet,
                              config_text=config_text, force=args.force, live=live,
                              executor=executor, twins=True)


def _plan_text(cfg, plan) -> str:
    """How the job's runs split: variants x seeds, in which pose mode."""
    modes = {"fast": "fast poses", "rendered": "rendered frames + detector"}
    samples = [p for p in plan if p.sample]
    text = (f"{len(cfg.runs())} variant(s) x {len(cfg.seed_list)} seed(s), "
            f"{modes[samples[0].run.simulation.pose_mode]}")
    shown = len(plan) - len(samples)
    return text + (f"; {shown} of them also rendered" if shown else "")


def _bundled_text() -> str:
    from importlib import resources
    return (resources.files("mitotiani.data") / "paper.toml").read_text()
