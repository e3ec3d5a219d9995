"""The ``shallow_water`` bench case (``docs/shallow_water.md``): the hydrostatic scheme against the
plain KP07 reference (``scene.numerics.scheme``) in one run.

1. Speed at the scene's grid under the scripted flood (the solver's busy regime), one core:
   solver sub-steps per second, the two schemes' timing windows alternating (medians and the
   median of the pairs' ratios), sub-steps per env step, and the hydrostatic scheme's time by
   stage.
2. Env steps per second of the scene: one simulation on one core, and a batch (``bench.batch``)
   on one core and on every core (numba's thread count), per scheme.
3. The validation cases of ``fluidrl.bench.shallow_cases`` for both schemes: the lake at rest
   (fully wet, and with the bump emerged), the dry-bed dam break (Ritter) and its inclined-bed form
   with their observed orders, Thacker's paraboloid with its order, mass with closed walls. A
   scheme that blows up on a case is recorded so (``"blew_up"``).
4. The size of the ball's neglected effect on the water, and the scripted baseline against random
   actions over seeded episodes on the training grid.
"""

from __future__ import annotations

import dataclasses
import os
import time

import numba
import numpy as np

from fluidrl.bench import shallow_cases as sc
from fluidrl.scenes import build_scene
from fluidrl.scenes.env import random_controller
from fluidrl.scenes.evaluate import evaluate
from fluidrl.scenes.scripted import scripted_controller
from fluidrl.solver.shallow import BlowUp

SCHEMES = ("hydrostatic", "kp07")


def _with(cfgs, scheme: str | None = None, nx: int | None = None, ny: int | None = None, steps: int | None = None):
    """The typed (scene, reward, solver) configs with the scheme, grid or episode length replaced."""
    scene, reward, solver = cfgs
    if scheme is not None:
        scene = dataclasses.replace(scene, numerics=dataclasses.replace(scene.numerics, scheme=scheme))
    if steps is not None:
        scene = dataclasses.replace(scene, steps=steps)
    if nx is not None:
        solver = dataclasses.replace(solver, nx=nx, ny=ny)
    return scene, reward, solver


def _flooded(cfgs, batch: int, steps: int):
    """A scene after ``steps`` env steps of the scripted flood (the solver's busy regime)."""
    s = build_scene(*cfgs, batch=batch)
    s.reset(np.arange(batch), list(range(batch)))
    for _ in range(steps):
        s.step(s.scripted_action())
    return s


def _threads(n: int) -> None:
    if numba.get_num_threads() != n:
        numba.set_num_threads(n)


def _speed(cfgs, windows: int, window_s: float) -> dict:
    """Sub-steps per second of one simulation under the flood, the schemes' windows alternating."""
    _threads(1)
    sims = {}
    for scheme in SCHEMES:
        s = _flooded(_with(cfgs, scheme), 1, 10)
        s.sim.source_depth[:] = s.config.source_max
        s.sim.step(s.dt)
        sims[scheme] = s
    rates = {k: [] for k in SCHEMES}
    counts = {k: [] for k in SCHEMES}
    sims["hydrostatic"].sim.reset_stage_seconds()
    stage_steps = 0
    for _ in range(windows):
        for scheme, s in sims.items():
            n = 0
            t0 = time.perf_counter()
            while time.perf_counter() - t0 < window_s:
                k = int(s.sim.step(s.dt)[0])
                n += k
                counts[scheme].append(k)
                if scheme == "hydrostatic":
                    stage_steps += k
            rates[scheme].append(n / (time.perf_counter() - t0))
    stages = {name: float(v[0]) for name, v in sims["hydrostatic"].sim.stage_seconds().items()}
    ratio = [a / b for a, b in zip(rates["hydrostatic"], rates["kp07"], strict=True)]
    out = {"threads": 1, "windows": windows, "window_s": window_s, "ratio_median": float(np.median(ratio))}
    for scheme in SCHEMES:
        out[scheme] = {"substeps_per_s_median": float(np.median(rates[scheme])), "substeps_per_s": rates[scheme],
                       "substeps_per_env_step_mean": float(np.mean(counts[scheme])),
                       "substeps_per_env_step_max": int(np.max(counts[scheme]))}
    out["hydrostatic"]["ms_per_substep"] = {name: 1e3 * v / max(stage_steps, 1) for name, v in stages.items()}
    return out


def _env_rates(cfgs, batch: int, threads: int, windows: int, steps: int = 5) -> dict:
    """Env steps per second (all members) of the scene under the scripted controller: one
    simulation on one thread, and the batch on one thread and on ``threads``, the three stepping in
    alternating windows of ``steps`` env steps (so a load that comes and goes on the machine falls
    on all three); medians, and the median of the windows' batch ratios."""
    runs = {"single": (1, 1), "batch_one_thread": (batch, 1), "batch_all_threads": (batch, threads)}
    scenes = {}
    for key, (b, _) in runs.items():
        s = build_scene(*cfgs, batch=b)
        s.reset(np.arange(b), list(range(b)))
        scenes[key] = s
    rates = {k: [] for k in runs}
    counts = {k: [] for k in runs}
    for w in range(windows + 1):
        for key, (b, th) in runs.items():
            _threads(th)
            s = scenes[key]
            t0 = time.perf_counter()
            for _ in range(steps):
                s.step(s.scripted_action())
                counts[key].append(s.substeps.copy())
                if s.done.any():
                    s.reset(np.flatnonzero(s.done))
            if w > 0:                   # the first window compiles and warms up
                rates[key].append(steps * b / (time.perf_counter() - t0))
    out = {}
    for key, (b, th) in runs.items():
        out[key] = {"batch": b, "threads": th, "env_steps_per_s_median": float(np.median(rates[key])),
                    "env_steps_per_s": rates[key], "substeps_per_env_step_mean": float(np.concatenate(counts[key]).mean())}
    out["batch_threads_over_one"] = float(np.median(np.array(rates["batch_all_threads"])
                                                    / np.array(rates["batch_one_thread"])))
    return out


def _what_blew_up(exc: BlowUp) -> str:
    # "blow-up in scene ... (t = ..., batch member b): <what>; state not dumped" -> <what>
    return str(exc).split("; ")[0].rsplit("): ", 1)[-1].strip()


def _guard(fn, *args, **kw) -> dict:
    """fn's result, or {"blew_up": message} when the scheme blows up on the case."""
    try:
        return fn(*args, **kw)
    except BlowUp as exc:
        return {"blew_up": _what_blew_up(exc)}


def _study(fn, ns, scheme: str, **kw) -> dict:
    rows = []
    for n in ns:
        r = _guard(fn, n, scheme, **kw)
        r["n"] = n
        rows.append(r)
        if "blew_up" in r:
            break
    out = {"rows": rows}
    good = [r for r in rows if "blew_up" not in r]
    if len(good) >= 2:
        out["order"] = sc.observed_order([r["n"] for r in good], [r["l1"] for r in good])
    return out


def _validation(full: bool) -> dict:
    ns_1d = (100, 200, 400, 800) if full else (100, 200, 400)
    ns_2d = (25, 50, 100, 200) if full else (25, 50, 100)
    out = {}
    for scheme in SCHEMES:
        row = {"lake_wet": sc.lake_at_rest(scheme, 0.6), "lake_emerged": sc.lake_at_rest(scheme, 0.25),
               "ritter": _study(sc.dam_break, ns_1d, scheme),
               "dam_break_slope": _study(sc.dam_break, ns_1d, scheme, slope=0.05),
               "mass_closed_walls": _guard(sc.sloshing_mass, scheme)}
        # the reference's Thacker runs take ~10x the sub-steps (its thin layers' speeds): one N fewer
        row["thacker"] = _study(sc.thacker, ns_2d if scheme == "hydrostatic" else ns_2d[:-1], scheme)
        out[scheme] = row
    return out


def _ball_effect(cfgs) -> dict:
    """The ball's displaced volume over its footprint, and its momentum against the water's during
    a scripted episode (the most it could hand the water)."""
    scene = cfgs[0]
    ball = scene.ball
    v_sub = ball.density_ratio * ball.volume
    s = build_scene(*cfgs, batch=1)
    s.reset([0], [0])
    ratio = []
    for _ in range(scene.steps):
        res = s.step(s.scripted_action())
        p_ball = ball.density_ratio * ball.volume * np.linalg.norm(s.ball_state[0, 3:])
        p_water = np.hypot(s.sim.hu[0].sum(), s.sim.hv[0].sum()) * s.sim.dx * s.sim.dy
        ratio.append(p_ball / max(p_water, 1e-12))
        if res.terminated[0] or res.truncated[0]:
            break
    return {"displaced_volume_m3": v_sub, "footprint_depression_m": v_sub / (np.pi * ball.radius**2),
            "depression_over_initial_depth": v_sub / (np.pi * ball.radius**2) / scene.initial_depth,
            "max_ball_over_water_momentum": float(max(ratio))}


def _evaluation(cfgs, episodes: int, steps: int) -> dict:
    """Scripted against random actions over ``episodes`` seeded episodes (seeds 0 ..) on the
    training grid (half the paper's), episodes truncated at ``steps`` env steps."""
    scene, _, solver = cfgs
    nx, ny = solver.nx // 2, solver.ny // 2
    g = _with(cfgs, nx=nx, ny=ny, steps=steps)
    row = {}
    for name in ("scripted", "random"):
        esc = build_scene(*g, batch=episodes)
        ctrl = scripted_controller(esc) if name == "scripted" else random_controller(1)
        t0 = time.perf_counter()
        ev = evaluate(esc, [ctrl], seed=0)
        row[name] = {"episodes": episodes, "steps": steps, "wall_s": time.perf_counter() - t0,
                     "successes": int(sum(e["success"] for e in ev.episodes)),
                     "crossed": int(sum(e["crossed"] for e in ev.episodes)),
                     **{k: list(v) for k, v in ev.summary.items()}}
    return {"grid": [nx, ny], **row}


KAPPAS = (1e-6, 1e-4, 1e-3, 1e-2)
"""The desingularisation depths the ``kappa`` study compares (the scene's is 1e-2 m)."""


def _kappa(cfgs, episodes: int, flood_steps: int = 125, drain_steps: int = 125) -> dict:
    """What ``scene.numerics.kappa`` the scene needs, per depth in :data:`KAPPAS`, on the training
    grid (half the paper's) and the paper's, one core: every source at ``source_max`` for
    ``flood_steps`` env steps (the flood over the dry crest), then at ``source_min`` for
    ``drain_steps`` (the films left on the crest drain): the largest |u|, |v| of the
    desingularised velocity over cells deeper than 1 mm (the thin layers' speeds), the most
    sub-steps in one env step, a blow-up if there is one; and the scripted controller's success
    over ``episodes`` seeded episodes on the training grid (100 steps)."""
    scene, reward, solver = cfgs
    _threads(1)
    out: dict = {"flood_steps": flood_steps, "drain_steps": drain_steps, "grids": {}}
    for nx, ny in ((solver.nx // 2, solver.ny // 2), (solver.nx, solver.ny)):
        rows = []
        for kappa in KAPPAS:
            sc_, rw, so = _with(cfgs, nx=nx, ny=ny)
            sc_ = dataclasses.replace(sc_, numerics=dataclasses.replace(sc_.numerics, kappa=kappa))
            row: dict = {"kappa": kappa}
            try:
                s = build_scene(sc_, rw, so, batch=1)
                s.reset([0], [0])
                speed, most = 0.0, 0
                t0 = time.perf_counter()
                for k in range(flood_steps + drain_steps):
                    s.sim.source_depth[:] = sc_.source_max if k < flood_steps else sc_.source_min
                    most = max(most, int(s.sim.step(s.dt)[0]))
                    u, v = s.sim.velocity()
                    wet = s.sim.depth > 1e-3
                    if wet.any():
                        speed = max(speed, float(np.max(np.hypot(u, v)[wet])))
                row.update(max_speed=speed, max_substeps=most, wall_s=time.perf_counter() - t0)
            except BlowUp as exc:
                row["blew_up"] = _what_blew_up(exc)
            if nx == solver.nx // 2:
                g = (dataclasses.replace(sc_, steps=100), rw, so)
                esc = build_scene(*g, batch=episodes)
                try:
                    ev = evaluate(esc, [scripted_controller(esc)], seed=0)
                    row["scripted_success"] = list(ev.summary["success"])
                except BlowUp as exc:
                    row["scripted_blew_up"] = _what_blew_up(exc)
            rows.append(row)
        out["grids"][f"{nx}x{ny}"] = rows
    return out


def case_shallow_water(bench, cfgs, full: bool) -> dict:
    """Args: bench (BenchConfig), cfgs the typed (scene, reward, solver) of conf/scene/shallow_water.yaml."""
    scene, reward, solver = cfgs
    threads = numba.get_num_threads()
    out: dict = {"grid": [solver.nx, solver.ny], "dt": solver.dt, "threads_available": threads,
                 "load_average_start": list(os.getloadavg())}
    out["speed"] = _speed(cfgs, bench.windows, 2.0 if full else 1.0)
    out["env"] = {scheme: _env_rates(_with(cfgs, scheme), bench.batch, threads, bench.windows) for scheme in SCHEMES}
    _threads(1)
    out["validation"] = _validation(full)
    _threads(threads)
    out["ball_effect"] = _ball_effect(cfgs)
    out["evaluation"] = _evaluation(cfgs, bench.scene_episodes if full else 4, 100)
    out["kappa"] = _kappa(cfgs, bench.scene_episodes if full else 4)
    _threads(threads)
    out["load_average_end"] = list(os.getloadavg())
    return out


def _fmt_err(r: dict, key: str = "l1") -> str:
    return r["blew_up"] if "blew_up" in r else f"{r[key]:.2e}"


def shallow_table(res: dict):
    from rich.table import Table

    t = Table(title=f"shallow_water ({res['grid'][0]} x {res['grid'][1]}, env dt {res['dt']:g} s): "
                    "hydrostatic | kp07 reference")
    t.add_column("measure")
    t.add_column("hydrostatic", justify="right")
    t.add_column("kp07", justify="right")
    sp = res["speed"]
    t.add_row("solver sub-steps/s, flood, one core (median of alternating windows)",
              f"{sp['hydrostatic']['substeps_per_s_median']:.0f}", f"{sp['kp07']['substeps_per_s_median']:.0f}")
    t.add_row("  ratio hydrostatic / kp07 (median of window pairs)", f"{sp['ratio_median']:.2f}x", "")
    t.add_row("sub-steps per env step, flood (mean / max)",
              *[f"{sp[k]['substeps_per_env_step_mean']:.1f} / {sp[k]['substeps_per_env_step_max']}" for k in SCHEMES])
    ms = sp["hydrostatic"]["ms_per_substep"]
    t.add_row("hydrostatic ms per sub-step: fluxes / update / advance",
              f"{ms['fluxes']:.3f} / {ms['update']:.3f} / {ms['advance']:.3f}", "")
    for label, key in (("env steps/s, one simulation, one core", "single"),
                       ("env steps/s, batch, one core", "batch_one_thread"),
                       ("env steps/s, batch, all cores", "batch_all_threads")):
        r = res["env"]["hydrostatic"][key]
        t.add_row(f"{label} (B = {r['batch']}, {r['threads']} thr.)",
                  *[f"{res['env'][k][key]['env_steps_per_s_median']:.1f}" for k in SCHEMES])
    t.add_row("  batch: all cores over one (median of window ratios)",
              *[f"{res['env'][k]['batch_threads_over_one']:.2f}x" for k in SCHEMES])
    v = res["validation"]
    for case, label in (("lake_wet", "lake at rest, wet, 1e4 sub-steps: max |dw|,|hu|,|hv|"),
                        ("lake_emerged", "lake at rest, emerged bump, 1e4 sub-steps")):
        t.add_row(label, *[f"{max(v[k][case]['dw'], v[k][case]['dhu'], v[k][case]['dhv']):.1e}" for k in SCHEMES])
    for case, label in (("ritter", "Ritter dam break L1(h)"), ("dam_break_slope", "dam break, bed slope 0.05, L1(h)"),
                        ("thacker", "Thacker paraboloid, 1 period, L1(h)")):
        ns = sorted({r["n"] for k in SCHEMES for r in v[k][case]["rows"]})
        for n in ns:
            cells = []
            for k in SCHEMES:
                r = next((r for r in v[k][case]["rows"] if r["n"] == n), None)
                cells.append("-" if r is None else _fmt_err(r) + (f" ({r['front_error_dx']:+.1f} dx)"
                                                                   if "front_error_dx" in r else ""))
            t.add_row(f"{label}, N = {n}" + (" (front)" if case != "thacker" else ""), *cells)
        t.add_row(f"{label}: observed order", *[f"{v[k][case].get('order', float('nan')):.2f}" for k in SCHEMES])
    t.add_row("mass, closed walls, wet/dry sloshing (relative)", *[_fmt_err(v[k]["mass_closed_walls"], "mass_error")
                                                                     for k in SCHEMES])
    be = res["ball_effect"]
    t.add_row("ball: mean depression over its footprint, m", f"{be['footprint_depression_m']:.4f} "
              f"({100 * be['depression_over_initial_depth']:.1f} % of D_init)", "")
    t.add_row("ball: max momentum / water momentum", f"{be['max_ball_over_water_momentum']:.2e}", "")
    ev = res["evaluation"]
    for name in ("scripted", "random"):
        r = ev[name]
        s = r.get("success", [float("nan")] * 3)
        t.add_row(f"{ev['grid'][0]}x{ev['grid'][1]} {name}: success over {r['episodes']} episodes [95 %]",
                  f"{s[0]:.2f} [{s[1]:.2f}, {s[2]:.2f}]", "")
    kp = res.get("kappa")
    for grid, rows in (kp or {}).get("grids", {}).items():
        for r in rows:
            cell = (r["blew_up"] if "blew_up" in r else
                    f"|u| <= {r['max_speed']:.2f} m/s, <= {r['max_substeps']} sub-steps"
                    + (f", scripted {r['scripted_success'][0]:.2f}" if "scripted_success" in r else ""))
            t.add_row(f"kappa {r['kappa']:g} m, {grid}, flood then drain", cell, "")
    return t
