"""The JSON record of a resolved config that is written beside every run's log; the report
reads its flat keys (converge_s, workspace_m) and the stage settings (stages)."""
from __future__ import annotations

import dataclasses
from typing import Any

from mitotiani.config.experiment import ExperimentConfig
from mitotiani.keys import fingerprint


def config_to_dict(cfg: ExperimentConfig) -> dict[str, Any]:
    sections = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)
                if f.name not in ("experiment", "stages", "workspace", "robots", "source")}
    return {
        "name": cfg.name, "duration_s": cfg.duration_s, "seed": cfg.seed,
        "converge_s": cfg.converge_s, "stages": _plain(cfg.stages),
        "workspace_m": cfg.workspace_m,
        "start_margin_m": cfg.start_margin_m,
        "robots": [{"name": r.name, "port": r.port, "marker_id": r.marker_id,
                    "description": r.description.name,
                    "description_source": r.description.source,
                    # which key signed its frames, never the key: its name and fingerprint
                    "key": None if r.key is None else {"name": r.key.given,
                                                       "fingerprint": fingerprint(r.key.load())}}
                   for r in cfg.robots],
        **{k: _plain(v) for k, v in sections.items()},
        "source": cfg.source,
    }


def _plain(value: Any) -> Any:
    return dataclasses.asdict(value) if dataclasses.is_dataclass(value) else \
        [_plain(v) for v in value] if isinstance(value, tuple) else value
