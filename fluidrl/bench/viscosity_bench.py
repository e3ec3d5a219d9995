"""The ``viscosity`` bench case: run time against error of the viscous term, on what the smoke
balance scenes use (the ball's trajectory and the jet's profile), against a tight reference.

The scripted balance controller flies the ball for ``steps`` steps from ``seeds`` seeded starts
under the reference numerics: the viscous sub-step integrated in time to convergence (explicit
substeps of diffusion number 0.005, whose O(dt / s) error is 40x below the cheapest setting's) and
the pressure solved to 1e-10. Its jet schedule (position, tilt, on/off of every step) and initial
states are recorded, and every variant replays that schedule open loop on its own solver, so the
variants differ in their numerics only. Errors, each the mean over the seeds:

- ``ball_<t>``: the largest distance of the ball's centre from the reference's up to time t, m;
- ``field_<t>``: the relative L2 difference of the cell-centred velocity at time t;
- ``profile``: the relative L2 difference of the jet's vertical velocity profile v(x) at 0.5 m
  above the floor, averaged over the last second.

The variants are the viscous solves (Crank-Nicolson at several tolerances, explicit substeps at
several diffusion numbers) and the solver's other errors: its truncation errors, the time step
(dt / 2 in two steps) and the advection (MacCormack against semi-Lagrangian), and for scale the
pressure solve's tolerance. Run time is the stage timers' ms a member-step on one thread (the
viscosity stage and the whole step). ``selected`` is the cheapest viscous setting whose every
error is below the smaller truncation error of the same metric at every grid (a tolerance is a
knob set orders of magnitude below them, so it is reported, not used to select).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from fluidrl.atomic import atomic_path
from fluidrl.scenes import build_scene
from fluidrl.solver import BatchSolver, SolverConfig

REFERENCE = {"viscosity": {"method": "explicit", "max_diffusion_number": 0.005}, "pressure": {"tol": 1e-10}}
"""The tight reference's numerics."""

VISCOUS = {
    "implicit tol 1e-10": {"viscosity": {"method": "implicit", "tol": 1e-10}},
    "implicit tol 1e-6": {"viscosity": {"method": "implicit", "tol": 1e-6}},
    "implicit tol 1e-3": {"viscosity": {"method": "implicit", "tol": 1e-3}},
    "explicit r <= 0.2": {"viscosity": {"method": "explicit", "max_diffusion_number": 0.2}},
    "explicit r <= 0.1": {"viscosity": {"method": "explicit", "max_diffusion_number": 0.1}},
    "explicit r <= 0.05": {"viscosity": {"method": "explicit", "max_diffusion_number": 0.05}},
}
"""The viscous solves compared, each with the reference's pressure tolerance. Explicit substeps
stop at diffusion number 0.2: at forward Euler's limit of 1/4 the checkerboard mode is not damped."""

TRUNCATION = {
    "dt / 2": {"dt_split": 2},
    "maccormack": {"advection": "maccormack"},
}
"""The solver's truncation errors, each with the reference's viscous solve: the time step and the advection."""

OTHER = {
    **TRUNCATION,
    "pressure tol 1e-6": {"pressure": {"tol": 1e-6}},
    "pressure tol 1e-5": {"pressure": {"tol": 1e-5}},
}
"""The solver's other errors: the truncation errors and, for scale, the pressure tolerance the
scenes use (1e-6) and a looser one."""


def _config(base: SolverConfig, variant: dict) -> SolverConfig:
    cfg = dataclasses.replace(base, threads=1)
    for section in ("viscosity", "pressure"):
        merged = {**REFERENCE.get(section, {}), **variant.get(section, {})}
        cfg = dataclasses.replace(cfg, **{section: dataclasses.replace(getattr(cfg, section), **merged)})
    if "advection" in variant:
        cfg = dataclasses.replace(cfg, advection=variant["advection"])
    split = int(variant.get("dt_split", 1))
    return dataclasses.replace(cfg, dt=cfg.dt / split) if split > 1 else cfg


def record_schedule(scene_cfg, reward, solver: SolverConfig, seeds: list[int], steps: int):
    """The scripted controller's run under the reference numerics: (flow, initial body states
    (B, 6), jet schedule (steps, B, J, 3): position m, tilt rad, on 0/1)."""
    sc = build_scene(scene_cfg, reward, _config(solver, {}), batch=len(seeds))
    sc.reset(np.arange(len(seeds)), seeds)
    body0 = sc.sim.body_state.copy()
    schedule = np.empty((steps, len(seeds), len(scene_cfg.jets), 3))
    for t in range(steps):
        sc.step(sc.scripted_action(0)[:, None, :])
        schedule[t] = np.stack([sc.sim.jet_position, sc.sim.jet_tilt, sc.sim.jet_on], axis=-1)
    return sc.flow, body0, schedule


def replay(cfg: SolverConfig, flow, body0: np.ndarray, schedule: np.ndarray, split: int, checkpoints: list[int],
           profile_row: int) -> dict:
    """Step a solver through a jet schedule: the ball's centres (steps, B, 2), the cell velocity
    (B, ny, nx, 2) at each checkpoint step, the mean v over the last second along row
    ``profile_row`` (B, nx), and the stage timers' ms a member-step."""
    steps, B = schedule.shape[:2]
    sim = BatchSolver(cfg, flow, B)
    sim.reset_members(np.arange(B), body_state=body0)
    sim.reset_stage_seconds()
    centres = np.empty((steps, B, 2))
    fields = {}
    last = max(1, round(1.0 / (cfg.dt * split)))
    profile = np.zeros((B, sim.nx))
    for t in range(steps):
        sim.jet_position[:] = schedule[t, :, :, 0]
        sim.jet_tilt[:] = schedule[t, :, :, 1]
        sim.jet_on[:] = schedule[t, :, :, 2]
        sim.step(split)
        centres[t] = sim.body_state[:, :2]
        if t + 1 in checkpoints:
            fields[t + 1] = sim.cell_velocity()
        if t >= steps - last:
            profile += sim.cell_velocity()[:, profile_row, :, 1] / last
    member_steps = steps * split
    stages = sim.stage_seconds()
    return {"centres": centres, "fields": fields, "profile": profile,
            "step_ms": 1e3 * float(stages["step"].mean()) / member_steps * split,
            "viscosity_ms": 1e3 * float(stages["viscosity"].mean()) / member_steps * split,
            "viscosity_substeps": int(sim.viscosity_iterations[0]) if cfg.viscosity.method == "explicit" else 0,
            "viscosity_iterations": float(sim.viscosity_iterations.mean())}


def _relative(a: np.ndarray, ref: np.ndarray) -> float:
    """Mean over the members of ||a_b - ref_b|| / ||ref_b||."""
    axes = tuple(range(1, a.ndim))
    return float(np.mean(np.sqrt(((a - ref) ** 2).sum(axis=axes)) / np.sqrt((ref**2).sum(axis=axes))))


def errors(run: dict, ref: dict, dt: float) -> dict:
    """The case's error metrics of one replay against the reference replay."""
    out = {}
    for t, field in ref["fields"].items():
        seconds = t * dt
        dist = np.linalg.norm(run["centres"][:t] - ref["centres"][:t], axis=-1).max(axis=0)
        out[f"ball_{seconds:g}s"] = float(dist.mean())
        out[f"field_{seconds:g}s"] = _relative(run["fields"][t], field)
    out["profile"] = _relative(run["profile"], ref["profile"])
    return out


def case_viscosity(bench, scene_cfgs, full: bool) -> dict:
    """Run time against error of each viscous solve at each grid (see the module docstring).

    Args:
        scene_cfgs: typed (scene, reward, solver) configs of the smoke balance scene.
    """
    scene_cfg, reward, solver = scene_cfgs
    grids = [(80, 48), (160, 96)]
    seeds = list(range(8 if full else 4))
    steps = round(3.0 / solver.dt) if full else round(2.0 / solver.dt)
    checkpoints = [round(1.0 / solver.dt), steps]
    results: dict = {"seeds": seeds, "steps": steps, "nu": solver.viscosity.nu, "grids": {}}
    for nx, ny in grids:
        grid_solver = dataclasses.replace(solver, nx=nx, ny=ny)
        flow, body0, schedule = record_schedule(scene_cfg, reward, grid_solver, seeds, steps)
        row = round(0.5 / grid_solver.dx - 0.5)
        ref = replay(_config(grid_solver, {}), flow, body0, schedule, 1, checkpoints, row)
        rows = {}
        for name, variant in {**VISCOUS, **OTHER}.items():
            split = int(variant.get("dt_split", 1))
            run = replay(_config(grid_solver, variant), flow, body0, schedule, split, [c * 1 for c in checkpoints], row)
            rows[name] = {"step_ms": run["step_ms"], "viscosity_ms": run["viscosity_ms"],
                          "viscosity_iterations": run["viscosity_iterations"], "other": name in OTHER,
                          **errors(run, ref, solver.dt)}
        rows["reference"] = {"step_ms": ref["step_ms"], "viscosity_ms": ref["viscosity_ms"],
                             "viscosity_iterations": ref["viscosity_iterations"], "other": False,
                             **errors(ref, ref, solver.dt)}
        diffusion = solver.viscosity.nu * solver.dt / grid_solver.dx**2
        results["grids"][f"{nx}x{ny}"] = {"diffusion_number": diffusion, "rows": rows}
        print(f"  {nx}x{ny} (nu dt / dx^2 = {diffusion:.3g}): " + "; ".join(
            f"{k} {r['viscosity_ms']:.3f} ms, ball {r[f'ball_{steps * solver.dt:g}s']:.2e} m"
            for k, r in rows.items()), flush=True)
    results["selected"] = select(results)
    print(f"  selected: {results['selected']}", flush=True)
    return results


def select(results: dict) -> str | None:
    """The cheapest viscous setting (by its viscosity ms at the finest grid) whose every error is at
    most the smaller truncation error of the same metric, at every grid; None if there is none."""
    ok = []
    for name in VISCOUS:
        fine = True
        for grid in results["grids"].values():
            rows = grid["rows"]
            metrics = [k for k in rows[name] if k.startswith(("ball_", "field_", "profile"))]
            for m in metrics:
                floor = min(rows[o][m] for o in TRUNCATION)
                fine = fine and rows[name][m] <= floor
        if fine:
            ok.append(name)
    if not ok:
        return None
    finest = list(results["grids"].values())[-1]["rows"]
    return min(ok, key=lambda n: finest[n]["viscosity_ms"])


def viscosity_table(res: dict):
    """The rich table of the viscosity case: one row per setting and grid."""
    from rich.table import Table

    table = Table(title=f"viscosity: run time against error (nu = {res['nu']:g} m^2/s; {len(res['seeds'])} seeds, "
                        f"{res['steps']} steps; ms a member-step on one thread)")
    metrics = None
    for gname, grid in res["grids"].items():
        for name, r in grid["rows"].items():
            if metrics is None:
                metrics = [k for k in r if k.startswith(("ball_", "field_", "profile"))]
                for col in ("grid", "setting", "viscosity ms", "step ms", "iters", *metrics):
                    table.add_column(col)
            table.add_row(gname, name + (" (other)" if r["other"] else ""), f"{r['viscosity_ms']:.3f}",
                          f"{r['step_ms']:.3f}", f"{r['viscosity_iterations']:.1f}", *(f"{r[m]:.2e}" for m in metrics))
    return table


def viscosity_plot(res: dict, path) -> None:
    """Error against the viscosity stage's ms a member-step, per grid and metric: the viscous
    settings as points, the solver's other errors as horizontal lines (``bench_viscosity.png``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grids = res["grids"]
    metrics = [k for k in next(iter(next(iter(grids.values()))["rows"].values())) if k.startswith(("ball_", "field_",
                                                                                                 "profile"))]
    fig, axes = plt.subplots(len(grids), len(metrics), figsize=(3.2 * len(metrics), 3.0 * len(grids)), squeeze=False)
    for gi, (gname, grid) in enumerate(grids.items()):
        for mi, m in enumerate(metrics):
            ax = axes[gi][mi]
            for name in VISCOUS:
                r = grid["rows"][name]
                ax.scatter(max(r["viscosity_ms"], 1e-4), max(r[m], 1e-16), s=14)
                ax.annotate(name.replace("implicit ", "imp ").replace("explicit ", "exp "),
                            (max(r["viscosity_ms"], 1e-4), max(r[m], 1e-16)), fontsize=5)
            for k, name in enumerate(OTHER):
                ax.axhline(max(grid["rows"][name][m], 1e-16), color=f"C{k + 3}", lw=0.8, ls="--", label=name)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(f"{gname}: {m}", fontsize=8)
            ax.set_xlabel("viscosity ms / member-step", fontsize=7)
            ax.tick_params(labelsize=6)
            if gi == 0 and mi == 0:
                ax.legend(fontsize=5)
    fig.tight_layout()
    with atomic_path(path, keep_suffix=True) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
