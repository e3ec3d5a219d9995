"""The bench CLI end to end on a small grid: table, JSON, PNG and a Rerun recording that verifies."""

from __future__ import annotations

import json
import os
import subprocess

from conftest import installed_executable


def test_bench_smoke_jet_writes_json_png_and_a_valid_recording(tmp_path):
    cmd = [installed_executable("fluidrl"), "bench", "bench.cases=[smoke_jet]", "bench.windows=1", "bench.window_steps=3",
           "bench.warmup_steps=2", "bench.batch=2", "solver.nx=80", "solver.ny=48", f"hydra.run.dir={tmp_path}"]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=900, env={**os.environ, "COLUMNS": "200"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "env-steps/s in aggregate" in proc.stdout
    results = json.loads((tmp_path / "bench.json").read_text())
    rows = results["cases"]["smoke_jet"]["rows"]
    assert {r["method"] for r in rows} == {"mgpcg", "mic0pcg"}
    assert all(r["pressure_residual"] <= 1e-6 for r in rows)
    assert all(r["max_divergence"] < 1e-3 for r in rows)
    assert (tmp_path / "bench_pareto.png").stat().st_size > 10_000
    rrd = tmp_path / "smoke_jet.rrd"
    verify = subprocess.run([installed_executable("rerun"), "rrd", "verify", str(rrd)], check=False, capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0 and "1 file verified" in (verify.stdout + verify.stderr), verify.stdout + verify.stderr
