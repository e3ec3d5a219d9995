"""Checkpoints written atomically and read as data (torch's weights-only loader).

``policy.pt`` holds what ``fluidrl play`` needs: the policy's state (normalisers included) and its
meta record (network config, observation shapes, the scene and grid it was trained on).
``trainer.pt`` holds the rest of a run's state: the iteration, delta, the optimisers, the reward
normaliser, the action-noise generator and the history of logged scalars.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import torch

from fluidrl.atomic import atomic_write
from fluidrl.solver.config import ConfigError


def save_atomic(obj: Any, path: Path) -> None:
    """torch.save to ``path`` atomically (:func:`fluidrl.atomic.atomic_write`)."""
    with atomic_write(path, "wb") as f:
        torch.save(obj, f)


def load(path: Path, what: str) -> dict:
    """A checkpoint dict, loaded with ``weights_only=True``; ConfigError (one line) if it is not one."""
    if not path.is_file():
        raise ConfigError(f"{what}: no file {path}")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # a corrupt file or a pickle that is not plain data
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if isinstance(exc, pickle.UnpicklingError):
            # torch's own text here is advice about its weights_only default, not about the file
            first = "not a file of plain data that torch's weights-only loader reads"
        raise ConfigError(f"{what}: {path} is not a fluidrl checkpoint ({first[:160]})") from None
    if not isinstance(data, dict) or "meta" not in data:
        raise ConfigError(f"{what}: {path} is not a fluidrl checkpoint (no meta record)")
    return data


RESUME_KEYS = ("meta", "iteration", "delta", "policy", "value_opt", "ae_opt", "return_norm", "generator", "history")
"""What a run resumes from: the entries of ``trainer.pt`` that ``Trainer.restore`` reads
(``Trainer.state`` writes them and more; tests/test_corpus.py holds the two together)."""


def check_resume_state(data: dict, path: Path) -> None:
    """Refuse a checkpoint that lacks the training state a resumed run continues from (one line)."""
    missing = [key for key in RESUME_KEYS if key not in data]
    if missing:
        raise ConfigError(f"resume: {path} lacks the training state a run resumes from (no {', '.join(missing)}): not "
                          "a trainer.pt that fluidrl train wrote")


def check_meta(saved: dict, expected: dict, what: str) -> None:
    """Refuse a checkpoint whose network or observation differs from the config's (one line)."""
    for key, value in expected.items():
        if saved.get(key) != value:
            raise ConfigError(f"{what}: the checkpoint was made with {key}={saved.get(key)!r}, this config gives {value!r}")
