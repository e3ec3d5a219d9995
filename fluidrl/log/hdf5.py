"""Named arrays and attributes in one HDF5 file, written atomically.

Used for state dumps (a blown-up simulation), golden regression data and checkpoints of arrays.
A key with slashes (``"state/u_face"``) becomes a dataset inside groups; attributes go on the
file's root.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from fluidrl.atomic import atomic_path, stream_name


def write_h5(path: str | os.PathLike, arrays: Mapping[str, np.ndarray], attrs: Mapping[str, Any] | None = None) -> Path:
    """Write arrays and attributes to ``path``, replacing it only once the file is complete.

    The file is written under a temporary name in the same directory and renamed over ``path``
    (an atomic rename on one file system), so a crash leaves the old file or none, never half of one.

    Args:
        path: Destination file; its directory is created if missing.
        arrays: Dataset name -> array (any shape and numeric dtype).
        attrs: Root attribute name -> value (number, string, bool or small numeric array).

    Returns:
        ``path`` as a Path.
    """
    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        for name, array in arrays.items():
            f.create_dataset(name, data=np.asarray(array))
        for name, value in (attrs or {}).items():
            f.attrs[name] = value
    return path


def read_h5(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read every dataset and the root attributes of an HDF5 file.

    Args:
        path: File written by :func:`write_h5` (or any HDF5 file).

    Returns:
        (arrays, attrs): dataset path (without the leading slash) -> array, and root attribute
        name -> value, numpy scalars turned into Python numbers.
    """
    arrays: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:

        def visit(name: str, obj: Any) -> None:
            if isinstance(obj, h5py.Dataset):
                arrays[name] = obj[()]

        f.visititems(visit)
        attrs = {name: value.item() if isinstance(value, np.generic) else value for name, value in f.attrs.items()}
    return arrays, attrs


class ArrayAppender:
    """One growing, chunked, gzip-compressed dataset in an HDF5 file (datasets of sampled fields).

    Rows are appended along axis 0 into ``<path>.tmp``; :meth:`close` renames it to ``path``, so a
    complete file appears only at the end and a crash leaves the temporary file, never a truncated
    file under the final name.

    Args:
        path: the final ``.h5`` file.
        name: the dataset's name.
        attrs: root attributes (the config that made the data, units).
    """

    def __init__(self, path: str | os.PathLike, name: str, attrs: Mapping[str, Any] | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = stream_name(self.path)
        self.name = name
        self._file = h5py.File(self.tmp, "w")
        for key, value in (attrs or {}).items():
            self._file.attrs[key] = value
        self._data: h5py.Dataset | None = None

    def append(self, rows: np.ndarray) -> None:
        rows = np.asarray(rows)
        if self._data is None:
            self._data = self._file.create_dataset(self.name, shape=(0, *rows.shape[1:]), maxshape=(None, *rows.shape[1:]),
                                                   dtype=rows.dtype, chunks=(min(64, max(1, len(rows))), *rows.shape[1:]),
                                                   compression="gzip", compression_opts=4, shuffle=True)
        n = self._data.shape[0]
        self._data.resize(n + len(rows), axis=0)
        self._data[n:] = rows

    def close(self, partial: bool = False) -> Path:
        """Close the file and move it to ``path`` (``<name>.partial.h5`` when ``partial``: the run
        did not finish); later calls do nothing. Returns the path written."""
        if self._file.id.valid:
            self._file.close()
            if partial:
                self.path = self.path.with_name(f"{self.path.stem}.partial{self.path.suffix}")
            os.replace(self.tmp, self.path)
        return self.path
