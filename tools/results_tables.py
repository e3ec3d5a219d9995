"""The docs' tables of learned controllers, generated from the committed results.

Each study is a ``fluidrl bench bench.cases=[learn]`` run whose ``bench.json`` is committed under
``docs/results/``: per training seed the kept controller's score on the test episodes (episodes
no choice saw), the validation evaluations, the budget and the compute time, and the scripted and
random controllers on the same test episodes and grid. ``STUDIES`` names the study behind each
scene's row.

``python tools/results_tables.py`` rewrites every table between its markers
(``<!-- table:<name> -->`` ... ``<!-- /table:<name> -->``) in the files of ``TABLES``;
``--check`` exits 1 naming each table that differs from its data (``tests/test_docs_tables.py``
runs it), so a doc cannot quote a figure its data does not hold.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PAPER_TABLE_1 = {"balance_liquid_ball": "2.5 h", "balance_smoke_ball": "6.5 h", "balance_liquid_cross": "3 h",
                 "balance_smoke_cross": "11.5 h", "ballgame_winwin": "12 h", "ballgame_zerosum": "3 h",
                 "music": "16 h", "shallow_water": "20 h"}
"""The paper's Table 1: training time until convergence, on 32 cores and a GPU."""

STUDIES = {"balance_smoke_ball": "docs/results/learn_balance/recipe/bench.json",
           "balance_smoke_cross": "docs/results/learn_balance/smoke_cross/bench.json"}
"""scene -> the learn study whose seeds are the scene's row."""

SCENE_ORDER = ("balance_smoke_ball", "balance_smoke_cross", "balance_liquid_ball", "balance_liquid_cross",
               "ballgame_winwin", "ballgame_zerosum", "music", "shallow_water")


def _cell(v: list[float], digits: int = 3) -> str:
    return f"{v[0]:.{digits}g} [{v[1]:.{digits}g}, {v[2]:.{digits}g}]"


def _study(path: str) -> tuple[dict, dict]:
    data = json.loads((ROOT / path).read_text())
    return data["cases"]["learn"], data["machine"]


def learned_table() -> str:
    """README's table: one row per scene with a study; the learned seeds' test scores beside the
    scripted and random controllers' on the same episodes, the compute per seed and Table 1's."""
    rows = ["| scene | task metric | learned, each training seed (test episodes) | scripted | random | "
            "compute a seed, 2 cores | paper (Table 1) |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for scene in SCENE_ORDER:
        if scene not in STUDIES:
            continue
        learn, machine = _study(STUDIES[scene])
        m = learn["metric"]
        seeds = learn["seeds"]
        learned = "<br>".join(
            f"seed {s}: {_cell(r['test']['metrics'][m])}" + (f", {r['test']['metrics']['success'][0] * 20:.0f}/20"
                                                               if "success" in r["test"]["metrics"] else "")
            for s, r in seeds.items() if "test" in r)
        base = learn.get("baselines", {})

        def baseline(name: str) -> str:
            if name not in base:
                return ""
            b = base[name]
            return _cell(b[m]) + (f", {b['success'][0] * 20:.0f}/20" if "success" in b else "")

        minutes = sorted(r["wall_s"] / 60 for r in seeds.values())
        rows.append(f"| `{scene}` | {m} | {learned} | {baseline('scripted')} | {baseline('random')} | "
                    f"{minutes[0]:.1f}-{minutes[-1]:.1f} min ({machine.get('cpu_model', '?')}, "
                    f"{machine.get('date', '?')}) | {PAPER_TABLE_1.get(scene, '')} |")
    return "\n".join(rows)


def seeds_table(scene: str, extra: tuple[str, ...] = ()) -> str:
    """One study's seeds: validation (the best evaluation, which chose best.pt) and test, budget and
    time; ``extra``: more test metrics, each a column (the scripted and random rows have them too)."""
    learn, machine = _study(STUDIES[scene])
    m = learn["metric"]

    def extras(metrics: dict) -> str:
        return "".join(f" {_cell(metrics[k]) if k in metrics else ''} |" for k in extra)

    rows = [f"| seed | iterations | samples | compute (min) | chosen: mode @ iteration | validation {m} (chose it) | "
            f"test {m} | test success |" + "".join(f" test {k} |" for k in extra),
            "| --- | --- | --- | --- | --- | --- | --- | --- |" + " --- |" * len(extra)]
    for s, r in learn["seeds"].items():
        t = r.get("test")
        if not t:
            continue
        best = r.get(f"{'sampled' if t['mode'] == 'sampled' else 'mean'}_best", {})
        val = f"{best[m]:.3g} [{best['low']:.3g}, {best['high']:.3g}]" if best else ""
        succ = t["metrics"].get("success")
        rows.append(f"| {s} | {r['iterations']} | {r['samples']:,} | {r['wall_s'] / 60:.1f} | {t['mode']} @ {t['iteration']} "
                    f"| {val} | {_cell(t['metrics'][m])} | {f'{succ[0] * 20:.0f}/20' if succ else ''} |"
                    + extras(t["metrics"]))
    for name, b in learn.get("baselines", {}).items():
        succ = b.get("success")
        rows.append(f"| {name} | | | | | | {_cell(b[m])} | {f'{succ[0] * 20:.0f}/20' if succ else ''} |" + extras(b))
    rows.append(f"\n{machine.get('cpu_model', '?')}, {machine.get('cores', '?')} cores, {machine.get('date', '?')}; "
                f"overrides: {' '.join(learn['overrides']) or 'none'}.")
    return "\n".join(rows)


SPINS = {"balance_smoke_cross": "docs/results/learn_balance/smoke_cross/spins.json"}
"""scene -> each controller of its study re-played on the test episodes by ``fluidrl play`` (``play.json``
summaries), for the metrics of each target spin's episodes apart."""


def spins_table(scene: str) -> str:
    """Each controller of a cross study on each target spin's test episodes (+1 rad/s from the even
    seeds, -1 from the odd): distance to c* and spin error, mean and 95 % interval of 10 episodes."""
    d = json.loads((ROOT / SPINS[scene]).read_text())
    keys = ("distance_plus", "spin_error_plus", "distance_minus", "spin_error_minus", "distance")
    rows = ["| controller | distance, +1 rad/s (m) | spin error, +1 | distance, -1 rad/s (m) | spin error, -1 | "
            "distance, all (m) | within 0.3 m |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, summary in d["controllers"].items():
        cells = " | ".join(_cell(summary[k]) for k in keys)
        rows.append(f"| {name} | {cells} | {summary['success'][0] * 20:.0f}/20 |")
    m = d["machine"]
    rows.append(f"\n{d['protocol']} ({m.get('cpu_model', '?')}, {m.get('date', '?')}).")
    return "\n".join(rows)


SWEEPS = {"balance_smoke_ball": "docs/results/sweep/balance_smoke_ball"}
"""scene -> the committed directory of its ``fluidrl sweep`` (summary.json, timing.json, each job's metrics)."""


def sweep_table(scene: str) -> str:
    """A sweep's ranked settings, the fresh evaluation of the top ones, the selection and its test."""
    d = ROOT / SWEEPS[scene]
    s = json.loads((d / "summary.json").read_text())
    timing = json.loads((d / "timing.json").read_text()) if (d / "timing.json").is_file() else {}
    m = s["metric"]
    rows = [f"| rank | setting | seeds | return, mean over seeds | spread | {m}, mean over seeds | test {m} of each seed |",
            "| ---: | --- | ---: | ---: | ---: | ---: | --- |"]
    tests = {}
    for job in s["jobs"]:
        csv_path = d / f"job{job['job']}.csv"
        if csv_path.is_file():
            import csv

            last = list(csv.DictReader(csv_path.open()))[-1]
            if last.get(f"test/{m}"):
                tests.setdefault(job["setting"], []).append((job["seed"], float(last[f"test/{m}"])))
    for r in s["settings"]:
        t = ", ".join(f"seed {seed}: {v:.3g}" for seed, v in sorted(tests.get(r["setting"], [])))
        rows.append(f"| {r['rank']} | {r['setting']} | {r['seeds']} | {r['return_mean']:.4g} | {r['return_spread']:.3g} | "
                    f"{r[m + '_mean']:.3g} | {t} |")
    rows += ["", f"| fresh episodes (from seed {s['eval'].split('from seed ')[-1]}) | job | return | {m} |",
             "| --- | --- | --- | --- |"]
    rows += [f"| {f['setting']} | {f['job']} | {_cell(f['return'], 4)} | {_cell(f[m])} |" for f in s["fresh"]]
    best = s["best"]
    test = s.get("best_test") or {}
    rows += ["", f"Selected: `{best['setting']}` (job {best['job']}), "
             + ("distinguishable from the runner-up" if s["distinguishable"] else "not distinguishable from the runner-up")
             + f" on the fresh episodes; its test ({m}): {_cell(test[m]) if m in test else 'none'}"
             + (f", {test['success'][0] * 20:.0f}/20 within 0.3 m" if "success" in test else "") + "."]
    if timing:
        rows.append(f"Wall time: {timing['wall_s']['total'] / 60:.0f} min for {len(s['jobs'])} jobs ({timing['launcher']}; "
                    f"{timing['cpu_model']}, {timing['cores']} cores, {timing['date']}).")
    return "\n".join(rows)


def launchers_table() -> str:
    """The same sweep under each Hydra launcher: wall time of the whole ``fluidrl sweep`` command."""
    d = json.loads((ROOT / "docs/results/sweep/launchers.json").read_text())
    runs = d["runs"]
    base = runs["basic"]["wall_s"]
    rows = ["| launcher | command | exit | wall (min) | against basic |", "| --- | --- | ---: | ---: | ---: |"]
    rows += [f"| {name} | `{r['command']}` | {r['rc']} | {r['wall_s'] / 60:.1f} | {r['wall_s'] / base:.2f} |"
             for name, r in runs.items()]
    m = d["machine"]
    rows.append(f"\n{d['grid']}, each job cut to {', '.join(d['cut'][:5])}; one run each, back to back "
                f"({m.get('cpu_model', '?')}, {m.get('cores', '?')} cores, {m.get('date', d['date'])}).")
    return "\n".join(rows)


def pendulum_table() -> str:
    """fluidrl's TRPO beside sb3-contrib's on Pendulum-v1, per initial exploration: the bench's
    summary and every seed; the 50-episode diagnosis of the final policies beneath it."""
    d = json.loads((ROOT / "docs/results/pendulum.json").read_text())
    rows = ["| initial std (N m) | trainer | median | mean | range | seeds below -250 | median wall (s) | per seed |",
            "| --- | --- | ---: | ---: | --- | ---: | ---: | --- |"]
    for std, arm in d["arms"].items():
        for name, s in arm.items():
            per = ", ".join(f"{r['eval_return']:.0f}" for r in s["runs"])
            rows.append(f"| {std} | {name} | {s['median_return']:.1f} | {s['mean_return']:.1f} | "
                        f"[{s['min_return']:.1f}, {s['max_return']:.1f}] | {s['seeds_below_minus_250']} | "
                        f"{s['median_wall_s']:.1f} | {per} |")
    m = d["machine"]
    rows.append(f"\n{d['settings']['eval_episodes']} episodes a seed (seeds 0..{d['settings']['eval_episodes'] - 1}), mean "
                f"action; {m.get('cpu_model', '?')}, {d['settings']['torch_threads']} torch thread, {m.get('date', '?')} "
                f"(`docs/results/pendulum.json`).")
    diag_path = ROOT / "docs/results/pendulum/diagnosis.json"
    if diag_path.is_file():
        g = json.loads(diag_path.read_text())
        rows += ["", "| arm (final policy of each training seed, 50 episodes) | seeds | failed swing-ups | mean of 50, per seed |",
                 "| --- | ---: | ---: | --- |"]
        for name, rs in g["arms"].items():
            failed = sum(r["failed_swing_ups"] for r in rs)
            per = ", ".join(f"{r['all50']:.0f}" for r in rs)
            cell = name.replace("|", "\\|")   # a pipe inside a cell would split it
            rows.append(f"| {cell} | {len(rs)} | {failed} / {50 * len(rs)} | {per} |")
        gm = g["machine"]
        rows.append(f"\n{g['protocol']} ({gm.get('cpu_model', '?')}, {gm.get('date', '?')}; "
                    f"`docs/results/pendulum/diagnosis.json`).")
    return "\n".join(rows)


TABLES = {"README.md": {"learned": learned_table},
          "docs/training.md": {"balance_smoke_ball_seeds": lambda: seeds_table("balance_smoke_ball"),
                               "balance_smoke_cross_seeds": lambda: seeds_table("balance_smoke_cross", ("spin_error",)),
                               "balance_smoke_cross_spins": lambda: spins_table("balance_smoke_cross"),
                               "pendulum": pendulum_table},
          "docs/sweep.md": {"sweep_balance_smoke_ball": lambda: sweep_table("balance_smoke_ball"),
                            "sweep_launchers": launchers_table}}
"""file -> table name -> its generator."""


def render(text: str, tables: dict) -> tuple[str, list[str]]:
    """``text`` with each marked table regenerated, and the names of those that changed."""
    changed = []
    for name, make in tables.items():
        pattern = re.compile(rf"(<!-- table:{name} -->\n)(.*?)(\n<!-- /table:{name} -->)", re.DOTALL)
        match = pattern.search(text)
        if match is None:
            raise SystemExit(f"no <!-- table:{name} --> ... <!-- /table:{name} --> markers")
        new = make()
        if match.group(2) != new:
            changed.append(name)
            text = text[:match.start(2)] + new + text[match.end(2):]
    return text, changed


def update_tables(root: Path, files: dict, check: bool) -> int:
    """Regenerate the marked tables of ``files`` (file under ``root`` -> table name -> generator),
    or with ``check`` only say which differ; returns the exit status (1: a table differs)."""
    stale = []
    for file, tables in files.items():
        path = root / file
        text, changed = render(path.read_text(), tables)
        stale += [f"{file}: {name}" for name in changed]
        if changed and not check:
            path.write_text(text)
    if stale:
        print(("differs from its data: " if check else "rewrote: ") + ", ".join(stale))
    return 1 if stale and check else 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 if a table differs from its data; write nothing")
    args = p.parse_args(argv)
    return update_tables(ROOT, TABLES, args.check)


if __name__ == "__main__":
    sys.exit(main())
