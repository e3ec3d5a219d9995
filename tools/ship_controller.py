"""Ship a trained controller: ``fluidrl/controllers/<name>.pt`` and its record ``<name>.json``, and
the table of ``fluidrl/controllers/README.md`` regenerated from every record.

``python tools/ship_controller.py <run dir> <name> --command "fluidrl train ..." --metrics
docs/results/.../seedK.csv [--note "..."]`` copies the run's ``best.pt`` unchanged (what
``fluidrl play controller=<run dir>`` plays) and writes the record from the run's ``train.json``:
the command, the scene and grid, the validation evaluation that chose the file, its score on the
test episodes no choice saw (the trainer's test, ``test_seed``), the budget (iterations, samples,
wall time, threads), the machine (CPU model) and date, and the policy, algorithm and reward
settings. ``python tools/ship_controller.py --table`` only regenerates the README's table.
A run without a test score (trained before the trainer had one) is refused: score it first.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "fluidrl" / "controllers"
TABLE_START, TABLE_END = "<!-- controllers-table -->", "<!-- /controllers-table -->"
BOOKKEEPING = ("steps", "return", "return_left", "return_right", "progress", "crossed", "server")
"""Metrics the table leaves to the record (the episode's length and return, who served, ...)."""


def record(run: Path, name: str, command: str, metrics: str, note: str) -> dict:
    summary = json.loads((run / "train.json").read_text())
    if not summary.get("test"):
        raise SystemExit(f"{run}/train.json has no test score: the run ended before the trainer scored best.pt on "
                         "test episodes")
    from fluidrl.rl.checkpoint import load

    meta = load(run / "best.pt", "controller")["meta"]
    test = summary["test"]
    return {
        "name": name, "command": command, "scene": meta["scene"], "grid": meta["grid"],
        "file": "best.pt of that run: the best validation evaluation on the task metric",
        "mode": meta["mode"], "iteration": meta["iteration"], "metric": meta["metric"], "score": meta["score"],
        "validation": {"episodes": summary["train"]["eval_episodes"], "seed": summary["train"]["eval_seed"],
                       "chose": f"best of {summary['iterations'] // summary['train']['eval_every']} evaluations "
                                f"x 2 modes (an optimistic score: it is the chosen one)"},
        "test": {"episodes": test["episodes"], "seed": test["seed"], "mode": test["mode"], "iteration": test["iteration"],
                 "metrics": test["metrics"],
                 "protocol": f"{test['episodes']} episodes from seed {test['seed']} (never used for a choice), "
                             f"{test['mode']} actions; mean and 95 % interval (Student's t; Wilson for 0/1 metrics)"},
        "trained": {"seed": summary["seed"], "iterations": summary["iterations"], "samples": summary["samples"],
                    "wall_s": summary["wall_s"], "threads": summary["threads"],
                    "cpu": summary.get("machine", {}).get("cpu_model", "not recorded"),
                    "date": summary.get("machine", {}).get("date", "not recorded"), "note": note},
        "policy": summary["policy"], "algo": summary["algo"], "reward": summary["reward"],
        "eval_reward": summary["eval_reward"], "metrics": metrics,
    }


def _cell(m: list[float]) -> str:
    return f"{m[0]:.3g} [{m[1]:.3g}, {m[2]:.3g}]"


def table() -> str:
    rows = ["| name | scene | grid | chosen (validation) | test episodes | test: task metric | test: other metrics | trained |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for path in sorted(SHIPPED.glob("*.json")):
        r = json.loads(path.read_text())
        t, m = r["test"], r["test"]["metrics"]
        # a scene's prefixed evaluations (shallow water's targets_, a game's h2h_) repeat these bookkeeping keys
        others = ", ".join(f"{k} {_cell(v)}" for k, v in m.items()
                           if k != r["metric"] and not k.endswith(BOOKKEEPING))
        rows.append(f"| `{r['name']}` | {r['scene']} | {r['grid'][0]} x {r['grid'][1]} | iteration {r['iteration']}, "
                    f"{r['mode']} actions | {t['episodes']} from seed {t['seed']} | {r['metric']} {_cell(m[r['metric']])} "
                    f"| {others} | seed {r['trained']['seed']}, {r['trained']['iterations']} iterations, "
                    f"{r['trained']['samples']:,} samples, {r['trained']['wall_s'] / 60:.1f} min ({r['trained']['cpu']}, "
                    f"{r['trained']['date']}) |")
    return "\n".join(rows)


def write_table() -> None:
    readme = SHIPPED / "README.md"
    text = readme.read_text()
    head, _, rest = text.partition(TABLE_START)
    _, _, tail = rest.partition(TABLE_END)
    readme.write_text(f"{head}{TABLE_START}\n{table()}\n{TABLE_END}{tail}")


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", nargs="?", type=Path)
    p.add_argument("name", nargs="?")
    p.add_argument("--command", default="")
    p.add_argument("--metrics", default="", help="the committed copy of the run's metrics.csv")
    p.add_argument("--note", default="")
    p.add_argument("--table", action="store_true", help="only regenerate the README's table")
    args = p.parse_args(argv)
    if not args.table:
        if args.run is None or not args.name or not args.command or not args.metrics:
            p.error("a run directory, a name, --command and --metrics")
        rec = record(args.run, args.name, args.command, args.metrics, args.note)
        shutil.copyfile(args.run / "best.pt", SHIPPED / f"{args.name}.pt")
        (SHIPPED / f"{args.name}.json").write_text(json.dumps(rec, indent=1) + "\n")
    write_table()


if __name__ == "__main__":
    main()
