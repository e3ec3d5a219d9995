"""Named arrays and attributes in one HDF5 file, written atomically.

Used for state dumps (a blown-up simulation), golden regression data and checkpoints of arrays.
A key with slashes (``"state/u_face"``) becomes a dataset inside groups; attributes go on the
file's root.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np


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
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            for name, array in arrays.items():
                f.create_dataset(name, data=np.asarray(array))
            for name, value in (attrs or {}).items():
                f.attrs[name] = value
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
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
