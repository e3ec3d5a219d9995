"""Regenerate the README's figures: ``python docs/media/make_figures.py [name ...]`` (from the
repository root, in the environment where fluidrl is installed; about 20 s a controller).

For each shipped learned controller (``fluidrl/controllers/``; all of them by default) it runs
``fluidrl play controller=<name>`` on its training grid, on the first test episode (seed 10^6, an
episode no choice saw; 10 s, MP4 at 25 frames/s) into a temporary run directory, then writes
beside this file

- ``<name>.png``: four frames of that episode side by side, at 2.5, 5, 7.5 and 10 s (an episode
  that ends sooner: evenly from its start to its end; a scene
  that draws only in 3D, shallow water: four top views of the depth, the ball's path and the
  target, :func:`top_view`);
- for ``balance_smoke_ball`` also ``balance_smoke_ball.mp4`` (the MP4 ``fluidrl play`` wrote, as
  it is) and ``balance_smoke_ball.gif`` (the same frames at half size, 2 x 2 pixel means, every
  third frame: 8.3 frames/s, still 10 s, looping; under 1 MB).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from fluidrl.atomic import atomic_path

HERE = Path(__file__).resolve().parent
ANIMATED = "balance_smoke_ball"
TEST_SEED = 1000000
PLAY = ["play", "episodes=1", f"seed={TEST_SEED}", "record=false", "video=true", "video_fps=25"]
EVERY = 3          # keep every third frame of the MP4 in the GIF
FPS = 25
STRIP_S = (2.5, 5.0, 7.5, 10.0)


def _fluidrl() -> str:
    beside = Path(sys.executable).parent / "fluidrl"
    found = str(beside) if beside.exists() else shutil.which("fluidrl")
    if found is None:
        sys.exit("make_figures: the fluidrl command is not installed in this environment")
    return found


def _half(frame: np.ndarray) -> np.ndarray:
    """Half size by 2 x 2 means (not decimation, which aliases the jet's thin edges)."""
    h, w = frame.shape[0] // 2 * 2, frame.shape[1] // 2 * 2
    f = frame[:h, :w, :3].astype(np.float64)
    return f.reshape(h // 2, 2, w // 2, 2, 3).mean(axis=(1, 3)).round().astype(np.uint8)


def strip(frames: list[np.ndarray], times: tuple[float, ...], fps: int) -> np.ndarray:
    """The frames at ``times`` (s) side by side, 4 white pixels between them."""
    picked = [frames[min(len(frames) - 1, round(t * fps))] for t in times]
    h = max(f.shape[0] for f in picked)
    gap = np.full((h, 4, 3), 255, np.uint8)
    cols = []
    for f in picked:
        cols += [np.pad(f[:, :, :3], ((0, h - f.shape[0]), (0, 0), (0, 0)), constant_values=255), gap]
    return np.concatenate(cols[:-1], axis=1)


def figures(name: str) -> list[Path]:
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([_fluidrl(), *PLAY, f"controller={name}", f"hydra.run.dir={tmp}"], check=True)
        mp4 = Path(tmp) / "play.mp4"
        frames = list(iio.imread(mp4))   # a stack of (H, W, 3) frames; the v2 reader reports no length
        out = [HERE / f"{name}.png"]
        # an episode that ends before 10 s (a game's ball on the floor) is shown from start to end
        end = (len(frames) - 1) / FPS
        times = STRIP_S if end >= STRIP_S[-1] else tuple(np.linspace(0.0, end, len(STRIP_S)))
        print(f"{name}: frames at {', '.join(f'{t:.2f}' for t in times)} s")
        with atomic_path(out[0], keep_suffix=True) as tmp_png:
            iio.imwrite(tmp_png, strip(frames, times, FPS))
        if name == ANIMATED:
            shutil.copyfile(mp4, HERE / f"{name}.mp4")
            gif = HERE / f"{name}.gif"
            with atomic_path(gif, keep_suffix=True) as tmp_gif:
                iio.imwrite(tmp_gif, np.stack([_half(f) for k, f in enumerate(frames) if k % EVERY == 0]),
                            duration=round(1000 * EVERY / FPS), loop=0)
            out += [HERE / f"{name}.mp4", gif]
    return out


def top_view(name: str) -> list[Path]:
    """A scene that draws only in 3D (shallow water): its first test episode under the controller,
    seen from above at four steps: the water depth over the terrain's contours, the ball's path so
    far, the target. Rendered with matplotlib from the scene's state (``fluidrl play`` writes the 3D
    recording, ``play.rrd``)."""
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fluidrl.app.play import trained_controller
    from fluidrl.app.scene import make_scene
    from fluidrl.controllers import shipped_file
    from fluidrl.scenes.evaluate import evaluate

    path = shipped_file(name)
    record = json.loads(path.with_suffix(".json").read_text())
    nx, ny = record["grid"]
    sc = make_scene(record["scene"], [f"solver.nx={nx}", f"solver.ny={ny}"], batch=1)
    shots: list[tuple[int, np.ndarray, np.ndarray]] = []
    trail: list[np.ndarray] = []

    def on_step(s, res):
        trail.append(s.ball_state[0, :2].copy())
        shots.append((int(s.step_index[0]), s.sim.depth[0].copy(), np.array(trail)))

    evaluate(sc, [trained_controller(path, TEST_SEED)], seed=TEST_SEED, on_step=on_step)
    picks = [shots[round(k * (len(shots) - 1) / 3)] for k in range(4)]
    x, y = sc.sim.geometry.cell_centres()
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.4), constrained_layout=True)
    for ax, (step, depth, tr) in zip(axes, picks, strict=True):
        im = ax.imshow(np.ma.masked_less(depth, 1e-4), origin="lower", extent=(0, sc.width, 0, sc.height),
                       cmap="Blues", vmin=0.0, vmax=sc.config.source_max)
        ax.contour(x, y, sc.sim.bed, levels=[0.15, 0.3, 0.45], colors="saddlebrown", linewidths=0.7)
        ax.plot(tr[:, 0], tr[:, 1], color="crimson", lw=1.2)
        ax.add_patch(plt.Circle(tr[-1], sc.config.ball.radius, color="crimson"))
        ax.plot(*sc.target[0, :2], marker="*", color="limegreen", markersize=14, markeredgecolor="k")
        ax.set_title(f"t = {step * sc.dt:.2f} s")
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    fig.colorbar(im, ax=axes, label="depth h (m)", shrink=0.9)
    out = HERE / f"{name}.png"
    with atomic_path(out, keep_suffix=True) as tmp_png:
        fig.savefig(tmp_png, dpi=80)
    plt.close(fig)
    return [out]


def main() -> None:
    import json

    from fluidrl.app.scene import compose_scene
    from fluidrl.controllers import shipped, shipped_file
    from fluidrl.scenes import scene_classes

    for name in sys.argv[1:] or shipped():
        scene = json.loads(shipped_file(name).with_suffix(".json").read_text())["scene"]
        draws = scene_classes(compose_scene(scene)[0].kind)[1].draws_frames
        for path in (figures if draws else top_view)(name):
            print(f"{path} ({path.stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
