"""A Rerun recording of one run, written atomically to an ``.rrd`` file.

Entity paths: ``metrics/<name>`` for scalars (time series), ``scene/fluid/<name>`` for fields
shown as RGB images, ``scene/<name>`` for arrows, points and line strips in world metres.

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


class RerunLogger:
    """Writes one Rerun recording; the ``.rrd`` file appears only when :meth:`close` completes.

    Data is streamed to ``<path>.tmp`` (``run.rrd.tmp``) while the run goes on; ``close`` flushes
    it and renames it to ``path``, so a reader never sees a half-written recording under the final
    name. Usable as a context manager; leaving the ``with`` block closes it, on an exception too, so
    a failed run keeps what it recorded.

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
        self.tmp_path = self.path.with_suffix(".rrd.tmp")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = rr.RecordingStream(application_id, recording_id=recording_id or str(uuid.uuid4()))
        self._stream.save(self.tmp_path)
        self._series: set[str] = set()
        self._luts: dict[str, np.ndarray] = {}
        self._closed = False

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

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

    def lines(self, name: str, strips: list[np.ndarray], colors=None) -> None:
        """Log 2D polylines (e.g. a body's outline) under ``scene/<name>``: each strip [K, 2] in m."""
        self._stream.log(f"scene/{name}", rr.LineStrips2D([np.asarray(s, np.float32) for s in strips], colors=colors))

    def close(self) -> Path:
        """Flush the recording and move it to its final path; later calls do nothing.

        Returns:
            The path of the finished ``.rrd`` file.
        """
        if not self._closed:
            self._stream.flush()
            # Closes the file sink, which writes the footer; only then is the file complete.
            self._stream.disconnect()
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


def log_solver_frame(log: RerunLogger, sim, member: int = 0, image: str = "speed") -> None:
    """Log one frame of a simulation: the speed, vorticity (and smoke density) fields, the jets
    and, if there is one, the body (outline, velocity, pressure force and torque).

    Overlays are drawn in the pixel frame of the field images (x right in cells, row 0 at the
    top), under ``fluid/<image>/...``, so the viewer stacks them on the speed image.

    Args:
        log: An open logger (call ``set_step`` first).
        sim: A :class:`fluidrl.solver.BatchSolver` (read only).
        member: Which simulation of the batch.
        image: The field the overlays are drawn on.
    """
    b, dx, ny = member, sim.dx, sim.ny

    def pix(xy):
        xy = np.asarray(xy, float)
        return np.stack([xy[..., 0] / dx, ny - xy[..., 1] / dx], axis=-1)

    def pvec(v, scale):
        v = np.asarray(v, float)
        return np.stack([v[..., 0], -v[..., 1]], axis=-1) * (scale / dx)

    vel = sim.observed_velocity()[b]
    log.field("speed", np.hypot(vel[..., 0], vel[..., 1]), cmap="magma")
    log.field("vorticity", sim.vorticity()[b], cmap="RdBu_r")
    if sim.flow.density:
        log.field("density", sim.density[b], cmap="gray", vmin=0.0, vmax=1.0)
    if sim.flow.jets:
        origins, dirs = sim.jet_geometry()
        log.arrows(f"fluid/{image}/jets", pix(origins[b]), pvec(dirs[b], 0.5) * sim.jet_on[b][:, None],
                   colors=[230, 60, 40])
        log.scalar("jets/on", float(sim.jet_on[b].max()))
    if sim.liquid:
        _log_liquid(log, sim, b, image)
    log.scalar("solver/pressure_iterations", float(sim.pressure_iterations[b]))
    log.scalar("solver/kinetic_energy", float(sim.kinetic_energy[b]))
    if sim.flow.body is None:
        return
    centre = sim.body_position[b]
    log.lines(f"fluid/{image}/body/outline", [pix(sim.body_outline()[b])], colors=[80, 200, 255])
    log.arrows(f"fluid/{image}/body/velocity", pix(centre)[None], pvec(sim.body_velocity[b], 0.2)[None],
               colors=[80, 255, 120])
    force = sim.body_force[b]
    weight = sim.flow.body.density_ratio * sim.flow.body.area * sim.config.gravity
    log.arrows(f"fluid/{image}/body/pressure_force", pix(centre)[None], pvec(force[:2] / weight, 0.5)[None],
               colors=[255, 220, 60])
    # torque: a tangential arrow at the top of the body, pointing the way it turns the body
    reach = sim.flow.body.bounding_radius
    top = centre + np.array([0.0, reach])
    log.arrows(f"fluid/{image}/body/torque", pix(top)[None],
               pvec(np.array([-force[2] / (weight * reach), 0.0]), 0.5)[None], colors=[255, 120, 220])
    log.scalar("body/x", float(centre[0]))
    log.scalar("body/y", float(centre[1]))
    log.scalar("body/angle", float(sim.body_angle[b]))
    log.scalar("body/force_x", float(force[0]))
    log.scalar("body/force_y", float(force[1]))
    log.scalar("body/torque", float(force[2]))
    for k, name in enumerate(sim.contact_targets):
        if sim.contact_touched[b, k]:
            log.scalar(f"body/contact/{name}", float(sim.contact_impulse[b, k]))


def _log_liquid(log: RerunLogger, sim, b: int, image: str) -> None:
    """The liquid's fraction field, its surface (the level set's zero contour) over the speed
    image, and its volume books."""
    import contourpy

    from fluidrl.solver.kernels import liquid as lk

    log.field("liquid_fraction", sim.liquid_fraction()[b], cmap="Blues", vmin=0.0, vmax=1.0)
    phi = np.asarray(sim.level_set[b], float)
    # contour coordinates are (column, row) of cell centres; pixels put row 0 at the top
    strips = [np.stack([line[:, 0] + 0.5, sim.ny - (line[:, 1] + 0.5)], axis=1)
              for line in contourpy.contour_generator(z=phi).lines(0.0) if len(line) > 1]
    if strips:
        log.lines(f"fluid/{image}/liquid_surface", strips, colors=[90, 170, 255])
    st = sim.liquid_stats[b]
    log.scalar("liquid/volume", float(st[lk.LS_VOLUME]))
    log.scalar("liquid/injected", float(st[lk.LS_INJECTED]))
    log.scalar("liquid/drained", float(st[lk.LS_DRAINED]))
    log.scalar("liquid/level_set_drift", float(st[lk.LS_CORRECTION]))
    if sim.flow.body is not None:
        log.scalar("liquid/push_only_pinned_cells", float(st[lk.LS_PINNED]))


def log_scene_frame(log: RerunLogger, scene, result, member: int = 0) -> None:
    """One frame of a scene: the solver frame, static solids, the scene's markers (targets, the
    pad to hit), each reward term per player (``reward/<player>/<term>``) and the step's events."""
    sim = scene.sim
    log_solver_frame(log, sim, member)
    dx, ny = sim.dx, sim.ny

    def pix(xy):
        xy = np.atleast_2d(np.asarray(xy, float))
        return np.stack([xy[:, 0] / dx, ny - xy[:, 1] / dx], axis=-1)

    boxes = [np.array([[o.x0, o.y0], [o.x1, o.y0], [o.x1, o.y1], [o.x0, o.y1], [o.x0, o.y0]])
             for o in sim.flow.obstacles if hasattr(o, "x0")]
    if boxes:
        log.lines("fluid/speed/obstacles", [pix(bx) for bx in boxes], colors=[170, 170, 170])
    for name, pts in scene.markers(member).items():
        log.points(f"fluid/speed/markers/{name}", pix(pts), radii=2.0, colors=[255, 220, 40])
    for term, values in result.terms.items():
        for k, player in enumerate(scene.agent_names):
            log.scalar(f"reward/{player}/{term}", float(values[member, k]))
    for name, values in result.events.items():
        if values[member]:
            log.scalar(f"events/{name}", 1.0)
