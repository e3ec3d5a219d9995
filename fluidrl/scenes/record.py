"""Drawing a scene into a run recording: the solver frame plus what the scene adds (static solids,
the task's markers, each reward term per player and the step's events).

``RerunLogger`` is re-exported here so that a caller recording scenes needs one import.
"""

from __future__ import annotations

import numpy as np

from fluidrl.log.rerun_log import RerunLogger
from fluidrl.solver.record import log_solver_frame

__all__ = ["RerunLogger", "log_scene_frame"]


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
