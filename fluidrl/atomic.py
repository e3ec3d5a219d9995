"""Files that appear complete under their final name or not at all: the one atomic writer of the
code base. It imports nothing of fluidrl, so every layer (the solver's blow-up dump included) may
use it.

A file is written under a temporary name beside its target and renamed over the target once
complete (an atomic rename on one file system), so a crash or a kill leaves the old file or none,
never a truncated one, and a reader never sees a half-written file. The temporary name is
``.<name>.<random>.tmp``, or ``.<name>.<random>.tmp<suffix>`` for a writer that picks its format
from the suffix (a PNG figure, an MP4 video): a hidden name that
:func:`fluidrl.log.files.clean_stale_temporaries` removes when a killed run left it.

A stream that grows while a run goes on (a Rerun recording, an HDF5 file of sampled fields) is
written under :func:`stream_name` instead, a visible name, because a killed run's stream is worth
keeping as a partial result.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

TMP = ".tmp"
"""What every temporary name ends with (before the kept suffix, if any)."""


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, keep_suffix: bool = False) -> Iterator[Path]:
    """Yield a fresh temporary path beside ``path`` to write to; rename it over ``path`` when the
    block ends without an exception, remove it otherwise. The directory is created if missing.

    Args:
        path: The target file (or symbolic link).
        keep_suffix: End the temporary name with ``path``'s suffix, for writers that choose their
            format by it (matplotlib's ``savefig``, imageio's ffmpeg).

    Yields:
        The temporary path: an empty file with the usual permissions (a writer may replace it,
        e.g. with a symbolic link).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=TMP + (path.suffix if keep_suffix else ""))
    try:
        # mkstemp makes the file private (0600); a results file gets the usual mode
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        os.close(fd)
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file beside ``path`` (``"w"`` text, ``"wb"`` bytes) and rename it over
    ``path`` when the block ends without an exception (:func:`atomic_path`)."""
    with atomic_path(path) as tmp, open(tmp, mode) as f:
        yield f


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` through :func:`atomic_write`."""
    with atomic_write(path) as f:
        f.write(text)
    return Path(path)


def write_json_atomic(path: str | os.PathLike, data: Any, **dumps: Any) -> Path:
    """:func:`write_text_atomic` of ``json.dumps(data, **dumps)`` (indent 2 unless given)."""
    dumps.setdefault("indent", 2)
    return write_text_atomic(path, json.dumps(data, **dumps))


def stream_name(path: str | os.PathLike) -> Path:
    """The name a growing stream is written under until it is complete: ``<name>.tmp``
    (``train.rrd.tmp``), renamed to ``path`` when it closes."""
    path = Path(path)
    return path.with_name(path.name + TMP)
