"""Drawing a simulation into a run recording: fields, jets, the liquid's surface and the body.

The recording is whatever logger the caller passes (a :class:`fluidrl.log.rerun_log.RerunLogger`
in this project), so the solver package imports nothing of ``fluidrl.log``. Entity names follow
the logger's conventions (``scene/fluid/<field>``, ``metrics/<group>/<name>``).
"""

from __future__ import annotations

import numpy as np


def log_solver_frame(log, sim, member: int = 0, image: str = "speed") -> None:
    """Log one frame of a simulation: the speed, vorticity (and smoke density) fields, the jets
    and, if there is one, the body (outline, velocity, pressure force and torque).

    Overlays are drawn in the pixel frame of the field images (x right in cells, row 0 at the
    top), under ``fluid/<image>/...``, so the viewer stacks them on the speed image.

    Args:
        log: An open :class:`fluidrl.log.rerun_log.RerunLogger` (call ``set_step`` first); anything
            with its ``field``, ``arrows``, ``lines`` and ``scalar`` methods will do.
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


def _log_liquid(log, sim, b: int, image: str) -> None:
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
