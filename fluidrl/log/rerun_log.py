"""A Rerun recording of one run, written atomically to an ``.rrd`` file.

Entity paths: ``metrics/<name>`` for scalars (time series), ``scene/fluid/<name>`` for fields
shown as RGB images, ``scene/<name>`` for arrows, points and line strips in world metres and for
markdown texts.

Coordinates: fields come in solver layout, ``values[j, i]`` with row ``j = 0`` at the bottom of
the domain (y up); images are flipped so that the top of the domain is the top of the picture.
Arrows, points and lines are in world metres as given (x right, y up), in their own 2D space.

Only the logger's own :class:`rerun.RecordingStream` is used, never Rerun's global recording, so
several loggers (one per run of a sweep, say) can coexist in one process.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Self

import numpy as np
import rerun as rr

from fluidrl.atomic import stream_name


class RerunLogger:
    """Writes one Rerun recording; the ``.rrd`` file appears only when :meth:`close` completes.

    Data is streamed to ``<path>.tmp`` (``run.rrd.tmp``) while the run goes on; ``close`` flushes
    it and renames it to ``path``, so a reader never sees a half-written recording under the final
    name. ``close(partial=True)`` keeps an unfinished run's recording as ``<name>.partial.rrd``
    instead, so a crash or a Ctrl-C never puts a truncated recording under the final name (nor
    over a finished one). Usable as a context manager; leaving the ``with`` block closes it, after
    an exception as a partial recording.

    Args:
        path: The final ``.rrd`` file; its directory is created if missing.
        application_id: Rerun's application id (the viewer groups recordings by it).
        recording_id: Rerun's recording id; a random one when None (give one for reproducible
            files, e.g. the run's name).

    Raises:
        ValueError: ``path`` does not end in ``.rrd``.
    """

    def __init__(self, path: str | os.PathLike, application_id: str = "fluidrl", *, recording_id: str | None = None):
        self.path = Path(path)
        if self.path.suffix != ".rrd":
            raise ValueError(f"RerunLogger path must end in .rrd, got {str(path)!r}")
        self.tmp_path = stream_name(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = rr.RecordingStream(application_id, recording_id=recording_id or str(uuid.uuid4()))
        self._stream.save(self.tmp_path)
        self._series: set[str] = set()
        self._luts: dict[str, np.ndarray] = {}
        self._closed = False

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: object, *exc_info: object) -> None:
        self.close(partial=exc_type is not None)

    def set_step(self, step: int, sim_time: float | None = None) -> None:
        """Set the time of what is logged next: timeline ``step`` and, if given, ``sim_time`` (s)."""
        self._stream.set_time("step", sequence=int(step))
        if sim_time is not None:
            self._stream.set_time("sim_time", duration=float(sim_time))

    def scalar(self, name: str, value: float) -> None:
        """Log one value of the time series ``metrics/<name>`` (e.g. ``name="train/kl"``)."""
        entity = f"metrics/{name}"
        if entity not in self._series:
            # Static series styling, once per series, so the plot legend shows the metric's name.
            self._stream.log(entity, rr.SeriesLines(names=name), static=True)
            self._series.add(entity)
        self._stream.log(entity, rr.Scalars(float(value)))

    def field(
        self,
        name: str,
        values: np.ndarray,
        cmap: str = "viridis",
        vmin: float | None = None,
        vmax: float | None = None,
    ) -> None:
        """Log a cell-centred scalar field as an RGB image under ``scene/fluid/<name>``.

        Args:
            name: Field name, e.g. ``"speed"`` or ``"density"``.
            values: Array [ny, nx], row 0 at the bottom of the domain (y up). NaN shows as black.
            cmap: A matplotlib colormap name.
            vmin: Value mapped to the low end of the colormap (default: the field's minimum).
            vmax: Value mapped to the high end (default: the field's maximum).

        Raises:
            ValueError: ``values`` is not two-dimensional.
        """
        values = np.asarray(values, dtype=np.float64)
        if values.ndim != 2:
            raise ValueError(f"field {name!r} must be a 2D array [ny, nx], got shape {values.shape}")
        finite = values[np.isfinite(values)]
        lo = float(vmin) if vmin is not None else (float(finite.min()) if finite.size else 0.0)
        hi = float(vmax) if vmax is not None else (float(finite.max()) if finite.size else 1.0)
        scale = 255.0 / (hi - lo) if hi > lo else 0.0
        with np.errstate(invalid="ignore"):
            index = np.clip((values - lo) * scale, 0.0, 255.0)
        index = np.where(np.isfinite(index), index, 0.0).astype(np.intp)
        rgb = self._lut(cmap)[index]
        rgb[~np.isfinite(values)] = 0
        # Solver row 0 is the bottom of the domain; image row 0 is the top of the picture.
        self._stream.log(f"scene/fluid/{name}", rr.Image(np.ascontiguousarray(rgb[::-1]), color_model="RGB"))

    def arrows(
        self,
        name: str,
        origins: np.ndarray,
        vectors: np.ndarray,
        colors: np.ndarray | None = None,
    ) -> None:
        """Log 2D arrows under ``scene/<name>``.

        Args:
            name: Entity name, e.g. ``"jets"``.
            origins: Array [N, 2], arrow tails in m (x right, y up).
            vectors: Array [N, 2], arrow vectors in m (a velocity times a display time, say).
            colors: Optional array [N, 3] or [N, 4] of uint8 RGB(A), or one colour for all.
        """
        self._stream.log(
            f"scene/{name}",
            rr.Arrows2D(origins=np.asarray(origins, np.float32), vectors=np.asarray(vectors, np.float32), colors=colors),
        )

    def points(self, name: str, positions: np.ndarray, radii: float | np.ndarray | None = None, colors=None) -> None:
        """Log 2D points under ``scene/<name>``: positions [N, 2] and radii in m."""
        self._stream.log(f"scene/{name}", rr.Points2D(np.asarray(positions, np.float32), radii=radii, colors=colors))

    def lines(self, name: str, strips: list[np.ndarray], colors=None, radii: float | None = None) -> None:
        """Log 2D polylines (e.g. a body's outline) under ``scene/<name>``: each strip [K, 2] in m,
        ``radii`` their half width in the same units (Rerun's default when None)."""
        self._stream.log(f"scene/{name}", rr.LineStrips2D([np.asarray(s, np.float32) for s in strips], colors=colors,
                                                          radii=radii))

    def text(self, name: str, text: str) -> None:
        """Log a markdown text under ``scene/<name>`` (shown as it stands at the viewer's time)."""
        self._stream.log(f"scene/{name}", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN))

    def mesh3d(self, name: str, vertices: np.ndarray | None, triangles: np.ndarray | None = None, colors=None,
               static: bool = False) -> None:
        """Log a triangle mesh under ``scene/<name>``: vertices [N, 3] in m, triangles [M, 3] indices,
        optional per-vertex colors [N, 3] uint8; ``static`` logs it once for every time. A field
        given as None is left as last logged (a moving mesh logs its triangles once, static, and
        then only its vertices: ~4x less per frame)."""
        fields = {"vertex_positions": None if vertices is None else np.asarray(vertices, np.float32),
                  "triangle_indices": None if triangles is None else np.asarray(triangles, np.uint32),
                  "vertex_colors": colors}
        self._stream.log(f"scene/{name}", rr.Mesh3D.from_fields(**{k: v for k, v in fields.items() if v is not None}),
                         static=static)

    def spheres(self, name: str, centres: np.ndarray, radii, colors=None) -> None:
        """Log solid spheres under ``scene/<name>``: centres [N, 3] and radii in m."""
        self._stream.log(f"scene/{name}", rr.Ellipsoids3D(centers=np.asarray(centres, np.float32),
                                                          radii=np.atleast_1d(np.asarray(radii, np.float32)),
                                                          colors=colors, fill_mode="solid"))

    def boxes3d(self, name: str, mins: np.ndarray, sizes: np.ndarray, colors=None) -> None:
        """Log axis-aligned boxes under ``scene/<name>``: corners [N, 3] and sizes [N, 3] in m."""
        self._stream.log(f"scene/{name}", rr.Boxes3D(mins=np.asarray(mins, np.float32),
                                                     sizes=np.asarray(sizes, np.float32), colors=colors))

    def points3d(self, name: str, positions: np.ndarray, radii=None, colors=None) -> None:
        """Log 3D points under ``scene/<name>``: positions [N, 3] and radii in m."""
        self._stream.log(f"scene/{name}", rr.Points3D(np.asarray(positions, np.float32), radii=radii, colors=colors))

    def close(self, partial: bool = False) -> Path:
        """Flush the recording and move it to its final path; later calls do nothing.

        Args:
            partial: The run did not finish: the file goes to ``<name>.partial.rrd``.

        Returns:
            The path of the ``.rrd`` file written.
        """
        if not self._closed:
            self._stream.flush()
            # Closes the file sink, which writes the footer; only then is the file complete.
            self._stream.disconnect()
            if partial:
                self.path = self.path.with_name(f"{self.path.stem}.partial{self.path.suffix}")
            os.replace(self.tmp_path, self.path)
            self._closed = True
        return self.path

    def _lut(self, cmap: str) -> np.ndarray:
        """The colormap as a [256, 3] uint8 table, built once per name."""
        if cmap not in self._luts:
            import matplotlib  # imported on first use: it is slow to import and only fields need it

            table = matplotlib.colormaps[cmap](np.linspace(0.0, 1.0, 256))[:, :3]
            self._luts[cmap] = np.round(table * 255.0).astype(np.uint8)
        return self._luts[cmap]
