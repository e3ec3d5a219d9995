"""The games' gates: the scripted, random and idle (no jet) players of the water games and music,
20 seeded episodes each on the 80 x 48 training grid, written to docs/results/games/gates.json
(the rows of the scenes measured replace theirs; the others are kept).

    python tools/game_gates.py [scene ...]     # default: ballgame_winwin ballgame_zerosum music
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import time
from pathlib import Path

from fluidrl.app import make_scene
from fluidrl.app.play import make_controller
from fluidrl.atomic import write_json_atomic
from fluidrl.scenes.evaluate import evaluate

OUT = Path(__file__).resolve().parents[1] / "docs" / "results" / "games" / "gates.json"
GRID = ["solver.threads=2", "solver.nx=80", "solver.ny=48"]


def measure(name: str, kind: str, episodes: int) -> dict:
    scene = make_scene(name, GRID, batch=episodes)
    t0 = time.perf_counter()
    # each player its own controller; random players draw from generators seeded 1, 2
    players = [make_controller(kind, scene, k + 1) for k in range(scene.n_agents)]
    summary = evaluate(scene, players, seed=0).summary
    row = {"scene": name, "ctrl": kind, "n": episodes, "ov": " ".join(GRID[1:]), "wall": round(time.perf_counter() - t0, 1)}
    row.update({k: [round(float(v), 3) for v in mlh] for k, mlh in summary.items()})
    return row


def machine() -> str:
    """'<cores>-core <CPU model>' as /proc/cpuinfo names it (the platform's name elsewhere)."""
    try:
        model = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        model = platform.processor() or platform.machine()
    return f"{os.cpu_count()}-core {model}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", default=["ballgame_winwin", "ballgame_zerosum", "music"])
    parser.add_argument("--episodes", type=int, default=20)
    args = parser.parse_args()
    old = json.loads(OUT.read_text()) if OUT.exists() else {"rows": []}
    rows = [r for r in old["rows"] if r["scene"] not in args.scenes]
    for name in args.scenes:
        kinds = ["scripted", "random"] + (["idle"] if name.startswith("ballgame") else [])
        for kind in kinds:
            row = measure(name, kind, args.episodes)
            print(json.dumps(row), flush=True)
            rows.append(row)
    write_json_atomic(OUT, {"date": datetime.date.today().isoformat(), "machine": machine(),
                            "grid": "80x48", "protocol": f"{args.episodes} seeded episodes (seeds 0..{args.episodes - 1}), "
                            "mean [95 %: Student's t; Wilson's for 0/1 metrics]", "rows": rows})


if __name__ == "__main__":
    main()
