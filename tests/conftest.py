"""Shared test helpers: the installed executables, found beside the Python running the tests."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest


def installed_executable(name: str) -> str:
    """A console script of this environment (beside sys.executable first, then on PATH)."""
    beside = Path(sys.executable).parent / name
    found = str(beside) if beside.exists() else shutil.which(name)
    if found is None:
        pytest.fail(f"the {name} executable is not installed beside this Python nor on PATH")
    return found
