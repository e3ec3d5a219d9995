"""The files of a run directory: one run at a time in a directory, and what an interrupted or
killed run leaves behind (results themselves are written through :mod:`fluidrl.atomic`).

- :class:`RunDirLock`: an advisory lock (``flock``) held by the run writing into a directory, so a
  second run into it is refused; the kernel drops it when the process dies, kill -9 included;
- :func:`clean_stale_temporaries`: a killed run's ``*.tmp`` files, taken in hand by the next run
  that holds the lock: a recording's stream is kept as ``<name>.partial.rrd``, the rest removed;
- :class:`Interrupted`: raised by a run stopped by Ctrl-C once it has kept its partial results,
  with the one line that says what it kept.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from fluidrl.atomic import TMP

LOCK_NAME = ".fluidrl.lock"
"""The lock file of a run directory (it stays; only the lock on it matters)."""

PARTIAL = ".partial"
"""Inserted before the suffix of a file an unfinished run kept: ``play.rrd`` -> ``play.partial.rrd``."""


def partial_name(path: Path) -> Path:
    """``dir/play.rrd`` -> ``dir/play.partial.rrd``: the name of an unfinished run's file."""
    return path.with_name(f"{path.stem}{PARTIAL}{path.suffix}")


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
    footer) becomes ``x.partial.rrd``; any other temporary (``*.tmp``, or ``*.tmp.<suffix>``: half
    of an atomic write, :mod:`fluidrl.atomic`) is removed.

    Returns:
        One line per file, ``"a -> b"`` or ``"a removed"``, for the run to report.
    """
    directory = Path(directory)
    done = []
    for folder in (directory, directory / "episodes"):
        if not folder.is_dir():
            continue
        # pathlib's * matches names starting with a dot (the atomic writer's temporaries) too;
        # a figure or a video keeps its suffix after .tmp, which tells the encoder its format
        for tmp in sorted({*folder.glob(f"*{TMP}"), *folder.glob(f"*{TMP}.*")}):
            if tmp.name.endswith(f".rrd{TMP}") and not tmp.name.startswith("."):
                target = partial_name(tmp.with_suffix(""))
                os.replace(tmp, target)
                done.append(f"{tmp.name} -> {target.name}")
            else:
                tmp.unlink(missing_ok=True)
                done.append(f"{tmp.name} removed")
    return done


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run after it kept its partial results; ``str()`` is one line saying what."""
