"""The ``jet_delivery`` bench case: what each jet model's flow carries against its configured
speed (validation case 10, ``fluidrl.bench.cases.jet_delivery``), per fluid, model and grid.

Rows: the wind template (``force``, what the balance scenes and the smoke games use) in a closed
smoke box and in a liquid, the ``inflow`` model in a liquid (the water games and music) and in a
smoke box with an open ceiling (inflow needs an outlet). Per height: the centreline speed and the
momentum flux over the ideal free jet's (Bernoulli's speed under gravity for the liquid).
"""

from __future__ import annotations

import dataclasses

from fluidrl.bench.cases import jet_delivery
from fluidrl.solver import SolverConfig

ROWS = (("smoke", "force", True), ("smoke", "inflow", False), ("liquid", "force", True), ("liquid", "inflow", True))
"""(fluid, model, closed box)."""


def case_jet_delivery(bench, solver: SolverConfig, full: bool, speed: float = 13.0) -> dict:
    grids = [(80, 48), (160, 96)] if full else [(80, 48)]
    rows = []
    for nx, ny in grids:
        base = dataclasses.replace(solver, nx=nx, ny=ny, threads=1)
        for fluid, model, closed in ROWS:
            out = jet_delivery(base, fluid, model, speed=speed, closed=closed)
            rows.append({"grid": f"{nx}x{ny}", "fluid": fluid, "model": model,
                         "box": "closed" if closed else "open ceiling", **out})
    return {"speed": speed, "rows": rows}


def jet_table(res: dict):
    from rich.table import Table

    heights = res["rows"][0]["heights"] if res["rows"] else []
    t = Table(title=f"jet delivery: {res['speed']:g} m/s vertical floor jet, r 0.12 m; averaged over the last 0.5 s of 1.5 s")
    for col in ("grid", "fluid", "model", "box"):
        t.add_column(col)
    for h in heights:
        t.add_column(f"v/v_ideal @{h:g} m", justify="right")
    for h in heights:
        t.add_column(f"M/M_ideal @{h:g} m", justify="right")
    for r in res["rows"]:
        t.add_row(r["grid"], r["fluid"], r["model"], r["box"], *(f"{x:.3f}" for x in r["axis"]),
                  *(f"{x:.3f}" for x in r["flux"]))
    return t
