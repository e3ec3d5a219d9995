"""The learning-curve PNG of a run: the training return per iteration and the evaluations with
their 95 % intervals, against samples."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fluidrl.atomic import atomic_path


def _save(fig, path: Path, title: str) -> Path:
    """Title, layout, and the PNG written atomically (:mod:`fluidrl.atomic`)."""
    import matplotlib.pyplot as plt

    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    with atomic_path(path, keep_suffix=True) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def plot_learning_curve(history: list[dict[str, float]], path: Path, title: str, metric: str = "distance") -> Path:
    """The training return per iteration and both evaluated controllers (the sampled policy,
    ``eval/``, and its mean action, ``eval_mean/``) with their 95 % intervals, against samples."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    samples = np.array([r["samples"] for r in history])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    axes[0].plot(samples, [r.get("rollout/return", np.nan) for r in history], lw=1, color="0.6",
                 label="training episodes")
    ev = [r for r in history if "eval/return" in r]
    for ax, key in zip(axes, ("return", metric), strict=True):
        drawn = False
        for group, label, color in (("eval", "sampled policy", "C0"), ("eval_mean", "mean action", "C1")):
            k = f"{group}/{key}"
            rows = [r for r in ev if k in r]
            if not rows:
                continue
            x = np.array([r["samples"] for r in rows])
            ax.errorbar(x, [r[k] for r in rows], yerr=[[r[k] - r[f"{k}_low"] for r in rows],
                                                       [r[f"{k}_high"] - r[k] for r in rows]],
                        fmt="o-", ms=3, capsize=2, color=color, label=f"evaluation, {label} (95 %)")
            drawn = True
        if not drawn and key == metric:
            ax.plot(samples, [r.get(f"rollout/{metric}", np.nan) for r in history], color="C1", label="training episodes")
        ax.set_xlabel("samples")
        ax.set_ylabel("episode return" if key == "return" else metric)
        ax.legend(fontsize=8)
    return _save(fig, path, title)


def plot_seeds(csvs: list[Path], path: Path, title: str, metric: str = "distance", labels: list[str] | None = None,
               rollout: bool = False) -> Path:
    """Evaluation curves of several runs (``metrics.csv`` each) in one PNG: return and task metric
    with their 95 % intervals against samples; ``rollout``: also the training episodes' means of
    every iteration (``rollout/<key>``, no interval), as thin lines."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for k, f in enumerate(csvs):
        every = list(csv.DictReader(open(f)))
        rows = [r for r in every if r.get("eval/return")]
        x = np.array([float(r["samples"]) for r in rows])
        for ax, key in zip(axes, ("return", metric), strict=True):
            m = np.array([float(r[f"eval/{key}"]) for r in rows])
            lo = np.array([float(r[f"eval/{key}_low"]) for r in rows])
            hi = np.array([float(r[f"eval/{key}_high"]) for r in rows])
            line, = ax.plot(x, m, "o-", ms=3, label=labels[k] if labels else Path(f).stem)
            ax.fill_between(x, lo, hi, alpha=0.2)
            if rollout:
                seen = [r for r in every if r.get(f"rollout/{key}")]
                ax.plot([float(r["samples"]) for r in seen], [float(r[f"rollout/{key}"]) for r in seen], "-", lw=0.7,
                        alpha=0.6, color=line.get_color())
            ax.set_xlabel("samples")
            ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
            ax.set_ylabel(f"evaluation {key}")
    axes[0].legend(fontsize=8)
    return _save(fig, path, title)


def plot_traces(csvs: list[Path], path: Path, title: str, keys: list[str], labels: list[str] | None = None,
                log: bool = True) -> Path:
    """Per-iteration training scalars of several runs (``metrics.csv`` each), one panel per key
    (e.g. ``train/drift``, ``train/delta``) against the iteration, one line per run."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 3.4), squeeze=False)
    for k, f in enumerate(csvs):
        rows = list(csv.DictReader(open(f)))
        for ax, key in zip(axes[0], keys, strict=True):
            seen = [r for r in rows if r.get(key)]
            ax.plot([float(r["iteration"]) for r in seen], [float(r[key]) for r in seen], "-", lw=0.9,
                    label=labels[k] if labels else Path(f).stem)
            ax.set_xlabel("iteration")
            ax.set_ylabel(key)
            if log:
                ax.set_yscale("log")
    axes[0][0].legend(fontsize=8)
    return _save(fig, path, title)


if __name__ == "__main__":
    import argparse

    p = argparse.ArgumentParser(description="evaluation curves of several fluidrl train runs in one PNG")
    p.add_argument("csvs", nargs="+", type=Path, help="metrics.csv of each run")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--title", default="")
    p.add_argument("--metric", default="distance")
    p.add_argument("--labels", nargs="*", default=None)
    p.add_argument("--rollout", action="store_true", help="also the training episodes' means (rollout/<key>)")
    p.add_argument("--traces", nargs="*", default=None,
                   help="instead of the evaluations: these per-iteration columns (train/drift train/delta ...)")
    a = p.parse_args()
    if a.traces:
        print(plot_traces(a.csvs, a.out, a.title, a.traces, a.labels))
    else:
        print(plot_seeds(a.csvs, a.out, a.title, a.metric, a.labels, a.rollout))
