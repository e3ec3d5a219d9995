"""The files of a run directory: final results written atomically, one run at a time in a
directory, and what an interrupted or killed run leaves behind.

- :func:`atomic_write`, :func:`write_text_atomic`, :func:`write_json_atomic`: a results file appears complete under
  its final name or not at all (a temporary file in the same directory, renamed over it);
- :class:`RunDirLock`: an advisory lock (``flock``) held by the run writing into a directory, so a
  second run into it is refused; the kernel drops it when the process dies, kill -9 included;
- :func:`clean_stale_temporaries`: a killed run's ``*.tmp`` files, taken in hand by the next run
  that holds the lock: a recording's stream is kept as ``<name>.partial.rrd``, the rest removed;
- :class:`Interrupted`: raised by a run stopped by Ctrl-C once it has kept its partial results,
  with the one line that says what it kept.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import tempfile
from pathlib import Path
from collections.abc import Iterator
from typing import IO, Any

LOCK_NAME = ".fluidrl.lock"
"""The lock file of a run directory (it stays; only the lock on it matters)."""

PARTIAL = ".partial"
"""Inserted before the suffix of a file an unfinished run kept: ``play.rrd`` -> ``play.partial.rrd``."""


def partial_name(path: Path) -> Path:
    """``dir/play.rrd`` -> ``dir/play.partial.rrd``: the name of an unfinished run's file."""
    return path.with_name(f"{path.stem}{PARTIAL}{path.suffix}")


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file beside ``path`` for writing (``"w"`` text, ``"wb"`` bytes) and rename
    it over ``path`` when the block ends without an exception.

    A crash or a kill leaves the old file or none, never a truncated one, and a reader never sees
    a half-written file. The directory is created if missing.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        # mkstemp makes the file private (0600); a results file gets the usual mode
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, mode) as f:
            yield f
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` through :func:`atomic_write`."""
    with atomic_write(path) as f:
        f.write(text)
    return Path(path)


def write_json_atomic(path: str | os.PathLike, data: Any, **dumps: Any) -> Path:
    """:func:`write_text_atomic` of ``json.dumps(data, **dumps)`` (indent 2 unless given)."""
    dumps.setdefault("indent", 2)
    return write_text_atomic(path, json.dumps(data, **dumps))


class RunDirLock:
    """An exclusive, non-blocking ``flock`` on ``<directory>/.fluidrl.lock`` while a run writes there.

    Args:
        directory: The run directory (created if missing).

    Raises:
        BlockingIOError: Another live process holds the lock (:meth:`held_by_other` asks without
            taking it).
    """

    def __init__(self, directory: str | os.PathLike):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self._fd = os.open(self.directory / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self._fd)
            raise
        os.ftruncate(self._fd, 0)
        os.write(self._fd, f"{os.getpid()}\n".encode())

    def release(self) -> None:
        if self._fd >= 0:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> RunDirLock:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.release()

    @staticmethod
    def held_by_other(directory: str | os.PathLike) -> int | None:
        """The pid written by the live process that holds the directory's lock, or None (also when
        there is no directory or no lock file). Takes nothing: the lock is tried and dropped."""
        path = Path(directory) / LOCK_NAME
        try:
            fd = os.open(path, os.O_RDONLY)
        except OSError:
            return None
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            text = path.read_text().strip()
            return int(text) if text.isdigit() else -1
        finally:
            os.close(fd)
        return None


def clean_stale_temporaries(directory: str | os.PathLike) -> list[str]:
    """Take in hand the temporary files a killed run left in ``directory`` (not its subfolders'
    contents, except ``episodes/``); call only while holding its :class:`RunDirLock`.

    A recording's stream (``x.rrd.tmp``: every message logged before the kill, without the
    footer) becomes ``x.partial.rrd``; any other ``*.tmp`` or ``*.tmp.mp4`` (half of an atomic
    write) is removed.

    Returns:
        One line per file, ``"a -> b"`` or ``"a removed"``, for the run to report.
    """
    directory = Path(directory)
    done = []
    for folder in (directory, directory / "episodes"):
        if not folder.is_dir():
            continue
        # pathlib's * matches names starting with a dot (the atomic writers' temporaries) too;
        # a video is encoded under x.tmp.mp4, whose suffix tells the encoder its container
        for tmp in sorted({*folder.glob("*.tmp"), *folder.glob("*.tmp.mp4")}):
            if tmp.name.endswith(".rrd.tmp") and not tmp.name.startswith("."):
                target = partial_name(tmp.with_suffix(""))
                os.replace(tmp, target)
                done.append(f"{tmp.name} -> {target.name}")
            else:
                tmp.unlink(missing_ok=True)
                done.append(f"{tmp.name} removed")
    return done


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run after it kept its partial results; ``str()`` is one line saying what."""
