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


def check_meta(saved: dict, expected: dict, what: str) -> None:
    """Refuse a checkpoint whose network or observation differs from the config's (one line)."""
    for key, value in expected.items():
        if saved.get(key) != value:
            raise ConfigError(f"{what}: the checkpoint was made with {key}={saved.get(key)!r}, this config gives {value!r}")
