"""Reports of a set of runs: the error-norm table (Markdown + CSV), the figures, and each
run's log exported as CSV and Parquet next to it."""
from __future__ import annotations

from pathlib import Path

from mitotiani.report import export, figures, safety, seeds, seeds_table, table
from mitotiani.runner.log import RunData


class ReportError(ValueError):
    """Nothing to report on: no runs, or runs that logged no frame."""


def write_report(out_dir: str | Path, runs: list[RunData]) -> dict[str, Path]:
    """Write table.md, table.csv and the figures of `runs` into `out_dir`, and each run's
    <run>.csv and <run>.parquet beside its log; returns the paths (the logs' folder as
    "logs"). A run that logged no frame (its source ended at once) is left out."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not runs:
        raise ReportError("no runs to report on")
    empty = [r.name for r in runs if not len(r.t)]
    runs = [r for r in runs if len(r.t)]
    if not runs:
        raise ReportError(f"no frames were logged by run(s) {', '.join(empty)}: did the "
                          "camera source end at once?")
    rows = [table.error_row(r) for r in runs]
    perts = [p for p in (table.perturbation_row(r) for r in runs
                         if r.meta.get("perturbations")) if p is not None]
    converge_s = float(runs[0].meta.get("config", {}).get("converge_s", 0.0))
    variants = seeds.group(runs, rows)
    over_seeds = seeds.has_seeds(variants)
    paths = {"table_md": out / "table.md", "table_csv": out / "table.csv"}
    per_run = table.markdown(rows, perts, converge_s) + "\n" + \
        safety.markdown([safety.safety_row(r) for r in runs])
    paths["table_md"].write_text(seeds_table.markdown(variants) + "\n# Per run\n\n" + per_run
                                 if over_seeds else per_run)
    paths["table_csv"].write_text(table.csv_text(rows))
    if over_seeds:
        for key, name, text in (("table_seeds", seeds_table.SEEDS_CSV, seeds_table.seeds_csv),
                                ("table_paired", seeds_table.PAIRED_CSV, seeds_table.paired_csv),
                                ("table_twins", seeds_table.TWINS_CSV, seeds_table.twins_csv)):
            paths[key] = out / name
            paths[key].write_text(text(variants))
    # The figures show one run per variant (its rendered twin, else its first seed); the
    # error over time, every seed of each variant as a band.
    shown = seeds.showcase(variants)
    plain = [r for r in shown if not r.meta.get("perturbations")]
    perturbed = [r for r in shown if r.meta.get("perturbations")]
    paths["trajectories"] = figures.trajectories(plain or shown, out / "trajectories.png")
    if over_seeds:
        plain_variants = [v for v in variants if not v.perturbations and v.samples] or \
            [v for v in variants if v.samples]
        paths["error_norm"] = figures.error_bands(
            [(v.name, [s.run for s in v.samples]) for v in plain_variants],
            out / "error_norm.png")
    else:
        paths["error_norm"] = figures.error_over_time(plain or shown, out / "error_norm.png")
    perturbed_variants = [(v.name, [s.run for s in v.samples]) for v in variants
                          if v.perturbations and v.samples] if over_seeds else \
        [(r.name, [r]) for r in perturbed]
    if perturbed_variants:
        paths["perturbation"] = figures.perturbation(perturbed_variants,
                                                     out / "perturbation.png")
    for run in runs:
        if run.path is not None:
            paths["logs"] = export.export_run(run)["csv"].parent
    return paths
