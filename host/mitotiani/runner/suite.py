"""Run every run of a config (through an executor: in this process, on local processes or
a Dask cluster, runner.executor), then write the results folder. Each variant runs on every
seed of the config (experiment.seeds, the same seeds for every variant); in simulation with
rendered frames and several seeds, every seed runs in fast pose mode for the statistics and
the first `rendered_seeds` also rendered, for the video, the trajectories and the check
that rendered agrees with its fast twin (plan_runs).

  results/
    config.toml, versions.json      the inputs, to repeat the job
    logs/<run>.bin|.meta.json|.events.jsonl   written as the run goes (runner.log)
    logs/<run>.csv|.parquet         the same log exported by the report
    table.md, table.csv             error norms (report.table)
    trajectories.png, error_norm.png, perturbation.png
    video.mp4                       ~10 s of one run, desired and measured positions drawn
"""
from __future__ import annotations

import dataclasses
import json
import logging
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from collections.abc import Callable

import numpy as np

from mitotiani.report import write_report
from mitotiani.report.video import AnnotatedVideo, topdown_video
from mitotiani.runner.config import ExperimentConfig, config_to_dict
from mitotiani.runner.executor import Executor, InProcess
from mitotiani.runner.experiment import Experiment, FrameSource, LiveHook, Observer, RunResult
from mitotiani.runner.log import RunLog, read_run, versions
from mitotiani.runner.progress import Progress
from mitotiani.runner.runs_bar import RunsBar
from mitotiani.runner.starts import random_starts

# The operator hears of notable events through logging; the events file has them all.
_events = logging.getLogger("mitotiani.events")
VIDEO_SECONDS = 10.0
# Events worth telling the operator while the run goes on (the log has every event).
NOTABLE = {"marker_lost", "marker_found", "link_lost", "link_reconnecting", "link_failed",
           "interrupted", "source_ended"}


@dataclass
class Session:
    """What a run needs from the world it drives (real or simulated)."""
    source: FrameSource
    observe: Observer
    links: Any                                   # mitotiani.links.fleet.LinkManager
    lockstep: bool
    mode: dict[str, Any]                         # recorded in the meta: real/sim, backend...
    after_stop: Callable[[], None] | None = None
    # floor points (n, 2) at height z -> pixels (n, 2); None when frames are not images
    project: Callable[[np.ndarray, float], np.ndarray] | None = None
    close: Callable[[], None] = lambda: None
    sim: Any = None                              # simulation: the world (true state), for tests
    time_origin: float | None = None             # source time of t = 0 (None: first frame)
    events: Callable[[], list[dict]] | None = None   # the world's own events (contacts), drained per frame


# open_session(run config, start poses) -> Session, connected and ready to run
SessionFactory = Callable[[ExperimentConfig, np.ndarray], Session]


@dataclass
class SuiteResult:
    out: Path
    results: list[RunResult] = field(default_factory=list)
    outputs: dict[str, Path] = field(default_factory=dict)


def run_meta(run: ExperimentConfig, starts: np.ndarray, mode: dict[str, Any],
             tags: dict[str, Any] | None = None) -> dict[str, Any]:
    """What a run's meta records; `tags` (a PlannedRun's variant and sample) come first
    so that the report can group the runs of a job."""
    return {**(tags or {}), "run": run.name, "robots": [r.name for r in run.robots],
            "seed": run.seed, "config": config_to_dict(run), "mode": mode,
            "starts": starts.tolist(),
            "perturbations": [{"agent": p.agent, "t0": p.t0, "t1": p.t1,
                               "reference": list(p.reference)} for p in run.perturbations],
            "versions": versions()}


@dataclass(frozen=True)
class PlannedRun:
    """One run of a job: a variant on one seed."""
    run: ExperimentConfig          # named for its files, its seed and pose mode set
    variant: str
    sample: bool                   # one of the runs the statistics over seeds are made of
    order: int = 0                 # its place in the job (the report's order on a rebuild)

    @property
    def tags(self) -> dict[str, Any]:
        return {"variant": self.variant, "sample": self.sample, "order": self.order}


def plan_runs(cfg: ExperimentConfig, *, twins: bool = False) -> list[PlannedRun]:
    """Every variant on every seed of cfg; one seed keeps the variant's own name, several
    are named <variant>_seed<S>. `twins` (simulation): with rendered frames and several
    seeds the statistics' runs go in fast pose mode, and the first rendered_seeds seeds
    also run rendered as <variant>_seed<S>_rendered. Rendered runs come first: the
    longest runs start first on a pool."""
    seeds = cfg.seed_list
    rendered = twins and len(seeds) > 1 and cfg.simulation.pose_mode == "rendered"
    shown, samples = [], []
    for variant in cfg.runs():
        for seed in seeds:
            name = variant.name if len(seeds) == 1 else f"{variant.name}_seed{seed}"
            samples.append(PlannedRun(_on_seed(variant, name, seed, "fast" if rendered else None),
                                      variant.name, True))
        if rendered:
            shown += [PlannedRun(_on_seed(variant, f"{variant.name}_seed{seed}_rendered", seed,
                                          None), variant.name, False)
                      for seed in seeds[:cfg.experiment.rendered_seeds]]
    # Names stay unique: variant names are, and "_seed<digits>[_rendered]" splits at its
    # last "_seed".
    return [dataclasses.replace(p, order=k) for k, p in enumerate(shown + samples)]


def _on_seed(run: ExperimentConfig, name: str, seed: int,
             pose_mode: str | None) -> ExperimentConfig:
    sim = run.simulation if pose_mode is None else \
        dataclasses.replace(run.simulation, pose_mode=pose_mode)
    return dataclasses.replace(run, experiment=dataclasses.replace(run.experiment, name=name,
                                                                   seed=seed), simulation=sim)


class _VideoHook:
    """Records the camera view of the first VIDEO_SECONDS of a run."""

    def __init__(self, path: Path, run: ExperimentConfig, project):
        self.path, self.run, self.project = path, run, project
        self.video: AnnotatedVideo | None = None
        self.height = float(np.mean([r.description.geometry.height_m for r in run.robots]))

    def __call__(self, t: float, observation: Any, desired: np.ndarray, measured: np.ndarray):
        image = getattr(observation, "image", None)      # a camera Frame; fast mode: poses
        if image is None:
            return
        if self.video is None:
            h, w = image.shape[:2]
            self.video = AnnotatedVideo(self.path, self.run.camera.fps, (w, h), VIDEO_SECONDS)
        if not self.video.full:
            self.video.add(image, t, self.project(desired, self.height),
                           self.project(measured, self.height), [r.name for r in self.run.robots])

    def close(self) -> bool:
        if self.video is None:
            return False
        self.video.close()
        return True


class _Teller:
    """Prints notable events on stderr; a link coming back only after it was lost."""

    def __init__(self):
        self.lost: set[str] = set()

    def __call__(self, event: dict) -> None:
        kind, robot = event["kind"], event.get("robot")
        if kind == "link_lost":
            self.lost.add(robot)
        back = kind == "link_ready" and robot in self.lost
        if kind in NOTABLE or back:
            self.lost.discard(robot if back else None)
            who = f" {robot}" if robot else ""
            _events.warning("\n  t = %.2f s%s: %s %s", event["t"], who, kind,
                            event.get("detail") or "")


def run_one(run: ExperimentConfig, open_session: SessionFactory, log_dir: Path, *,
            video: Path | None = None, show_progress: bool = True,
            label: str = "", live: LiveHook | None = None,
            tags: dict[str, Any] | None = None) -> RunResult:
    starts = random_starts(run)
    session = open_session(run, starts)
    hook = _VideoHook(video, run, session.project) if video and session.project else None
    progress = Progress(run.duration_s, label or run.name, enabled=show_progress)
    try:
        with RunLog(log_dir, run.name) as log:
            log.write_meta(run_meta(run, starts, session.mode, tags))
            exp = Experiment(run, session.source, session.observe, session.links, log,
                             on_frame=hook, progress=progress.update,
                             on_event=_Teller() if show_progress else None,
                             after_stop=session.after_stop, lockstep=session.lockstep,
                             time_origin=session.time_origin, live=live,
                             world_events=session.events)
            result = exp.run()
    finally:
        progress.close()
        if hook is not None and not hook.close():
            hook = None
        session.close()
    if video is not None and hook is None:
        topdown_video(read_run(log_dir, run.name), video, VIDEO_SECONDS)
    return result


@dataclass(frozen=True)
class RunTask:
    """One run as an executor ships it: everything in it pickles (the session factory is
    a module-level function of the simulator plugin)."""
    run: ExperimentConfig
    open_session: SessionFactory
    log_dir: Path
    video: Path | None = None
    show_progress: bool = True
    label: str = ""
    live: LiveHook | None = None                 # in-process runs only (it holds a server)
    tags: dict[str, Any] | None = None           # PlannedRun.tags, into the meta


def perform_run(task: RunTask) -> RunResult:
    return run_one(task.run, task.open_session, task.log_dir, video=task.video,
                   show_progress=task.show_progress, label=task.label, live=task.live,
                   tags=task.tags)


def _report_partial(out: Path, log_dir: Path, names: list[str]) -> None:
    runs = []
    for name in names:
        try:
            runs.append(read_run(log_dir, name))
        except (OSError, ValueError):
            continue
    runs = [r for r in runs if len(r.t)]
    if runs:
        write_report(out, runs)


def _video_run(plan: list[PlannedRun], wanted: str | None) -> str:
    """The run the video shows: `wanted` by run name, else the first run (rendered ones
    come first) of the variant `wanted`, else of the first variant."""
    if wanted is not None and any(p.run.name == wanted for p in plan):
        return wanted
    variant = wanted if any(p.variant == wanted for p in plan) else plan[0].variant
    mine = [p for p in plan if p.variant == variant]
    return next((p for p in mine if not p.sample), mine[0]).run.name


def run_suite(cfg: ExperimentConfig, open_session: SessionFactory, out: str | Path, *,
              config_text: str | None = None, show_progress: bool = True,
              video_run: str | None = None, executor: Executor | None = None,
              live: LiveHook | None = None, twins: bool = False) -> SuiteResult:
    """Run every variant of `cfg` on every seed (plan_runs; `twins` for simulation) on
    `executor` (default: one after the other in this process), then write the report; the
    video shows `video_run` (a variant or run name; default: the first variant, its first
    rendered run). The first run that fails stops the job with its exception. `live` (the
    operator's page) watches every run, so its runs go one at a time in this process."""
    out = Path(out)
    log_dir = out / "logs"
    log_dir.mkdir(parents=True, exist_ok=True)
    if config_text is not None:
        (out / "config.toml").write_text(config_text)
    elif cfg.source and Path(cfg.source).is_file():
        shutil.copyfile(cfg.source, out / "config.toml")
    (out / "versions.json").write_text(json.dumps(versions(), indent=2) + "\n")
    plan = plan_runs(cfg, twins=twins)
    runs = [p.run for p in plan]
    video = _video_run(plan, video_run)
    executor = InProcess() if executor is None or live is not None else executor
    # Several runs in flight: one line per finished run instead of per-frame bars.
    per_frame = show_progress and not executor.parallel
    tasks = [RunTask(p.run, open_session, log_dir, out / "video.mp4" if p.run.name == video
                     else None, per_frame, f"[{k + 1}/{len(runs)}] {p.run.name}", live, p.tags)
             for k, p in enumerate(plan)]
    bar = RunsBar(len(tasks), enabled=show_progress and executor.parallel)
    results: list[RunResult | None] = [None] * len(tasks)
    try:
        for outcome in executor.outcomes(perform_run, tasks):
            if outcome.error is not None:
                raise outcome.error
            result = results[outcome.index] = outcome.value
            bar.finished(f"{tasks[outcome.index].label}: {result.frames} frames, "
                         f"{result.t_end:.1f} s")
    except KeyboardInterrupt:
        # Ctrl-C: the robots are stopped and the logs complete; report what did run.
        # In this process the runs went in order, so the one under way is the first
        # without a result; on several processes any run may have started.
        under_way = len(runs) if executor.parallel else \
            next((k for k, r in enumerate(results) if r is None), len(runs) - 1) + 1
        _report_partial(out, log_dir, [run.name for run in runs[:under_way]])
        raise
    finally:
        bar.close()
    suite = SuiteResult(out, results=list(results))
    suite.outputs = write_report(out, [read_run(log_dir, r.name) for r in runs])
    if (out / "video.mp4").is_file():
        suite.outputs["video"] = out / "video.mp4"
    return suite
