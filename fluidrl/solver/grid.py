"""Static geometry on the MAC grid: signed distances and face-area weights (Batty et al. 2007).

A face's weight is the fraction of its length outside every solid, computed from the signed
distance at its two end nodes (exact for grid-aligned boxes, second order for curved shapes).
Shapes as in :mod:`fluidrl.solver.kernels`.
"""

from __future__ import annotations

import numpy as np

from fluidrl.solver.spec import Box, Disk, FlowSpec


def signed_distance_nodes(obstacles, nx: int, ny: int, dx: float, periodic_x: bool = False,
                          periodic_y: bool = False) -> np.ndarray:
    """Signed distance (m, negative inside a solid) of the union of obstacles at grid nodes,
    shape (ny + 1, nx + 1), node [j, i] at (i dx, j dx). On a periodic axis an obstacle across
    the seam also covers the other side (its images one period away are included)."""
    xx, yy = np.meshgrid(np.arange(nx + 1) * dx, np.arange(ny + 1) * dx)
    return signed_distance(obstacles, xx, yy, nx * dx, ny * dx, periodic_x, periodic_y)


def signed_distance(obstacles, xx: np.ndarray, yy: np.ndarray, width: float, height: float,
                    periodic_x: bool = False, periodic_y: bool = False) -> np.ndarray:
    """Signed distance (m, negative inside) of the union of obstacles (Box, Disk) at points
    (xx, yy), any shape; +inf without obstacles. On a periodic axis images one period away count."""
    phi = np.full(np.shape(xx), np.inf)
    shifts = [(sx * width, sy * height) for sx in ((-1, 0, 1) if periodic_x else (0,))
              for sy in ((-1, 0, 1) if periodic_y else (0,))]
    for ob in _images(obstacles, shifts):
        if isinstance(ob, Disk):
            d = np.hypot(xx - ob.cx, yy - ob.cy) - ob.radius
        elif isinstance(ob, Box):
            cx, cy = 0.5 * (ob.x0 + ob.x1), 0.5 * (ob.y0 + ob.y1)
            hx, hy = 0.5 * abs(ob.x1 - ob.x0), 0.5 * abs(ob.y1 - ob.y0)
            qx, qy = np.abs(xx - cx) - hx, np.abs(yy - cy) - hy
            d = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0)) + np.minimum(np.maximum(qx, qy), 0.0)
        else:  # validated by FlowSpec.validate
            raise TypeError(type(ob).__name__)
        phi = np.minimum(phi, d)
    return phi


def _images(obstacles, shifts):
    for ob in obstacles:
        for sx, sy in shifts:
            if isinstance(ob, Disk):
                yield Disk(ob.cx + sx, ob.cy + sy, ob.radius)
            else:
                yield Box(ob.x0 + sx, ob.y0 + sy, ob.x1 + sx, ob.y1 + sy)


def cell_open_area(flow: FlowSpec, nx: int, ny: int, dx: float, samples: int = 8) -> np.ndarray:
    """Open area fraction of each cell outside the static obstacles, (ny + 2, nx + 2) with zero
    ghosts, by sampling samples x samples points per cell (error ~ 1 / samples^2 on cut cells)."""
    area = np.zeros((ny + 2, nx + 2))
    if not flow.obstacles:
        area[1:ny + 1, 1:nx + 1] = 1.0
        return area
    offs = (np.arange(samples) + 0.5) / samples
    xs = (np.arange(nx)[:, None] + offs[None, :]).ravel() * dx
    ys = (np.arange(ny)[:, None] + offs[None, :]).ravel() * dx
    xx, yy = np.meshgrid(xs, ys)
    inside = signed_distance(flow.obstacles, xx, yy, nx * dx, ny * dx, flow.periodic_x, flow.periodic_y) < 0.0
    area[1:ny + 1, 1:nx + 1] = 1.0 - inside.reshape(ny, samples, nx, samples).mean(axis=(1, 3))
    return area


def open_fraction(phi_a: np.ndarray, phi_b: np.ndarray) -> np.ndarray:
    """Fraction of the segment between two nodes that lies outside the solid (phi >= 0)."""
    inside_a, inside_b = phi_a < 0.0, phi_b < 0.0
    frac = np.where(~inside_a & ~inside_b, 1.0, 0.0)
    mixed = inside_a ^ inside_b
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = np.where(inside_a, phi_b, phi_a)
        t = pos / (np.abs(phi_a) + np.abs(phi_b))
    return np.where(mixed, t, frac)


def face_weights(flow: FlowSpec, nx: int, ny: int, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """Open-fraction face weights (wx, wy), each (ny + 2, nx + 2), including the domain sides:
    wall sides 0, open and periodic sides the obstacle fraction; ghost rows/columns 0."""
    wx = np.zeros((ny + 2, nx + 2))
    wy = np.zeros((ny + 2, nx + 2))
    phi = signed_distance_nodes(flow.obstacles, nx, ny, dx, flow.periodic_x, flow.periodic_y)
    if flow.obstacles:
        wx[1:ny + 1, 1:nx + 2] = open_fraction(phi[:-1, :], phi[1:, :])
        wy[1:ny + 2, 1:nx + 1] = open_fraction(phi[:, :-1], phi[:, 1:])
    else:
        wx[1:ny + 1, 1:nx + 2] = 1.0
        wy[1:ny + 2, 1:nx + 1] = 1.0
    if flow.left.kind == "wall":
        wx[:, 1] = 0.0
    if flow.right.kind == "wall":
        wx[:, nx + 1] = 0.0
    if flow.bottom.kind == "wall":
        wy[1, :] = 0.0
    if flow.top.kind == "wall":
        wy[ny + 1, :] = 0.0
    if flow.periodic_x:
        both = np.minimum(wx[:, 1], wx[:, nx + 1])
        wx[:, 1] = both
        wx[:, nx + 1] = both
    if flow.periodic_y:
        both = np.minimum(wy[1, :], wy[ny + 1, :])
        wy[1, :] = both
        wy[ny + 1, :] = both
    # Batty's code clamps tiny fractions: a sliver face adds stiffness and nothing physical
    wx[wx < 1e-3] = 0.0
    wy[wy < 1e-3] = 0.0
    return wx, wy
