"""Drawing a scene into a run recording: what the scene's class draws (``SceneBase.draw``: a 2D
scene's solver frame, static solids and markers; the shallow-water scene in 3D), then each reward
term per player and the step's events.

``RerunLogger`` is re-exported here so that a caller recording scenes needs one import.
"""

from __future__ import annotations

import numpy as np

from fluidrl.log.rerun_log import RerunLogger
from fluidrl.scenes.render import STATE_COLOURS
from fluidrl.solver.record import log_solver_frame

__all__ = ["RerunLogger", "caption_markdown", "log_flow_frame", "log_scene_frame", "log_shallow_frame"]


def log_scene_frame(log: RerunLogger, scene, result, member: int = 0) -> None:
    """One frame of any scene: what it draws (``scene.draw``), each reward term per player
    (``reward/<player>/<term>``) and the step's events (``events/<name>``)."""
    scene.draw(log, member)
    for term, values in result.terms.items():
        for k, player in enumerate(scene.agent_names):
            log.scalar(f"reward/{player}/{term}", float(values[member, k]))
    for name, values in result.events.items():
        if values[member]:
            log.scalar(f"events/{name}", 1.0)


def log_flow_frame(log: RerunLogger, scene, member: int = 0) -> None:
    """A 2D scene's state: the solver frame, the static solids, the scene's markers (targets,
    the pad to hit), its lit solids (a pad just hit, outlined in its state's colour) and its
    caption (the music sheet, markdown text under ``scene/caption``)."""
    sim = scene.sim
    log_solver_frame(log, sim, member)
    dx, ny = sim.dx, sim.ny

    def pix(xy):
        xy = np.atleast_2d(np.asarray(xy, float))
        return np.stack([xy[:, 0] / dx, ny - xy[:, 1] / dx], axis=-1)

    boxes = {o.name: np.array([[o.x0, o.y0], [o.x1, o.y0], [o.x1, o.y1], [o.x0, o.y1], [o.x0, o.y0]])
             for o in sim.flow.obstacles if hasattr(o, "x0")}
    if boxes:
        log.lines("fluid/speed/obstacles", [pix(bx) for bx in boxes.values()], colors=[170, 170, 170])
    for name, pts in scene.markers(member).items():
        log.points(f"fluid/speed/markers/{name}", pix(pts), radii=2.0, colors=[STATE_COLOURS["current"]])
    words = scene.caption(member)
    if words:
        # a scene with a caption (music) logs its lit solids on every frame, lit or not, so that an
        # empty entity puts out the last frame's light; the other scenes light none
        lit = [(pix(boxes[name]), STATE_COLOURS[state]) for name, state in scene.lit_solids(member).items()]
        log.lines("fluid/speed/lit", [strip for strip, _ in lit], colors=[c for _, c in lit], radii=1.0)
        log.text("caption", caption_markdown(words))


def caption_markdown(words: list[tuple[str, str]]) -> str:
    """A scene's caption as markdown: the current word bold in brackets, a good one ticked, a bad
    one struck through."""
    marked = {"current": "**[{}]**", "good": "{}✓", "bad": "~~{}~~"}
    return " ".join(marked.get(state, "{}").format(w) for w, state in words)


def _grid_triangles(ny: int, nx: int) -> np.ndarray:
    """(2 (ny - 1)(nx - 1), 3) triangles of a regular (ny, nx) vertex grid, row-major."""
    k = np.arange(ny * nx).reshape(ny, nx)
    a, b, c, d = k[:-1, :-1].ravel(), k[:-1, 1:].ravel(), k[1:, :-1].ravel(), k[1:, 1:].ravel()
    return np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])


def log_shallow_frame(log: RerunLogger, scene, member: int = 0) -> None:
    """The shallow-water scene's state in 3D (x along, y across, z up, m): the terrain (once,
    static) and the water surface as meshes over the cell centres, the ball as a sphere, the
    source regions as boxes on the left wall whose height is the imposed depth, the target as a
    point, and the solver's sub-steps of the last env step."""
    sim = scene.sim
    x, y = sim.geometry.cell_centres()
    X, Y = np.meshgrid(x, y)
    tris = _grid_triangles(sim.ny, sim.nx)
    if not getattr(log, "_shallow_terrain", False):
        bed = np.stack([X.ravel(), Y.ravel(), sim.bed.ravel()], 1)
        log.mesh3d("shallow/terrain", bed, tris, colors=np.tile([150, 120, 80], (bed.shape[0], 1)).astype(np.uint8),
                   static=True)
        log.mesh3d("shallow/water", None, tris, static=True)
        log._shallow_terrain = True
    h = sim.depth[member]
    wet = h > 1e-4
    # dry cells sit just under the terrain so the surface mesh shows only water
    z = np.where(wet, sim.surface[member], sim.bed - 1e-3)
    surface = np.stack([X.ravel(), Y.ravel(), z.ravel()], 1)
    shade = np.clip(h.ravel() / max(scene.config.source_max, 1e-9), 0.0, 1.0)
    colors = np.stack([40 + 0 * shade, 90 + 80 * (1 - shade), 160 + 95 * shade], 1).astype(np.uint8)
    log.mesh3d("shallow/water", surface, colors=colors)
    log.spheres("shallow/ball", scene.ball_state[member:member + 1, :3], scene.config.ball.radius,
                colors=[220, 40, 40])
    K = scene.config.sources
    dy = scene.height / K
    depth = sim.source_depth[member, :K]
    mins = np.stack([np.zeros(K), np.arange(K) * dy, np.zeros(K)], 1)
    sizes = np.stack([np.full(K, 0.03), np.full(K, dy), depth], 1)
    log.boxes3d("shallow/sources", mins, sizes, colors=[220, 60, 60])
    log.points3d("shallow/target", scene.target[member:member + 1], radii=0.04, colors=[40, 200, 60])
    log.scalar("shallow/substeps", float(scene.substeps[member]))
