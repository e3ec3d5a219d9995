"""The ``learn`` bench case: a scene's training recipe on several seeds in sequence, at a stated
budget; per seed the last and the best validation evaluation of both evaluated controllers (the
sampled policy and its mean action, each 20 seeded episodes with a 95 % interval), the kept
controller's score on the test episodes (the trainer's test: episodes no choice saw), the samples
and the wall time; the scripted and random controllers on the same test episodes and grid; one
plot of every seed's curves.

Each seed is one ``fluidrl train`` run (``bench.learn_scene``'s recipe with
``bench.learn_overrides``) in ``<bench run>/learn/seed<k>/``; a seed whose run already completed
there is read back, not trained again, so a stopped case resumes by rerunning it.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path

from fluidrl.rl.curves import plot_seeds

MODES = {"sampled": "eval", "mean": "eval_mean"}
BASELINES = ("scripted", "random")
"""The controllers scored on the learned ones' test episodes beside them."""


def _summary(run_dir: Path, metric: str, lower_is_better: bool) -> dict:
    rows = list(csv.DictReader((run_dir / "metrics.csv").open()))
    evals = [r for r in rows if r.get("eval/return")]
    out: dict = {"iterations": int(float(rows[-1]["iteration"])), "samples": int(float(rows[-1]["samples"])),
                 "wall_s": sum(float(v) for r in rows for k, v in r.items() if k.startswith("time/") and v),
                 "run_dir": str(run_dir)}
    summary = json.loads((run_dir / "train.json").read_text()) if (run_dir / "train.json").is_file() else {}
    if summary.get("test"):
        out["test"] = summary["test"]
    for mode, group in MODES.items():
        key = f"{group}/{metric}"
        scored = [r for r in evals if r.get(key)]
        if not scored:
            continue
        last = scored[-1]
        best = (min if lower_is_better else max)(scored, key=lambda r: float(r[key]))
        for name, r in (("last", last), ("best", best)):
            out[f"{mode}_{name}"] = {"iteration": int(float(r["iteration"])), metric: float(r[key]),
                                     "low": float(r[f"{key}_low"]), "high": float(r[f"{key}_high"]),
                                     **({"success": float(r[f"{group}/success"])} if r.get(f"{group}/success") else {})}
    return out


def case_learn(bench, train_seed: Callable[[int, Path], Path], metric: str, lower_is_better: bool,
               score: Callable[[str], dict] | None, out: Path) -> dict:
    """Train ``bench.learn_seeds`` in sequence; the table's rows and the plot ``learn.png``.

    Args:
        train_seed: ``train_seed(seed, run_dir) -> run_dir``: one training run of the recipe (the
            application's ``fluidrl train``), resuming or reading back what ``run_dir`` holds.
        metric: the scene's task metric; lower_is_better its direction.
        score: ``score(controller) -> {metric: [mean, low, high]}``: a named controller
            (``scripted``, ``random``) on the test episodes of the recipe's scene and grid; None
            skips the baselines.
    """
    rows = {}
    for seed in bench.learn_seeds:
        run_dir = train_seed(seed, out / "learn" / f"seed{seed}")
        rows[seed] = _summary(run_dir, metric, lower_is_better)
        print(f"  seed {seed}: " + json.dumps({k: v for k, v in rows[seed].items() if k not in ("run_dir", "test")})
              + (f" test {metric} {rows[seed]['test']['metrics'][metric]}" if "test" in rows[seed] else ""), flush=True)
    baselines = {name: score(name) for name in BASELINES} if score is not None else {}
    csvs = [Path(r["run_dir"]) / "metrics.csv" for r in rows.values()]
    plot_seeds(csvs, out / "learn.png", f"{bench.learn_scene} {' '.join(bench.learn_overrides)}: seeds "
               f"{list(rows)} (evaluation: sampled policy, 20 episodes, 95 %)", metric,
               labels=[f"seed {s}" for s in rows], rollout=True)
    return {"scene": bench.learn_scene, "overrides": list(bench.learn_overrides), "metric": metric,
            "lower_is_better": lower_is_better, "seeds": rows, "baselines": baselines}


def learn_table(res: dict):
    """The rich table of the learn case: one row per seed."""
    from rich.table import Table

    m = res["metric"]
    table = Table(title=f"learn: {res['scene']} {' '.join(res['overrides'])} (task metric {m}; 20 seeded episodes, "
                        "mean [95 %]; validation: last and best of each mode; test: best.pt on episodes no choice saw; "
                        "wall time on this machine)")
    for col in ("seed", "iterations", "samples", "wall min", "sampled last", "sampled best", "mean last", "mean best",
                "test"):
        table.add_column(col)

    def test_cell(t: dict | None) -> str:
        if not t:
            return ""
        v = t["metrics"][m]
        succ = f", success {t['metrics']['success'][0]:.2f}" if "success" in t["metrics"] else ""
        return f"{v[0]:.3g} [{v[1]:.3g}, {v[2]:.3g}] ({t['mode']} @{t['iteration']}){succ}"

    def cell(r: dict | None) -> str:
        if not r:
            return ""
        succ = f", success {r['success']:.2f}" if "success" in r else ""
        return f"{r[m]:.3g} [{r['low']:.3g}, {r['high']:.3g}] @{r['iteration']}{succ}"

    for seed, r in res["seeds"].items():
        table.add_row(str(seed), str(r["iterations"]), str(r["samples"]), f"{r['wall_s'] / 60:.1f}",
                      cell(r.get("sampled_last")), cell(r.get("sampled_best")), cell(r.get("mean_last")),
                      cell(r.get("mean_best")), test_cell(r.get("test")))
    for name, metrics in res.get("baselines", {}).items():
        table.add_row(name, "", "", "", "", "", "", "", test_cell({"metrics": metrics, "mode": "its law", "iteration": "-"}))
    return table
