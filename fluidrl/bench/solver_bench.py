"""``fluidrl bench``: the solver's run time against its error, on the validation cases and the
paper's smoke jet scene. Prints a table, writes ``bench.json``, ``bench_pareto.png`` and a Rerun
recording of the smoke jet scene into the run directory.

Timing: each measurement runs ``warmup_steps`` first (compilation, caches), then ``windows``
windows of ``window_steps`` steps; the median window is reported. Speed lives here, never in tests.
"""

from __future__ import annotations

import dataclasses
import itertools
import statistics
import time
from pathlib import Path

import numba
import numpy as np

from fluidrl.atomic import atomic_path, write_json_atomic
from fluidrl.bench import cases
from fluidrl.bench.config import BenchConfig
from fluidrl.runtime import machine
from fluidrl.solver import BatchSolver, FlowSpec, SolverConfig


def _variant(base: SolverConfig, **kw) -> SolverConfig:
    pressure = dict(kw.pop("pressure", {}))
    viscosity = dict(kw.pop("viscosity", {}))
    cfg = dataclasses.replace(base, **kw)
    if pressure:
        cfg = dataclasses.replace(cfg, pressure=dataclasses.replace(cfg.pressure, **pressure))
    if viscosity:
        cfg = dataclasses.replace(cfg, viscosity=dataclasses.replace(cfg.viscosity, **viscosity))
    return cfg


def _label(cfg: SolverConfig) -> str:
    return (f"{cfg.advection[:3]}/{cfg.pressure.method}/tol{cfg.pressure.tol:g}/{cfg.precision[-2:]}/"
            f"dt{cfg.dt:g}/{cfg.pressure_split[:4]}")


def time_steps(sim: BatchSolver, bench: BenchConfig, phase=None) -> dict:
    """Median steps/s over timing windows of the scripted smoke jet (after warm-up)."""
    cases.run_smoke_jet(sim, max(bench.warmup_steps, 1), phase)
    rates, iters = [], []
    for _ in range(bench.windows):
        t0 = time.perf_counter()
        n_it = 0
        for _ in range(bench.window_steps):
            cases.drive_jet(sim, phase)
            sim.step(1)
            n_it += int(sim.pressure_iterations.mean())
        rates.append(bench.window_steps / (time.perf_counter() - t0))
        iters.append(n_it / bench.window_steps)
    div = float(np.abs(sim.divergence()).max())
    return {"steps_per_s": statistics.median(rates), "steps_per_s_windows": rates,
            "pressure_iterations": statistics.mean(iters), "max_divergence": div,
            "pressure_residual": float(sim.pressure_residual.max())}


def smoke_jet_error(cfg: SolverConfig, reference: np.ndarray, t_end: float) -> float:
    """Relative L2 difference of the cell velocity at t_end against the reference run."""
    sim = BatchSolver(cfg, cases.smoke_jet_flow(), 1)
    cases.run_smoke_jet(sim, round(t_end / cfg.dt))
    vel = sim.cell_velocity()[0]
    return float(np.linalg.norm(vel - reference) / np.linalg.norm(reference))


def _pareto(points: list[tuple[float, float]]) -> list[bool]:
    """True where no other point is both faster (less time) and more accurate (less error)."""
    out = []
    for k, (t, e) in enumerate(points):
        out.append(not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != k))
    return out


def run(bench: BenchConfig, solver: SolverConfig, output_dir: Path, scenes: dict | None = None,
        trainings: dict | None = None, learn: tuple | None = None) -> dict:
    """Run the benchmark; returns the results written to ``bench.json``.

    Args:
        scenes: for the ``scenes`` case, name -> typed (scene, reward, solver) configs (each scene
            has its own solver preset; ``solver`` is the validation cases').
        trainings: for the ``train`` case, network name -> typed training configs
            (``fluidrl.bench.train_bench.case_train``).
        learn: for the ``learn`` case, ``(train_seed, metric, lower_is_better, score)``
            (``fluidrl.bench.learn_bench.case_learn``).
    """
    output_dir = Path(output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    full = bench.mode == "full"
    results: dict = {"mode": bench.mode, "machine": {**machine(), "numba_threads": numba.get_num_threads(),
                                                     "threading_layer": None},
                     "solver": dataclasses.asdict(solver), "cases": {}}
    t_start = time.perf_counter()
    for case in bench.cases:
        print(f"[bench] {case} ...", flush=True)
        if case == "scenes":
            from fluidrl.bench.scene_bench import case_scenes

            # the dict also carries what other cases need (shallow water, the profile's music)
            results["cases"][case] = case_scenes(bench, {k: v for k, v in (scenes or {}).items() if k in bench.scenes},
                                                 full)
            continue
        if case == "train":
            from fluidrl.bench.train_bench import case_train

            results["cases"][case] = case_train(bench, trainings or {}, output_dir)
            continue
        if case == "shallow_water":
            from fluidrl.bench.shallow_bench import case_shallow_water

            results["cases"][case] = case_shallow_water(bench, (scenes or {})["shallow_water"], full)
            continue
        if case == "learn":
            from fluidrl.bench.learn_bench import case_learn

            results["cases"][case] = case_learn(bench, *learn, output_dir)
            continue
        if case == "viscosity":
            from fluidrl.bench.viscosity_bench import case_viscosity, viscosity_plot

            results["cases"][case] = case_viscosity(bench, (scenes or {})["balance_smoke_ball"], full)
            if bench.plot:
                viscosity_plot(results["cases"][case], output_dir / "bench_viscosity.png")
            continue
        if case == "jet_delivery":
            from fluidrl.bench.jet_bench import case_jet_delivery

            results["cases"][case] = case_jet_delivery(bench, solver, full)
            continue
        if case == "profile":
            from fluidrl.bench.profile_bench import case_profile

            results["cases"][case] = case_profile(bench, solver, (scenes or {}).get("music"))
            continue
        results["cases"][case] = CASES[case](bench, solver, output_dir, full)
    try:
        results["machine"]["threading_layer"] = numba.threading_layer()
    except ValueError:
        pass
    results["wall_seconds"] = time.perf_counter() - t_start
    _print_table(results)
    path = write_json_atomic(output_dir / "bench.json", results, indent=1, default=float)
    if bench.plot:
        _plot(results, output_dir / "bench_pareto.png")
    print(f"[bench] wrote {path} ({results['wall_seconds']:.0f} s)")
    return results


# ----------------------------------------------------------------------------------------------
# cases
# ----------------------------------------------------------------------------------------------
def _case_taylor_green(bench, solver, out, full):
    rows = []
    ns = (32, 64, 128, 256) if full else (32, 64)
    methods = ("mgpcg", "mic0pcg") if full else ("mgpcg",)
    precisions = ("float64", "float32") if full else ("float64",)
    cfls = (0.5, 1.0) if full else (0.5,)
    for adv in ("semi_lagrangian", "maccormack"):
        for method in methods:
            for prec in precisions:
                for cfl in cfls:
                    for n in ns:
                        cfg = _variant(solver, advection=adv, precision=prec, pressure={"tol": 1e-8, "method": method})
                        r = cases.taylor_green(cfg, n, cfl=cfl)
                        rows.append({"config": f"{adv[:3]}/{method}/{prec[-2:]}/cfl{cfl:g}/N{n}", "n": n,
                                     "group": (adv, method, prec, cfl), "advection": adv, "method": method,
                                     "precision": prec, "cfl": cfl, "error": r["l2"],
                                     "energy_ratio": r["energy_ratio"], "time": r["seconds_per_sim_second"],
                                     "pressure_iterations": r["pressure_iterations"]})
    _orders(rows)
    return {"metric": "L2 velocity error at t = 2 (nu = 0.01)", "time_unit": "s per simulated s", "rows": rows}


def _orders(rows):
    """Observed order between successive N within each group of otherwise equal configurations."""
    by = {}
    for r in rows:
        by.setdefault(r.pop("group"), []).append(r)
    for group in by.values():
        group.sort(key=lambda r: r["n"])
        for a, b in itertools.pairwise(group):
            b["order"] = float(np.log2(a["error"] / b["error"]))


def _case_cavity(re):
    def run_case(bench, solver, out, full):
        rows = []
        ns = (32, 64, 128) if full else (32,)
        methods = ("mgpcg", "mic0pcg") if full else ("mgpcg",)
        for adv in ("semi_lagrangian", "maccormack"):
            for method in methods:
                for n in ns:
                    cfg = _variant(solver, advection=adv, pressure={"tol": 1e-8, "method": method})
                    r = cases.lid_driven_cavity(cfg, n, re)
                    row = {"config": f"{adv[:3]}/{method}/N{n}", "n": n, "group": (adv, method), "advection": adv,
                           "method": method, "error": r["max_error"], "time": r["seconds_per_sim_second"],
                           "t_steady": r["t_steady"]}
                    if adv == "semi_lagrangian":
                        # numerical viscosity of linear SL ~ U dx / 4 (docs/validation.md): effective Reynolds number
                        row["effective_re"] = 1.0 / (1.0 / re + 0.25 / n)
                    rows.append(row)
        _orders(rows)
        return {"metric": f"max centreline error vs Ghia et al. 1982, Re {re}", "time_unit": "s per simulated s",
                "rows": rows}
    return run_case


def _case_smoke_jet(bench, solver, out, full):
    t_end = 1.0
    ref_cfg = _variant(solver, advection="maccormack", dt=solver.dt / 4, pressure={"tol": 1e-10, "method": "mgpcg"},
                       precision="float64")
    ref = BatchSolver(ref_cfg, cases.smoke_jet_flow(), 1)
    cases.run_smoke_jet(ref, round(t_end / ref_cfg.dt))
    reference = ref.cell_velocity()[0]
    grid = []
    advs = ("semi_lagrangian", "maccormack")
    methods = ("mgpcg", "mic0pcg")
    tols = (1e-4, 1e-6, 1e-8) if full else (1e-6,)
    precs = ("float64", "float32") if full else ("float64",)
    dts = (solver.dt, solver.dt / 2) if full else (solver.dt,)
    for adv in advs:
        for method in methods:
            for tol in tols:
                for prec in precs:
                    for dt in dts:
                        grid.append(_variant(solver, advection=adv, dt=dt, precision=prec,
                                             pressure={"tol": tol, "method": method}))
    rows = []
    for cfg in grid:
        sim = BatchSolver(cfg, cases.smoke_jet_flow(), 1)
        timing = time_steps(sim, bench)
        err = smoke_jet_error(cfg, reference, t_end)
        rows.append({"config": _label(cfg), "advection": cfg.advection, "method": cfg.pressure.method,
                     "tol": cfg.pressure.tol, "precision": cfg.precision, "dt": cfg.dt, "error": err,
                     "time": 1.0 / (timing["steps_per_s"] * cfg.dt), **timing})
        print(f"  {rows[-1]['config']:48s} {timing['steps_per_s']:8.1f} steps/s  it {timing['pressure_iterations']:5.1f}"
              f"  err {err:.3e}", flush=True)
    # what skipping a feature saves (same run, default configuration)
    # (measured before any parallel run: spin-waiting OpenMP workers would share the machine)
    skipped = {}
    base = time_steps(BatchSolver(solver, cases.smoke_jet_flow(), 1), bench)
    base_rate = base["steps_per_s"]
    variants = {
        "density (smoke) off": (solver, cases.smoke_jet_flow(density=False)),
        "viscosity on (nu = 1e-3)": (_variant(solver, viscosity={"nu": 1e-3}), cases.smoke_jet_flow()),
        "pressure_split plain": (_variant(solver, pressure_split="plain"), cases.smoke_jet_flow()),
    }
    for name, (cfg, flow) in variants.items():
        sim = BatchSolver(cfg, flow, 1)
        r = time_steps(sim, bench)
        skipped[name] = {"steps_per_s": r["steps_per_s"], "ratio_to_default": r["steps_per_s"] / base_rate,
                         "stages": sim.stages}
    # batched: B simulations on all cores, in aggregate, for the default configuration
    simb = BatchSolver(solver, cases.smoke_jet_flow(), bench.batch)
    many = time_steps(simb, bench, np.linspace(0.0, 3.0, bench.batch, endpoint=False))
    batched = {"config": _label(solver), "single_steps_per_s": base_rate, "batch": bench.batch,
               "threads": numba.get_num_threads(), "batch_steps_per_s": many["steps_per_s"],
               "aggregate_env_steps_per_s": many["steps_per_s"] * bench.batch,
               "aggregate_over_single": many["steps_per_s"] * bench.batch / base_rate}
    if bench.record:
        _record(solver, out)
    return {"metric": f"relative L2 velocity difference at t = {t_end} s vs MacCormack, dt/4, tol 1e-10",
            "time_unit": "s per simulated s", "rows": rows, "batched": batched, "features": skipped,
            "stages_default": BatchSolver(solver, cases.smoke_jet_flow(), 1).stages}


def _record(solver: SolverConfig, out: Path, flow=None, name: str = "smoke_jet", steps: int = 150) -> None:
    from fluidrl.log.rerun_log import RerunLogger
    from fluidrl.solver.record import log_solver_frame

    sim = BatchSolver(solver, flow if flow is not None else cases.smoke_jet_flow(), 1)
    with RerunLogger(out / f"{name}.rrd", application_id="fluidrl_bench") as log:
        for k in range(steps):
            cases.drive_jet(sim)
            sim.step(1)
            if k % 3 == 0:
                log.set_step(sim.step_count, sim.time)
                sim.diagnostics()
                log_solver_frame(log, sim)


def _time_free(sim: BatchSolver, bench: BenchConfig) -> float:
    """Median steps/s of a simulation without a scripted jet (the adaptive-grid patch estimate)."""
    sim.step(max(bench.warmup_steps, 1))
    rates = []
    for _ in range(bench.windows):
        t0 = time.perf_counter()
        sim.step(bench.window_steps)
        rates.append(bench.window_steps / (time.perf_counter() - t0))
    return statistics.median(rates)


def _single_throughput(bench, solver, flow_of, fluid: str) -> dict:
    """env-steps/s of one simulation of the scene flow_of(body) for the ball and the cross, on one
    core (run before any parallel measurement); returns {shape: figures}."""
    throughput = {}
    for shape, body in (("ball", bench.ball), ("cross", bench.cross)):
        sim = BatchSolver(solver, flow_of(body), 1)
        r = time_steps(sim, bench)
        throughput[shape] = {"single_steps_per_s": r["steps_per_s"], "pressure_iterations": r["pressure_iterations"],
                             "pressure_residual": r["pressure_residual"], "stages": sim.stages}
        print(f"  {fluid}+{shape} {r['steps_per_s']:.0f} steps/s on one core, {r['pressure_iterations']:.1f} PCG it, "
              f"residual <= {r['pressure_residual']:.1e}", flush=True)
    return throughput


def _batched_throughput(bench, solver, flow_of, throughput) -> None:
    """Add the batched aggregate env-steps/s of the ball and the cross (flow_of(body) builds the
    scene) to throughput[shape]. The single simulation and the batch alternate window by window
    and the ratio is the median of the pairs' ratios, so machine noise between the two
    measurements does not enter it."""
    for shape, body in (("ball", bench.ball), ("cross", bench.cross)):
        one = BatchSolver(solver, flow_of(body), 1)
        many = BatchSolver(solver, flow_of(body), bench.batch)
        phase = np.linspace(0.0, 3.0, bench.batch, endpoint=False)
        cases.run_smoke_jet(one, max(bench.warmup_steps, 1))
        cases.run_smoke_jet(many, max(bench.warmup_steps, 1), phase)
        singles, batches = [], []
        for _ in range(bench.windows):
            for sim, rates, ph in ((one, singles, None), (many, batches, phase)):
                t0 = time.perf_counter()
                cases.run_smoke_jet(sim, bench.window_steps, ph)
                rates.append(bench.window_steps / (time.perf_counter() - t0))
        ratios = [b * bench.batch / s for s, b in zip(singles, batches)]
        throughput[shape].update(batch=bench.batch, threads=numba.get_num_threads(),
                                 interleaved_single_steps_per_s=statistics.median(singles),
                                 aggregate_env_steps_per_s=statistics.median(batches) * bench.batch,
                                 aggregate_over_single=statistics.median(ratios),
                                 aggregate_over_single_windows=ratios)


def _case_smoke_body(bench, solver, out, full):
    """Two-way coupled smoke + body: trajectory error against a finer run, env-steps/s of the
    paper's scene with ball and cross, and what an adaptive grid could at best save."""
    t_end = 1.0
    n0 = solver.nx
    aspect = solver.ny / solver.nx
    ref_n = 4 * n0 if full else 2 * n0

    def grid(n, dt, tol=solver.pressure.tol, advection=solver.advection):
        return _variant(solver, nx=n, ny=round(n * aspect), dt=dt, advection=advection, pressure={"tol": tol})

    ref_cfg = grid(ref_n, solver.dt * n0 / ref_n, 1e-8)
    t_ref, y_ref, _ = cases.ball_on_jet(ref_cfg, bench.ball, t_end)
    ns = (n0 // 2, n0, 2 * n0) if full else (n0 // 2, n0)
    rows = []
    advections = ("semi_lagrangian", "maccormack") if full else (solver.advection,)
    for adv, n in itertools.product(advections, ns):
        for dt in sorted({solver.dt, solver.dt * n0 / n}, reverse=True):
            cfg = grid(n, dt, advection=adv)
            t, y, wall = cases.ball_on_jet(cfg, bench.ball, t_end)
            err = float(np.abs(np.interp(t_ref, t, y) - y_ref).max())
            rows.append({"config": f"{adv[:3]}/{n}x{round(n * aspect)}/dt{dt:g}", "n": n, "dt": dt, "advection": adv,
                         "error": err,
                         "error_over_radius": err / bench.ball.radius, "time": wall / t_end,
                         "steps_per_s": round(t_end / dt) / wall})
            print(f"  ball on jet {rows[-1]['config']:22s} max |y - y_ref| {err:.4f} m  {rows[-1]['steps_per_s']:.0f} steps/s",
                  flush=True)
    # env-steps/s of the scene with a moving, firing jet (single runs before any parallel one)
    throughput = _single_throughput(bench, solver, cases.smoke_body_flow, "smoke")
    no_body = time_steps(BatchSolver(solver, cases.smoke_jet_flow(), 1), bench)["steps_per_s"]
    # adaptive grid (Zhu et al. 2013; paper Fig. 3) at best: the whole domain at half resolution
    # plus a fine patch, both as plain uniform solves, ignoring the coupling between them
    coarse = time_steps(BatchSolver(grid(n0 // 2, solver.dt), cases.smoke_body_flow(bench.ball), 1), bench)["steps_per_s"]
    dx = solver.dx
    patches = {}
    for name, (w, h) in {"body": (4 * bench.ball.radius, 4 * bench.ball.radius),
                         "body_and_jet_column": (4 * bench.ball.radius, 8 * bench.ball.radius)}.items():
        nxp, nyp = round(w / dx), round(h / dx)
        pcfg = _variant(solver, nx=nxp, ny=nyp, width=nxp * dx, height=nyp * dx)
        pbody = dataclasses.replace(bench.ball, position=[0.5 * nxp * dx, 0.5 * nyp * dx])
        rate = _time_free(BatchSolver(pcfg, FlowSpec(body=pbody, name="patch"), 1), bench)
        uniform = throughput["ball"]["single_steps_per_s"]
        patches[name] = {"cells": f"{nxp}x{nyp}", "fraction_of_domain": nxp * nyp / (solver.nx * solver.ny),
                         "patch_steps_per_s": rate,
                         "best_case_speedup": (1.0 / uniform) / (1.0 / coarse + 1.0 / rate)}
    # where the flow is active (faster than 10 % of the jet speed) in the paper's scene with the
    # scripted jet: what a fine region must cover if the jet that carries the control is resolved
    sim = BatchSolver(solver, cases.smoke_body_flow(bench.ball), 1)
    speed = sim.flow.jets[0].speed
    shares = []
    for k in range(400):
        cases.drive_jet(sim)
        sim.step(1)
        if k >= 100 and k % 10 == 0:
            vel = sim.cell_velocity()[0]
            shares.append(float((np.hypot(vel[..., 0], vel[..., 1]) > 0.1 * speed).mean()))
    uniform = throughput["ball"]["single_steps_per_s"]
    active = {"median_fraction": float(np.median(shares)), "p90_fraction": float(np.percentile(shares, 90))}
    for key in ("median", "p90"):
        # fine cells at the uniform grid's cost per cell (the patches above run at about that rate)
        active[f"best_case_speedup_{key}"] = 1.0 / (uniform / coarse + active[f"{key}_fraction"])
    adaptive = {"uniform_steps_per_s": uniform, "coarse_steps_per_s": coarse,
                "coarse_grid": f"{n0 // 2}x{round(n0 // 2 * aspect)}", "patches": patches, "active_flow": active}
    _batched_throughput(bench, solver, cases.smoke_body_flow, throughput)
    if bench.record:
        _record(solver, out, cases.smoke_body_flow(bench.ball), "smoke_ball", 200)
        _record(solver, out, cases.smoke_body_flow(bench.cross), "smoke_cross", 200)
    return {"metric": f"max |y - y_ref| (m) of a ball on a jet over {t_end} s vs {ref_n}x{round(ref_n * aspect)}, "
                      f"dt {ref_cfg.dt:g}, tol 1e-8",
            "time_unit": "s per simulated s", "rows": rows, "throughput": throughput,
            "no_body_steps_per_s": no_body, "adaptive_grid": adaptive}


def _case_liquid(bench, solver, out, full):
    """Liquid: the dam break's run time against its front error for each level-set advection
    scheme (with the level set's own volume drift: the measurement behind the free-surface
    choice), env-steps/s of the jet scene with the ball and the cross (push-only on, tol as
    configured), and the volume books over 1000 steps of that scene."""
    from fluidrl.solver.kernels import liquid as lk

    lsolver = cases.liquid_config(solver)
    ref_cells = 64 if full else 48
    # the reference is semi-Lagrangian: MacCormack's fronts do not converge on this problem (below)
    ref = cases.dam_break(_variant(lsolver, advection="semi_lagrangian", pressure={"tol": 1e-8}), ref_cells,
                          t_scaled=(1.0, 1.5, 2.0))
    rows = []
    for adv in ("semi_lagrangian", "maccormack"):
        for cells in ((16, 24, 32, 48) if full else (16, 24, 32)):
            r = cases.dam_break(_variant(lsolver, advection=adv), cells, t_scaled=(1.0, 1.5, 2.0))
            err = abs(r["fronts"][-1] - ref["fronts"][-1])
            sim_seconds = 2.0 * np.sqrt(0.25 / solver.gravity)
            rows.append({"config": f"{adv[:3]}/a={cells} cells", "n": cells, "advection": adv, "error": err,
                         "time": r["seconds"] / sim_seconds, "steps_per_s": r["steps"] / r["seconds"],
                         "level_set_drift": r["level_set_drift"], "front": r["fronts"][-1],
                         "late_front_speed": r["speeds"][-1], "ritter_bound": r["ritter_bound"]})
            print(f"  dam break {rows[-1]['config']:24s} front x/a {r['fronts'][-1]:.3f} (ref {ref['fronts'][-1]:.3f}) "
                  f"level-set drift {100 * r['level_set_drift']:.1f} %  {rows[-1]['steps_per_s']:.0f} steps/s", flush=True)
    throughput = _single_throughput(bench, lsolver, cases.liquid_jet_flow, "liquid")
    no_body_sim = BatchSolver(lsolver, cases.liquid_jet_flow(), 1)
    no_body = time_steps(no_body_sim, bench)["steps_per_s"]
    # liquid fills part of the domain: the same scene as smoke with the same pressure solver
    smoke_mic = time_steps(BatchSolver(_variant(solver, pressure={"method": "mic0pcg"}), cases.smoke_jet_flow(), 1),
                           bench)["steps_per_s"]
    unknowns = float(no_body_sim._n_active[0]) / (solver.nx * solver.ny)
    # the volume books over 1000 steps of the scripted jet with the ball
    sim = BatchSolver(lsolver, cases.liquid_jet_flow(bench.ball), 1)
    v0 = float(sim.liquid_volume()[0])
    vols, pinned, rounds = [], [], []
    for _ in range(1000):
        cases.drive_jet(sim)
        sim.step(1)
        vols.append(float(sim.liquid_stats[0, lk.LS_VOLUME]))
        pinned.append(float(sim.liquid_stats[0, lk.LS_PINNED]))
        rounds.append(float(sim.liquid_stats[0, lk.LS_ROUNDS]))
    st = sim.liquid_stats[0]
    volume = {"initial": v0, "min": min(vols), "max": max(vols), "final": vols[-1], "injected": float(st[lk.LS_INJECTED]),
              "drained": float(st[lk.LS_DRAINED]), "level_set_drift_per_1000_steps": float(st[lk.LS_CORRECTION]),
              "level_set_drift_over_injected": float(st[lk.LS_CORRECTION] / max(st[lk.LS_INJECTED], 1e-12)),
              "books_error": float(vols[-1] - (v0 + st[lk.LS_INJECTED] - st[lk.LS_DRAINED])),
              "push_only_rounds_max": max(rounds), "push_only_pinned_max": max(pinned)}
    _batched_throughput(bench, lsolver, cases.liquid_jet_flow, throughput)
    if bench.record:
        _record(lsolver, out, cases.liquid_jet_flow(bench.ball), "liquid_ball", 200)
    return {"metric": f"|front - front_ref| / a of the dam break at t sqrt(g/a) = 2 vs semi-Lagrangian at {ref_cells} "
                      f"cells across a",
            "time_unit": "s per simulated s", "rows": rows, "throughput": throughput, "no_body_steps_per_s": no_body,
            "smoke_mic0pcg_steps_per_s": smoke_mic, "liquid_unknowns_fraction": unknowns,
            "volume": volume, "reference_front": ref["fronts"][-1]}


CASES = {"taylor_green": _case_taylor_green, "cavity_re100": _case_cavity(100), "cavity_re400": _case_cavity(400),
         "smoke_jet": _case_smoke_jet, "smoke_body": _case_smoke_body, "liquid": _case_liquid}


# ----------------------------------------------------------------------------------------------
# output
# ----------------------------------------------------------------------------------------------
def _print_table(results: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(width=160)
    for case, res in results["cases"].items():
        if case == "scenes":
            from fluidrl.bench.scene_bench import scene_table

            console.print(scene_table(res))
            continue
        if case == "train":
            from fluidrl.bench.train_bench import train_table

            console.print(train_table(res))
            continue
        if case == "shallow_water":
            from fluidrl.bench.shallow_bench import shallow_table

            console.print(shallow_table(res))
            continue
        if case == "learn":
            from fluidrl.bench.learn_bench import learn_table

            console.print(learn_table(res))
            continue
        if case == "viscosity":
            from fluidrl.bench.viscosity_bench import viscosity_table

            console.print(viscosity_table(res))
            continue
        if case == "jet_delivery":
            from fluidrl.bench.jet_bench import jet_table

            console.print(jet_table(res))
            continue
        if case == "profile":
            from fluidrl.bench.profile_bench import profile_table

            console.print(profile_table(res))
            continue
        table = Table(title=f"{case}: {res['metric']}")
        for col in ("config", "error", "order", "time (s/sim s)", "steps/s", "PCG it", "max |div|", "pareto"):
            table.add_column(col)
        marks = _pareto([(r["time"], r["error"]) for r in res["rows"]])
        for r, m in zip(res["rows"], marks):
            table.add_row(r["config"], f"{r['error']:.3e}", f"{r['order']:.2f}" if "order" in r else "",
                          f"{r['time']:.3g}", f"{r['steps_per_s']:.0f}" if "steps_per_s" in r else "",
                          f"{r['pressure_iterations']:.1f}" if "pressure_iterations" in r else "",
                          f"{r['max_divergence']:.1e}" if "max_divergence" in r else "", "*" if m else "")
        console.print(table)
        if "batched" in res:
            b = res["batched"]
            console.print(f"smoke jet {b['config']}: one simulation {b['single_steps_per_s']:.0f} steps/s on one core; "
                          f"batch of {b['batch']} on {b['threads']} threads: {b['aggregate_env_steps_per_s']:.0f} env-steps/s "
                          f"in aggregate ({b['aggregate_over_single']:.2f}x)")
            for name, f in res["features"].items():
                console.print(f"  {name}: {f['steps_per_s']:.0f} steps/s ({f['ratio_to_default']:.2f}x the default)")
        if "throughput" in res:
            fluid = "liquid" if case == "liquid" else "smoke"
            for shape, t in res["throughput"].items():
                console.print(f"{fluid}+{shape}: one simulation {t['single_steps_per_s']:.0f} steps/s on one core "
                              f"({t['pressure_iterations']:.1f} PCG it); batch of {t['batch']} on {t['threads']} threads: "
                              f"{t['aggregate_env_steps_per_s']:.0f} env-steps/s in aggregate "
                              f"({t['aggregate_over_single']:.2f}x, windows interleaved with a single simulation); "
                              f"no body: {res['no_body_steps_per_s']:.0f} steps/s")
        if "smoke_mic0pcg_steps_per_s" in res:
            console.print(f"liquid jet scene without a body {res['no_body_steps_per_s']:.0f} steps/s "
                          f"({100 * res['liquid_unknowns_fraction']:.0f} % of the cells are unknowns) against the smoke "
                          f"jet scene with the same MIC(0)-PCG: {res['smoke_mic0pcg_steps_per_s']:.0f} steps/s")
        if "volume" in res:
            v = res["volume"]
            console.print(f"liquid volume over 1000 steps of the jet scene: {v['min']:.3f}..{v['max']:.3f} m^2 (start "
                          f"{v['initial']:.3f}), injected {v['injected']:.2f}, drained {v['drained']:.2f}; the level "
                          f"set's own drift (put back by the correction) {v['level_set_drift_per_1000_steps']:.3f} m^2 "
                          f"({100 * v['level_set_drift_over_injected']:.1f} % of the injected volume); books error "
                          f"{v['books_error']:.1e} m^2; push-only: <= {v['push_only_rounds_max']:.0f} rounds, "
                          f"<= {v['push_only_pinned_max']:.0f} pinned cells")
        if "adaptive_grid" in res:
            a = res["adaptive_grid"]
            console.print(f"adaptive grid at best: uniform {a['uniform_steps_per_s']:.0f} steps/s; "
                          f"coarse {a['coarse_grid']} {a['coarse_steps_per_s']:.0f} steps/s")
            for name, p in a["patches"].items():
                console.print(f"  + fine patch '{name}' {p['cells']} ({100 * p['fraction_of_domain']:.0f} % of the domain, "
                              f"{p['patch_steps_per_s']:.0f} steps/s alone): best-case speed-up {p['best_case_speedup']:.2f}x")
            f = a["active_flow"]
            console.print(f"  + fine cells wherever the flow is faster than 10 % of the jet speed "
                          f"({100 * f['median_fraction']:.0f} % of the domain, median; {100 * f['p90_fraction']:.0f} % at the "
                          f"90th percentile): best-case speed-up {f['best_case_speedup_median']:.2f}x "
                          f"({f['best_case_speedup_p90']:.2f}x)")


def _plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    results = {**results, "cases": {k: v for k, v in results["cases"].items() if k not in ("scenes", "train", "shallow_water", "profile", "viscosity", "learn", "jet_delivery")}}
    if not results["cases"]:
        return
    n = len(results["cases"])
    fig, axes = plt.subplots(1, n, figsize=(5 * n, 4), squeeze=False)
    for ax, (case, res) in zip(axes[0], results["cases"].items()):
        pts = [(r["time"], r["error"]) for r in res["rows"]]
        marks = _pareto(pts)
        for (t, e), m, r in zip(pts, marks, res["rows"]):
            ax.scatter(t, e, c="C3" if m else "C0", s=30 if m else 12)
        front = sorted(p for p, m in zip(pts, marks) if m)
        if front:
            ax.plot(*zip(*front), "C3--", lw=1, label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"run time ({res['time_unit']})")
        ax.set_ylabel("error")
        ax.set_title(case, fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path, keep_suffix=True) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
