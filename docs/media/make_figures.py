"""Regenerate the README's figures: ``python docs/media/make_figures.py`` (from the repository root,
in the environment where fluidrl is installed; about 20 s).

It runs ``fluidrl play`` on the shipped learned balance controller (``controller=balance_smoke_ball``:
the default ``fluidrl train``'s, on its 80 x 48 training grid; seed 0, one episode of 10 s, MP4 at
25 frames/s) into a temporary run directory, then writes beside this file

- ``balance_smoke_ball.mp4``: the MP4 ``fluidrl play`` wrote, as it is;
- ``balance_smoke_ball.gif``: the same frames at half size (2 x 2 pixel means) and every third
  frame (8.3 frames/s, still 10 s), looping; under 1 MB.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import imageio.v2 as imageio
import imageio.v3 as iio
import numpy as np

from fluidrl.atomic import atomic_path

HERE = Path(__file__).resolve().parent
SCENE = "balance_smoke_ball"
PLAY = ["play", f"controller={SCENE}", "episodes=1", "seed=0", "record=false", "video=true",
        "video_fps=25"]
EVERY = 3          # keep every third frame of the MP4
FPS = 25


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


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([_fluidrl(), *PLAY, f"hydra.run.dir={tmp}"], check=True)
        mp4 = Path(tmp) / "play.mp4"
        frames = [_half(f) for k, f in enumerate(imageio.get_reader(mp4)) if k % EVERY == 0]
        shutil.copyfile(mp4, HERE / f"{SCENE}.mp4")
    gif = HERE / f"{SCENE}.gif"
    with atomic_path(gif, keep_suffix=True) as tmp_gif:
        iio.imwrite(tmp_gif, np.stack(frames), duration=round(1000 * EVERY / FPS), loop=0)
    print(f"{gif} ({len(frames)} frames, {gif.stat().st_size / 1e6:.2f} MB); {HERE / f'{SCENE}.mp4'}")


if __name__ == "__main__":
    main()
