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
           "balance_smoke_cross": "docs/results/learn_balance/smoke_cross/bench.json",
           "ballgame_winwin": "docs/results/games/winwin_learn/bench.json",
           "ballgame_zerosum": "docs/results/games/zerosum_learn/bench.json",
           "shallow_water": "docs/results/shallow_water/learn/bench.json"}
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
            f"test {m} | test episodes succeeded |" + "".join(f" test {k} |" for k in extra),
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


SHALLOW_BENCH = "docs/results/shallow_water/bench.json"
"""``fluidrl bench bench.cases=[shallow_water]``'s output: the solver's validation, speed and the kappa study."""
SHALLOW_SCHEMES = ("hydrostatic", "kp07")


def _shallow() -> tuple[dict, dict]:
    data = json.loads((ROOT / SHALLOW_BENCH).read_text())
    return {**data["cases"]["shallow_water"], "mode": data["mode"]}, data["machine"]


def _err(r: dict | None, key: str = "l1", pct: bool = True) -> str:
    if r is None:
        return "-"
    if "blew_up" in r:
        return f"blew up ({r['blew_up']})"
    return f"{100 * r[key]:.2f} %" if pct else f"{r[key]:.2g}"


def _rows(case: dict, n: int) -> dict | None:
    return next((r for r in case["rows"] if r["n"] == n), None)


def shallow_validation_table() -> str:
    """The solver's validation cases, both schemes, from the shallow-water bench run."""
    res, machine = _shallow()
    v = res["validation"]
    h, k = (v[s] for s in SHALLOW_SCHEMES)
    rows = ["| case | bound (tests) | hydrostatic | kp07 reference |", "| --- | --- | --- | --- |"]

    def lake(r: dict) -> str:
        e = max(r["dw"], r["dhu"], r["dhv"])
        return "0 (exact)" if e == 0.0 else f"{e:.1e}"

    rows.append(f"| lake at rest over a submerged bump (0.4 m bump, 0.6 m lake), 16 x 16, 10^4 sub-steps: "
                f"max(abs(w - w0), abs(hu), abs(hv)) | <= 1e-12 | {lake(h['lake_wet'])} | {lake(k['lake_wet'])} |")
    rows.append(f"| lake at rest over an emerged bump (crest 0.15 m above a 0.25 m lake), 10^4 sub-steps | <= 1e-10 | "
                f"{lake(h['lake_emerged'])} | {lake(k['lake_emerged'])} |")
    for case, label, bound in (("ritter", "Ritter dry-bed dam break, h_l = 0.005 m, 10 m, t = 6 s (SWASHES 4.1.2)", "<= 1 %"),
                               ("dam_break_slope", "dam break on a bed of slope 0.05, h_l = 0.01 m, dam at 4 m, t = 3 s "
                                "(Ritter in the falling frame, Mangeney et al. 2000), x >= 3.5 m", "<= 1 %")):
        ns = [r["n"] for r in h[case]["rows"]]

        def series(c: dict) -> str:
            cells = []
            for n in ns:
                r = _rows(c, n)
                cells.append(_err(r) + ("" if r is None or "blew_up" in r else f" ({r['front_error_dx']:+.1f} dx)"))
            return ", ".join(cells)

        rows.append(f"| {label}: L1(h) relative (front: the 1 % h_l contour against the exact one), N = "
                    f"{', '.join(map(str, ns))} | {bound} at N = 400, front within 3 dx | {series(h[case])} | {series(k[case])} |")
        rows.append(f"| the same: observed order | >= 0.7 | {h[case].get('order', float('nan')):.2f} | "
                    f"{k[case].get('order', float('nan')):.2f} |")

        def tip(c: dict) -> str:
            cells = []
            for n in ns:
                r = _rows(c, n)
                cells.append("-" if r is None else "blown up" if "blew_up" in r
                             else f"{r['tip_error_dx']:+.0f} dx, {r['substeps']} sub-steps")
            return ", ".join(cells)

        rows.append(f"| the same: tip (the last cell deeper than 1e-6 m past the exact tip), sub-steps to t_end | | "
                    f"{tip(h[case])} | {tip(k[case])} |")
    ns = [r["n"] for r in h["thacker"]["rows"]]

    def thacker(c: dict, key: str, pct: bool) -> str:
        return ", ".join(_err(_rows(c, n), key, pct) for n in ns)

    rows.append(f"| Thacker's planar surface in a paraboloid (SWASHES 4.2.2), one period, N = {', '.join(map(str, ns))}: "
                f"L1(h) relative | falls with N | {thacker(h['thacker'], 'l1', True)} | {thacker(k['thacker'], 'l1', True)} |")
    rows.append(f"| the same: observed order | >= 0.7 | {h['thacker'].get('order', float('nan')):.2f} | "
                f"{k['thacker'].get('order', float('nan')):.2f} |")
    rows.append(f"| Thacker: error of the water's mean velocity, m/s | falls with N | "
                f"{thacker(h['thacker'], 'velocity_error', False)} | {thacker(k['thacker'], 'velocity_error', False)} |")
    rows.append(f"| wet/dry sloshing basin, closed walls, 2 s: relative volume change | <= 1e-13 | "
                f"{_err(h['mass_closed_walls'], 'mass_error', False)} | {_err(k['mass_closed_walls'], 'mass_error', False)} |")
    rows.append(f"\n`{SHALLOW_BENCH}`: {res['mode']} mode, {machine.get('cpu_model', '?')}, "
                f"{machine.get('date', '?')}. The tests (`tests/test_shallow_water.py`) also check random source depths "
                "over the emerged ridge (no negative depth) and the scene at rest (water to 1e-10, the ball at its draft).")
    return "\n".join(rows)


def shallow_speed_table() -> str:
    """The solver's and the scene's speed, both schemes, and the ball's neglected effect."""
    res, machine = _shallow()
    sp, env = res["speed"], res["env"]
    h, k = sp["hydrostatic"], sp["kp07"]
    rows = [f"| measure ({res['grid'][0]} x {res['grid'][1]}, Table 5 grid) | hydrostatic | kp07 reference |",
            "| --- | --- | --- |",
            f"| solver sub-steps/s, one simulation, one core, the scripted flood | **{h['substeps_per_s_median']:.0f}** "
            f"(windows {min(h['substeps_per_s']):.0f}-{max(h['substeps_per_s']):.0f}) | {k['substeps_per_s_median']:.0f} "
            f"({min(k['substeps_per_s']):.0f}-{max(k['substeps_per_s']):.0f}) |",
            f"| ratio, median of the window pairs | **{sp['ratio_median']:.2f}x** | |",
            f"| sub-steps per env step (dt {res['dt']:g} s), the flood: mean / max | {h['substeps_per_env_step_mean']:.1f} / "
            f"{h['substeps_per_env_step_max']} | {k['substeps_per_env_step_mean']:.1f} / {k['substeps_per_env_step_max']} |"]
    ms = h["ms_per_substep"]
    rows.append(f"| ms per sub-step: sweeps (both stages) / updates / whole advance | {ms['fluxes']:.3f} / {ms['update']:.3f} / "
                f"{ms['advance']:.3f} | |")
    for label, key in (("env steps/s, one simulation, one core", "single"),
                       ("env steps/s in aggregate, batch of {b}, one core", "batch_one_thread"),
                       ("env steps/s in aggregate, batch of {b}, {t} cores", "batch_all_threads")):
        r = env["hydrostatic"][key]
        rows.append(f"| {label.format(b=r['batch'], t=r['threads'])} | {r['env_steps_per_s_median']:.1f} | "
                    f"{env['kp07'][key]['env_steps_per_s_median']:.1f} |")
    rows.append(f"| batch: {env['hydrostatic']['batch_all_threads']['threads']} cores over one (median of window ratios) | "
                f"{env['hydrostatic']['batch_threads_over_one']:.2f}x | {env['kp07']['batch_threads_over_one']:.2f}x |")
    be = res["ball_effect"]
    rows.append(f"| ball: mean depression over its footprint | {be['footprint_depression_m']:.4f} m "
                f"({100 * be['depression_over_initial_depth']:.1f} % of D_init) | |")
    rows.append(f"| ball: largest momentum / the water's, scripted episode | {be['max_ball_over_water_momentum']:.1e} | |")
    ev = res["evaluation"]
    for name in ("scripted", "random"):
        r = ev[name]
        s = r["success"]
        rows.append(f"| {name}, {ev['grid'][0]} x {ev['grid'][1]}, {r['episodes']} seeded episodes (seeds 0..), "
                    f"{r['steps'][0]:.1f} steps on average: success [95 % Wilson] | {s[0]:.2f} [{s[1]:.2f}, {s[2]:.2f}] "
                    f"({r['successes']}/{r['episodes']}) | |")
    la0, la1 = res["load_average_start"][0], res["load_average_end"][0]
    rows.append(f"\n`{SHALLOW_BENCH}`: {machine.get('cpu_model', '?')}, {machine.get('cores', '?')} cores, "
                f"{machine.get('date', '?')}; numba {res['threads_available']} threads; one-minute load average "
                f"{la0:.1f} at the start and {la1:.1f} at the end.")
    return "\n".join(rows)


def shallow_kappa_table() -> str:
    """The desingularisation depth under the full flood and its drain, each grid."""
    res, machine = _shallow()
    kp = res["kappa"]
    rows = ["| kappa (m) | grid | largest speed, cells deeper than 1 mm (m/s) | most sub-steps in an env step | "
            "scripted success (training grid) |", "| --- | --- | --- | --- | --- |"]
    for grid, rs in kp["grids"].items():
        for r in rs:
            if "blew_up" in r:
                rows.append(f"| {r['kappa']:g} | {grid} | blew up ({r['blew_up']}) | | |")
                continue
            succ = r.get("scripted_success")
            rows.append(f"| {r['kappa']:g} | {grid} | {r['max_speed']:.2f} | {r['max_substeps']} | "
                        f"{_cell(succ, 2) if succ else ''} |")
    ep = res["evaluation"]["scripted"]["episodes"]
    rows.append(f"\nEvery source at 0.75 m for {kp['flood_steps']} env steps, then at 0.2 m for {kp['drain_steps']}, "
                f"one core; scripted success over {ep} seeded episodes (seeds 0..{ep - 1}, 100 steps). "
                f"`{SHALLOW_BENCH}` ({machine.get('cpu_model', '?')}, {machine.get('date', '?')}).")
    return "\n".join(rows)


SHALLOW_TARGETS = "docs/results/shallow_water/targets.json"
"""``tools/shallow_targets.py``: each shallow-water controller on each test episode's target, fresh and trained on."""


def shallow_controllers_table() -> str:
    """Every controller on fresh targets and on the training targets, sampled and mean actions."""
    d = json.loads((ROOT / SHALLOW_TARGETS).read_text())
    rows = ["| controller | fresh targets: success | crossing distance (m) | training targets: success | crossing distance (m) |",
            "| --- | --- | --- | --- | --- |"]
    for name, sets in d["controllers"].items():
        cells = []
        for which in ("fresh", "training"):
            sm = sets[which]["summary"]
            n = sum(e["success"] for e in sets[which]["episodes"])
            cells += [f"{_cell(sm['success'], 2)} ({n:.0f}/{d['episodes']})",
                      _cell(sm["cross_distance"]) if "cross_distance" in sm else "no crossing"]
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
    m = d["machine"]
    rows.append(f"\n{d['protocol']}; grid {d['grid'][0]} x {d['grid'][1]} ({m.get('cpu_model', '?')}, {m.get('date', '?')}; "
                f"`{SHALLOW_TARGETS}`).")
    return "\n".join(rows)


def shallow_per_target_table(which: str = "fresh") -> str:
    """Each test episode's target and every controller's crossing distance there (a success in bold)."""
    d = json.loads((ROOT / SHALLOW_TARGETS).read_text())
    names = list(d["controllers"])
    rows = ["| episode | target (x*, y*) m | " + " | ".join(names) + " |", "| --- | --- |" + " --- |" * len(names)]
    first = d["controllers"][names[0]][which]["episodes"]
    for k, e in enumerate(first):
        cells = []
        for name in names:
            ep = d["controllers"][name][which]["episodes"][k]
            if ep.get("cross_distance") is None:
                cells.append("no crossing")
            else:
                v = f"{ep['cross_distance']:.3f}"
                cells.append(f"**{v}**" if ep["success"] else v)
        rows.append(f"| {d['seed'] + k} | ({e['target'][0]:.2f}, {e['target'][1]:.2f}) | " + " | ".join(cells) + " |")
    rows.append(f"\n|y - y*| at the crossing of x*, m; **bold**: within the success tolerance (0.15 m). "
                f"{'Fresh targets (drawn from each episode seed)' if which == 'fresh' else 'Training targets'}; "
                f"`{SHALLOW_TARGETS}`.")
    return "\n".join(rows)


WINWIN_STUDY = "docs/results/games/winwin_study"
"""The win-win training options compared at a short budget: ``study.json`` (each arm's command) and each arm's metrics.csv."""


def winwin_study_table() -> str:
    """Each arm's validation evaluations (self-play and the learned left player with the scripted
    right one, crossings an episode) and its rollouts' crossings over the last 10 iterations."""
    d = json.loads((ROOT / WINWIN_STUDY / "study.json").read_text())
    rows = ["| arm | training reward | iteration | self-play crossings, sampled | mean action | self-play steps, sampled | "
            "with the scripted right player: crossings, sampled | rollouts' crossings, last 10 iterations |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    import csv

    for arm in d["arms"]:
        recs = list(csv.DictReader((ROOT / WINWIN_STUDY / arm["metrics"]).open()))
        last = [float(r["rollout/crossings"]) for r in recs[-10:]]
        evals = [r for r in recs if r.get("eval/crossings")]
        for r in evals:
            def c(key: str) -> str:
                return f"{float(r[key]):.2f} [{float(r[key + '_low']):.2f}, {float(r[key + '_high']):.2f}]"
            rows.append(f"| {arm['name']} | {arm['reward']} | {r['iteration']} | {c('eval/crossings')} | "
                        f"{c('eval_mean/crossings')} | {float(r['eval/steps']):.0f} | {c('eval/h2h_crossings')} | "
                        + (f"{sum(last) / len(last):.3f} (iterations {recs[-10]['iteration']}-{recs[-1]['iteration']}) |"
                           if r is evals[-1] else " |"))
    m = d["machine"]
    rows.append(f"\n{d['protocol']} ({m.get('cpu_model', '?')}, {m.get('date', '?')}; `{WINWIN_STUDY}/study.json`).")
    return "\n".join(rows)


ZEROSUM_LEAGUE = "docs/results/games/zerosum_learn/league.json"
"""Each zero-sum run's final policy against its earlier policies (``fluidrl play ... opponent=<policy>``)."""


def league_table() -> str:
    """The final policy's share of points won against each earlier policy of its run."""
    d = json.loads((ROOT / ZEROSUM_LEAGUE).read_text())
    its = sorted({int(k) for r in d["seeds"].values() for k in r})
    rows = ["| seed | " + " | ".join(f"won against iteration {k}" for k in its) + " |", "| --- |" + " --- |" * len(its)]
    for seed, r in d["seeds"].items():
        rows.append(f"| {seed} | " + " | ".join(_cell(r[str(k)]["won"], 2) if str(k) in r else "" for k in its) + " |")
    nj = d["no_jet"]["summary"]
    rows.append(f"\nNo jet on the same test episodes (`{d['no_jet']['command']}`): rally {_cell(nj['rally'])} steps, "
                f"so 1.5 x is {1.5 * nj['rally'][0]:.1f}.")
    m = d["machine"]
    rows.append(f"\n{d['protocol']} ({m.get('cpu_model', '?')}, {m.get('date', '?')}; `{ZEROSUM_LEAGUE}`).")
    return "\n".join(rows)


TABLES = {"README.md": {"learned": learned_table},
          "docs/training.md": {"balance_smoke_ball_seeds": lambda: seeds_table("balance_smoke_ball"),
                               "balance_smoke_cross_seeds": lambda: seeds_table("balance_smoke_cross", ("spin_error",)),
                               "balance_smoke_cross_spins": lambda: spins_table("balance_smoke_cross"),
                               "pendulum": pendulum_table},
          "docs/shallow_water.md": {"shallow_water_seeds": lambda: seeds_table("shallow_water",
                                                                             ("targets_success", "cross_distance")),
                                    "shallow_water_controllers": shallow_controllers_table,
                                    "shallow_water_targets": shallow_per_target_table,
                                    "shallow_validation": shallow_validation_table,
                                    "shallow_speed": shallow_speed_table,
                                    "shallow_kappa": shallow_kappa_table},
          "docs/games.md": {"winwin_study": winwin_study_table,
                            "winwin_seeds": lambda: seeds_table("ballgame_winwin", ("h2h_crossings", "fell", "steps")),
                            "zerosum_seeds": lambda: seeds_table("ballgame_zerosum", ("h2h_won", "crossings", "server_won")),
                            "zerosum_league": league_table},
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
