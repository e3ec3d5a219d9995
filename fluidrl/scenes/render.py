"""RGB frames of a scene for ``render_mode="rgb_array"`` and MP4 export (no window, no plotting
library in the loop: colour tables and a polygon test).

A frame is (scale ny, scale nx, 3) uint8, top row at the ceiling: the speed field (magma), the
liquid tinted blue, static solids grey (a lit one, such as a pad just hit, in its state's colour),
the body white, the jets' axes red while they fire, and the scene's markers (targets, the pad to
hit) yellow. A scene with a caption (the music sheet) gets a strip of CAPTION_ROWS more rows above
the ceiling, its words in their states' colours.
"""

from __future__ import annotations

import functools

import numpy as np

from fluidrl.solver.spec import Box, Disk

_LUT: dict[str, np.ndarray] = {}


def _lut(name: str) -> np.ndarray:
    if name not in _LUT:
        import matplotlib

        _LUT[name] = np.round(matplotlib.colormaps[name](np.linspace(0, 1, 256))[:, :3] * 255).astype(np.uint8)
    return _LUT[name]


FRAME_SCALE = 4
"""Pixels per cell along each axis of a frame."""

CAPTION_ROWS = 16
"""Pixel rows of a caption strip: one line of the default font (11 px) and a margin; a multiple of
8, so that the MP4 encoder's macro blocks take the frame as it is."""

STATE_COLOURS = {"good": (60, 210, 90), "bad": (235, 60, 50), "current": (255, 220, 40), "": (200, 200, 200)}
"""RGB of a lit solid's or a caption word's state (``SceneBase.lit_solids``, ``SceneBase.caption``):
the current word is the markers' yellow."""


def frame(scene, b: int = 0, scale: int = FRAME_SCALE, vmax: float | None = None) -> np.ndarray:
    """The current state of member b as an RGB image."""
    from matplotlib.path import Path as MplPath

    sim = scene.sim
    dx = sim.dx
    vel = sim.observed_velocity()[b]
    speed = np.hypot(vel[..., 0], vel[..., 1])
    top = vmax or max(float(max(j.speed for j in scene.config.jets)) * 0.6, 1e-6)
    img = _lut("magma")[np.clip(speed / top * 255, 0, 255).astype(np.intp)].astype(np.float64)
    if sim.liquid:
        frac = sim.liquid_fraction()[b][..., None]
        img = img * (1 - 0.55 * frac) + np.array([40, 110, 230]) * 0.55 * frac
    img = np.repeat(np.repeat(img, scale, axis=0), scale, axis=1)
    H, W = img.shape[:2]
    px = (np.arange(W) + 0.5) * dx / scale
    py = (np.arange(H) + 0.5) * dx / scale
    X, Y = np.meshgrid(px, py)
    lit = scene.lit_solids(b)
    for ob in sim.flow.obstacles:
        if isinstance(ob, Box):
            mask = (X >= ob.x0) & (X <= ob.x1) & (Y >= ob.y0) & (Y <= ob.y1)
        elif isinstance(ob, Disk):
            mask = (X - ob.cx) ** 2 + (Y - ob.cy) ** 2 <= ob.radius**2
        else:
            continue
        img[mask] = STATE_COLOURS[lit[ob.name]] if ob.name in lit else (150, 150, 150)
    markers = scene.markers(b)
    for pts in markers.values():
        for x, y in np.atleast_2d(pts):
            img[(X - x) ** 2 + (Y - y) ** 2 <= (1.5 * dx) ** 2] = STATE_COLOURS["current"]
    if sim.flow.body is not None:
        outline = sim.body_outline()[b]
        x0, y0 = outline.min(axis=0) - dx
        x1, y1 = outline.max(axis=0) + dx
        sel = (X >= x0) & (X <= x1) & (Y >= y0) & (Y <= y1)
        inside = MplPath(outline).contains_points(np.stack([X[sel], Y[sel]], axis=1))
        region = img[sel]
        region[inside] = (235, 235, 235)
        img[sel] = region
    origins, dirs = sim.jet_geometry()
    for k in range(origins.shape[1]):
        if sim.jet_on[b, k] <= 0:
            continue
        for t in np.linspace(0.0, 0.4, 40):
            x, y = origins[b, k] + t * dirs[b, k]
            i, j = int(x / dx * scale), int(y / dx * scale)
            img[max(j - 1, 0):j + 2, max(i - 1, 0):i + 2] = (255, 60, 40)
    img = img[::-1].clip(0, 255).astype(np.uint8)
    words = scene.caption(b)
    if words:
        img = np.concatenate([caption_strip(words, img.shape[1]), img])
    return np.ascontiguousarray(img)


@functools.lru_cache(maxsize=1)
def _font():
    from PIL import ImageFont

    return ImageFont.load_default()


def caption_strip(words: list[tuple[str, str]], width: int) -> np.ndarray:
    """(CAPTION_ROWS, width, 3) uint8: the words on one line, each in its state's colour, the
    current one in brackets; where they do not fit, the first ones give way to "..." (the
    current word stays)."""
    from PIL import Image, ImageDraw

    font = _font()
    gap = "  "   # one space of the default font runs the short names together
    shown = [(f"[{w}]" if state == "current" else w, state) for w, state in words]
    current = next((k for k, (_, state) in enumerate(words) if state == "current"), len(words) - 1)
    first = 0

    def line_width(pieces):
        return font.getlength(gap.join(w for w, _ in pieces))

    while first < current and line_width([("...", ""), *shown[first:]]) > width - 8:
        first += 1
    pieces = ([("...", "")] if first else []) + shown[first:]
    strip = Image.new("RGB", (width, CAPTION_ROWS), (20, 20, 20))
    draw = ImageDraw.Draw(strip)
    x = 4.0
    for w, state in pieces:
        draw.text((x, 2), w, font=font, fill=STATE_COLOURS[state])
        x += font.getlength(w + gap)
    return np.asarray(strip, dtype=np.uint8)
