"""One result record per run, the same fields for ``fluidrl train``, ``play``, ``bench`` and each
job of ``fluidrl sweep``: ``result.json`` in the run directory, written atomically when the run
ends (finished or not). Summaries across runs (``fluidrl.sweep``) read this file alone.

Fields (``RunResult``):
    schema: ``"fluidrl.result/1"``.
    command: train | play | bench.
    status: finished | failed (an exception: its one line in ``error``) | diverged (numerical
        blow-up, a non-finite KL or parameter) | refused (the job's config was refused before it
        started: an adaptive sweeper's trial) | interrupted (Ctrl-C).
    run_dir: The directory.
    overrides: The job's Hydra overrides, as given (sweep jobs: the swept values included).
    config: The composed job config, resolved (Hydra's own node left out).
    metrics: Task metrics, ``name -> [mean, low, high]`` (95 %), empty where the run has none.
    objective: The number a sweep ranks by (train: the last evaluation's mean return on the
        scene's common reward), NaN where there is none.
    error: One line; empty when finished.
    wall_s, started, ended: Wall time and ISO-8601 UTC times.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from fluidrl.atomic import write_json_atomic

RESULT_FILE = "result.json"
SCHEMA = "fluidrl.result/1"
STATUSES = ("finished", "failed", "diverged", "refused", "interrupted")


@dataclass
class RunResult:
    command: str
    status: str
    run_dir: str
    overrides: list[str] = field(default_factory=list)
    config: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, list[float]] = field(default_factory=dict)
    objective: float = math.nan
    error: str = ""
    wall_s: float = 0.0
    started: str = ""
    ended: str = ""
    schema: str = SCHEMA

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")


def write_result(result: RunResult) -> Path:
    """Write ``<run_dir>/result.json`` atomically (NaN as null, so any JSON reader takes it)."""
    data = asdict(result)
    data["objective"] = None if not math.isfinite(result.objective) else result.objective
    return write_json_atomic(Path(result.run_dir) / RESULT_FILE, data)


def read_result(run_dir: str | Path) -> RunResult | None:
    """The result of a run directory, or None where it has none (a run still going or killed) or
    its ``result.json`` is not a result record of this schema (cut short or edited by hand: the
    file is written atomically, so a run never leaves one half-written)."""
    path = Path(run_dir) / RESULT_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
        if not isinstance(data, dict) or data.get("schema") != SCHEMA:
            return None
        data["objective"] = math.nan if data.get("objective") is None else float(data["objective"])
        return RunResult(**data)
    except (ValueError, TypeError):   # not JSON (JSONDecodeError, UnicodeDecodeError), other fields or values
        return None
