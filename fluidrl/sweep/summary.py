"""A sweep's summary files, in its directory: ``summary.json`` (everything), ``summary.csv`` (one
row per job), ``summary.md`` (the ranked settings, the fresh evaluation and the verdict),
``curves.png`` and ``curves.rrd`` (every job's learning curve), and ``best`` (a link to the
selected job's directory)."""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

from fluidrl.atomic import atomic_path, write_json_atomic, write_text_atomic

CURVE_KEYS = ("rollout/return", "eval/return")
"""The series each job contributes to the curves (from its metrics.csv)."""


def read_metrics(run_dir: Path) -> list[dict[str, float]]:
    """A training run's ``metrics.csv`` as rows of floats (empty cells left out)."""
    path = Path(run_dir) / "metrics.csv"
    if not path.is_file():
        return []
    return [{k: float(v) for k, v in row.items() if v not in ("", None)} for row in csv.DictReader(io.StringIO(path.read_text()))]


def write_summary(sweep_dir: Path, summary: dict, jobs: list[dict], title: str) -> dict[str, Path]:
    """Write the summary files (see the module docstring).

    Args:
        summary: :func:`fluidrl.sweep.select.select`'s result.
        jobs: one row per job of the sweep, finished or not: ``job``, ``setting``, ``seed``,
            ``status``, ``error``, ``run_dir``, ``objective`` (the training's last evaluation).
    """
    sweep_dir = Path(sweep_dir)
    metric = summary["metric"]
    evaluated = {r["job"]: r for r in summary["runs"]}
    fresh = {f["job"]: f for f in summary["fresh"]}
    rows = []
    for j in jobs:
        ev, fr = evaluated.get(j["job"], {}), fresh.get(j["job"], {})
        rows.append({"job": j["job"], "setting": j["setting"], "seed": j["seed"], "status": j["status"],
                     "train_eval_return": j["objective"],
                     "return": ev.get("return", [math.nan])[0], f"{metric}": ev.get(metric, [math.nan])[0],
                     "fresh_return": fr.get("return", [math.nan])[0],
                     "fresh_return_low": fr.get("return", [math.nan] * 3)[1],
                     "fresh_return_high": fr.get("return", [math.nan] * 3)[2],
                     "best": bool(summary["best"] and summary["best"]["job"] == j["job"]), "error": j["error"]})
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["job"])
    w.writeheader()
    w.writerows(rows)
    files = {"csv": write_text_atomic(sweep_dir / "summary.csv", buf.getvalue()),
             "json": write_json_atomic(sweep_dir / "summary.json", {**summary, "jobs": jobs}, default=str),
             "md": write_text_atomic(sweep_dir / "summary.md", _markdown(summary, jobs, title))}
    curves = {j["job"]: (j["setting"], j["seed"], read_metrics(Path(j["run_dir"]))) for j in jobs}
    files["png"] = _plot(curves, sweep_dir / "curves.png", title)
    files["rrd"] = _record(curves, sweep_dir / "curves.rrd")
    if summary["best"] is not None:
        link = sweep_dir / "best"
        with atomic_path(link) as tmp:
            tmp.unlink()
            os.symlink(summary["best"]["job"], tmp)   # relative: the sweep directory may move
        files["best"] = link
    return files


def _fmt(x: float) -> str:
    return "nan" if x != x else f"{x:.4g}"


def _markdown(summary: dict, jobs: list[dict], title: str) -> str:
    metric = summary["metric"]
    lines = [f"# {title}", "", "Settings ranked by the mean over seeds of the return on the scene's common reward "
             f"({summary.get('eval', '')}); spread: standard deviation over seeds.", "",
             f"| rank | setting | seeds | return mean | spread | min | max | {metric} mean | {metric} spread |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    for s in summary["settings"]:
        lines.append(f"| {s['rank']} | {s['setting']} | {s['seeds']} | {_fmt(s['return_mean'])} | {_fmt(s['return_spread'])} | "
                     f"{_fmt(s['return_min'])} | {_fmt(s['return_max'])} | {_fmt(s[metric + '_mean'])} | "
                     f"{_fmt(s[metric + '_spread'])} |")
    lines += ["", "The best controller of the top settings on fresh episodes (95 % intervals):", "",
              f"| job | setting | return | {metric} |", "|---|---|---|---|"]
    for f in summary["fresh"]:
        r, m = f["return"], f[metric]
        lines.append(f"| {f['job']} | {f['setting']} | {_fmt(r[0])} [{_fmt(r[1])}, {_fmt(r[2])}] | "
                     f"{_fmt(m[0])} [{_fmt(m[1])}, {_fmt(m[2])}] |")
    lines += ["", f"**Selected:** {summary['verdict']}", ""]
    if summary.get("best_test"):
        t = summary["best_test"]
        lines += ["**Its test** (its job's own test episodes: chosen on neither the ranking's nor the fresh "
                  "episodes): " + ", ".join(f"{k} {_fmt(v[0])} [{_fmt(v[1])}, {_fmt(v[2])}]" for k, v in t.items()), ""]
    bad = [j for j in jobs if j["status"] != "finished"]
    if bad:
        lines += ["Jobs that did not finish:", "", "| job | setting | seed | status | error |", "|---|---|---:|---|---|"]
        lines += [f"| {j['job']} | {j['setting']} | {j['seed']} | {j['status']} | {j['error']} |" for j in bad]
        lines.append("")
    return "\n".join(lines)


def _plot(curves: dict, path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fluidrl.rl.curves import _save

    settings = list(dict.fromkeys(s for s, _, _ in curves.values()))
    colors = {s: plt.cm.tab10(i % 10) for i, s in enumerate(settings)}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for job, (setting, seed, rows) in curves.items():
        for ax, key in zip(axes, CURVE_KEYS, strict=True):
            pts = [(r["samples"], r[key]) for r in rows if key in r and "samples" in r]
            if pts:
                x, y = zip(*pts, strict=True)
                ax.plot(x, y, "o-" if key.startswith("eval") else "-", ms=3, lw=1, color=colors[setting],
                        label=setting if seed == min(sd for st, sd, _ in curves.values() if st == setting) else None)
    for ax, key in zip(axes, CURVE_KEYS, strict=True):
        ax.set_xlabel("samples")
        ax.set_ylabel(key)
        ax.grid(alpha=0.3)
    axes[1].set_title("evaluations: the scene's common reward", fontsize=9)
    axes[0].set_title("training episodes: the training weights", fontsize=9)
    if axes[1].get_legend_handles_labels()[0]:
        axes[1].legend(fontsize=7)
    return _save(fig, path, title)


def _record(curves: dict, path: Path) -> Path:
    from fluidrl.log.rerun_log import RerunLogger

    with RerunLogger(path, recording_id=f"sweep-{path.parent.name}") as log:
        for job, (_setting, _seed, rows) in curves.items():
            for r in rows:
                if "iteration" not in r:
                    continue
                log.set_step(int(r["iteration"]))
                for key in CURVE_KEYS:
                    if key in r and math.isfinite(r[key]):
                        log.scalar(f"{job}/{key}", r[key])
    return path
