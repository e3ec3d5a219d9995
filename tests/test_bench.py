"""The bench CLI end to end on a small grid: table, JSON, PNG and a Rerun recording that verifies
(the smoke jet case in the default lane; every other case in the slow lane), and the pieces of the
viscosity and learn cases in process."""

from __future__ import annotations

import json
import os
import subprocess

import pytest

from fluidrl.bench.train_bench import PHASES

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


@pytest.mark.slow
def test_bench_smoke_body_reports_throughput_adaptive_estimate_and_recordings(tmp_path):
    """The coupled case on a small grid: trajectory rows against a finer run, env-steps/s of ball
    and cross (single and batched), the adaptive-grid estimate, and body recordings that verify."""
    cmd = [installed_executable("fluidrl"), "bench", "bench.cases=[smoke_body]", "bench.windows=1", "bench.window_steps=3",
           "bench.warmup_steps=2", "bench.batch=2", "solver.nx=80", "solver.ny=48", f"hydra.run.dir={tmp_path}"]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=900, env={**os.environ, "COLUMNS": "200"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "best-case speed-up" in proc.stdout
    res = json.loads((tmp_path / "bench.json").read_text())["cases"]["smoke_body"]
    assert {r["n"] for r in res["rows"]} == {40, 80}
    assert all(r["error"] < 0.5 for r in res["rows"])
    for shape in ("ball", "cross"):
        t = res["throughput"][shape]
        assert t["single_steps_per_s"] > 0 and t["aggregate_env_steps_per_s"] > 0
        assert "project_coupled" in t["stages"]
        assert t["pressure_residual"] <= 1e-6
    assert set(res["adaptive_grid"]["patches"]) == {"body", "body_and_jet_column"}
    for name in ("smoke_ball", "smoke_cross"):
        verify = subprocess.run([installed_executable("rerun"), "rrd", "verify", str(tmp_path / f"{name}.rrd")],
                                check=False, capture_output=True, text=True, timeout=120)
        assert verify.returncode == 0 and "1 file verified" in (verify.stdout + verify.stderr), verify.stdout + verify.stderr


@pytest.mark.slow
def test_bench_liquid_reports_dam_break_rows_throughput_volume_books_and_a_recording(tmp_path):
    """The liquid case on a small grid: dam-break rows for both level-set schemes against the
    finer reference, env-steps/s of liquid + ball and cross with the push-only solve at the
    pressure tolerance, the volume books over 1000 steps, and a recording (with the surface)
    that verifies."""
    cmd = [installed_executable("fluidrl"), "bench", "bench.cases=[liquid]", "bench.windows=1", "bench.window_steps=3",
           "bench.warmup_steps=2", "bench.batch=2", "solver.nx=80", "solver.ny=48", f"hydra.run.dir={tmp_path}"]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=900, env={**os.environ, "COLUMNS": "200"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "liquid volume over 1000 steps" in proc.stdout
    res = json.loads((tmp_path / "bench.json").read_text())["cases"]["liquid"]
    assert {(r["advection"], r["n"]) for r in res["rows"]} == {(a, n) for a in ("semi_lagrangian", "maccormack")
                                                              for n in (16, 24, 32)}
    sl = sorted((r for r in res["rows"] if r["advection"] == "semi_lagrangian"), key=lambda r: r["n"])
    assert sl[-1]["error"] < sl[0]["error"]
    for shape in ("ball", "cross"):
        t = res["throughput"][shape]
        assert t["single_steps_per_s"] > 0 and t["aggregate_env_steps_per_s"] > 0
        assert "project_liquid_coupled" in t["stages"]
        assert t["pressure_residual"] <= 1e-6
    v = res["volume"]
    assert abs(v["books_error"]) <= 1e-9 * v["initial"] and v["max"] <= 7.5
    verify = subprocess.run([installed_executable("rerun"), "rrd", "verify", str(tmp_path / "liquid_ball.rrd")],
                            check=False, capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0 and "1 file verified" in (verify.stdout + verify.stderr), verify.stdout + verify.stderr


@pytest.mark.slow
def test_bench_scenes_reports_vector_env_throughput_and_the_evaluation_table(tmp_path):
    """The scenes case in full mode on two short episodes: vector-env env-steps/s against the
    single env, and the random and scripted controllers' metrics with intervals."""
    cmd = [installed_executable("fluidrl"), "bench", "bench.cases=[scenes]", "bench.scenes=[balance_smoke_ball]",
           "bench.mode=full", "bench.windows=1", "bench.window_steps=3", "bench.warmup_steps=2", "bench.batch=2",
           "bench.scene_episodes=2", f"hydra.run.dir={tmp_path}"]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=900, env={**os.environ, "COLUMNS": "200"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    row = json.loads((tmp_path / "bench.json").read_text())["cases"]["scenes"]["balance_smoke_ball"]
    assert row["vector_env_steps_per_s"] > 0 and row["single_env_steps_per_s"] > 0 and row["batch"] == 2
    for ctrl in ("random", "scripted"):
        mean, lo, hi = row[ctrl]["distance"]
        assert lo <= mean <= hi
    assert "scenes: task metric" in proc.stdout


@pytest.mark.slow
def test_bench_train_splits_an_iteration_by_phase_and_extrapolates_a_subsample(tmp_path):
    # both networks timed on a sliver of the recipe (10 and 5 steps of 16 trajectories), so that
    # the case runs in seconds; the split and the extrapolation are what is checked
    cmd = [installed_executable("fluidrl"), "bench", "bench.cases=[train]", "bench.train_iterations=1",
           "+bench.train_subsample.default=0.02", "bench.train_subsample.paper=0.01", f"hydra.run.dir={tmp_path}"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads((tmp_path / "bench.json").read_text())["cases"]["train"]
    assert set(res) == {"default", "paper"}
    assert res["paper"]["parameters"] > 20 * res["default"]["parameters"]
    for name, row in res.items():
        m, full = row["measured"], row["full"]
        phases = [k for k in m if k != "total"]
        assert phases == list(PHASES)
        assert all(m[k] >= 0.0 for k in phases) and m["simulation"] > 0.0 and m["autoencoder"] > 0.0
        assert m["total"] == pytest.approx(sum(m[k] for k in phases))
        assert row["extrapolated"] and row["sample_scale"] == pytest.approx(500 / row["horizon"])
        assert full["simulation"] == pytest.approx(m["simulation"] * row["sample_scale"])
        assert full["autoencoder"] == pytest.approx(m["autoencoder"] * row["ae_scale"])
        assert full["logging and checkpoint"] == pytest.approx(m["logging and checkpoint"])
        assert row["full_samples"] == 16 * 500 and row["full_ae_steps"] == 100
        assert (tmp_path / f"train_{name}.rrd").stat().st_size > 0
    assert "train: one iteration's wall time" in proc.stdout



@pytest.mark.slow
def test_bench_profile_times_each_stage_of_each_scene_type(tmp_path):
    """The profile case: per scene, the stages that the flow runs take time and nest inside the
    step, the multigrid levels inside the preconditioner, the liquid's surface work shows, and
    the table prints."""
    cmd = [installed_executable("fluidrl"), "bench", "bench.cases=[profile]", "bench.windows=1", "bench.window_steps=4",
           "bench.warmup_steps=2", "solver.nx=80", "solver.ny=48", f"hydra.run.dir={tmp_path}"]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=900, env={**os.environ, "COLUMNS": "200"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "profile: ms a step by stage" in proc.stdout
    res = json.loads((tmp_path / "bench.json").read_text())["cases"]["profile"]
    assert set(res["scenes"]) == {"smoke_jet", "smoke_ball", "smoke_cross", "liquid_ball", "liquid_cross", "music"}
    for name, row in res["scenes"].items():
        ms = row["ms_per_step"]
        assert all(v >= 0.0 for k, v in ms.items() if k != "outside"), name
        assert 0.0 < ms["step"] <= row["wall_ms_per_step"]
        assert ms["precondition"] <= ms["solve"] and ms["advect_velocity"] > 0.0
        parts = sum(ms[k] for k in ms if k not in ("step", "precondition", "outside") and not k.startswith("level_"))
        assert parts <= ms["step"]
        liquid = name.startswith("liquid") or name == "music"
        assert (ms["surface"] > 0.0 and ms["extrapolate"] > 0.0) == liquid, name
        levels = [v for k, v in ms.items() if k.startswith("level_")]
        assert (len(levels) > 1) == (not liquid) and sum(levels) <= ms["precondition"]
        assert (ms["body_couple"] > 0.0) == (name != "smoke_jet")


def test_viscosity_replay_of_the_reference_reproduces_it_and_variants_differ():
    """The viscosity case's replay of the recorded jet schedule under the reference numerics is the
    recorded run itself (error 0: the variants differ in their numerics only), and an explicit
    viscous step differs from it by more than round-off and less than the flow itself."""
    import dataclasses

    from fluidrl.app import compose_scene
    from fluidrl.bench import viscosity_bench as vb

    scene, reward, solver = compose_scene("balance_smoke_ball", ["solver.nx=40", "solver.ny=24"])
    flow, body0, schedule = vb.record_schedule(scene, reward, solver, [0], 12)
    ref = vb.replay(vb._config(solver, {}), flow, body0, schedule, 1, [12], 3)
    again = vb.replay(vb._config(solver, {}), flow, body0, schedule, 1, [12], 3)
    explicit = vb.replay(vb._config(solver, vb.VISCOUS["explicit r <= 0.2"]), flow, body0, schedule, 1, [12], 3)
    assert all(v == 0.0 for v in vb.errors(again, ref, solver.dt).values())
    err = vb.errors(explicit, ref, solver.dt)
    assert 1e-12 < err["field_0.24s"] < 0.5 and explicit["viscosity_substeps"] >= 1
    assert dataclasses.replace(solver, nx=40).viscosity.substeps(solver.dt, 5.0 / 40) == 1


def test_viscosity_selection_takes_the_cheapest_setting_below_the_truncation_errors():
    from fluidrl.bench import viscosity_bench as vb

    def row(ms, err, other=False):
        return {"viscosity_ms": ms, "ball_1s": err, "field_1s": err, "profile": err, "other": other}

    rows = {name: row(1.0, 1.0) for name in vb.VISCOUS}
    rows["implicit tol 1e-10"] = row(2.0, 1e-4)
    rows["explicit r <= 0.2"] = row(0.1, 1e-3)
    rows["explicit r <= 0.1"] = row(0.05, 5e-2)          # cheaper, but above a truncation error
    rows.update({name: row(3.0, 1e-2, True) for name in vb.TRUNCATION})
    rows.update({name: row(3.0, 1e-9, True) for name in vb.OTHER if name not in vb.TRUNCATION})
    res = {"grids": {"80x48": {"rows": rows}}}
    assert vb.select(res) == "explicit r <= 0.2"
    rows["explicit r <= 0.2"]["profile"] = 2e-2
    assert vb.select(res) == "implicit tol 1e-10"


def test_learn_summary_reads_last_and_best_evaluations(tmp_path):
    import csv

    from fluidrl.bench.learn_bench import _summary

    rows = [{"iteration": 1, "samples": 10, "time/simulate": 1.0},
            {"iteration": 2, "samples": 20, "time/simulate": 1.0, "eval/return": 5, "eval/distance": 0.4,
             "eval/distance_low": 0.3, "eval/distance_high": 0.5, "eval_mean/distance": 0.2, "eval_mean/distance_low": 0.1,
             "eval_mean/distance_high": 0.3},
            {"iteration": 3, "samples": 30, "time/simulate": 2.0, "eval/return": 6, "eval/distance": 0.3,
             "eval/distance_low": 0.2, "eval/distance_high": 0.4, "eval_mean/distance": 0.5, "eval_mean/distance_low": 0.4,
             "eval_mean/distance_high": 0.6}]
    keys = list(rows[-1])
    with (tmp_path / "metrics.csv").open("w") as f:
        w = csv.DictWriter(f, fieldnames=keys, restval="")
        w.writeheader()
        w.writerows(rows)
    test = {"file": "best.pt", "iteration": 2, "mode": "mean", "episodes": 20, "seed": 1000000,
            "metrics": {"distance": [0.25, 0.2, 0.3]}}
    (tmp_path / "train.json").write_text(json.dumps({"test": test}))
    s = _summary(tmp_path, "distance", lower_is_better=True)
    assert s["test"] == test   # the kept controller on the test episodes, as the trainer scored it
    assert s["iterations"] == 3 and s["samples"] == 30 and s["wall_s"] == pytest.approx(4.0)
    assert s["sampled_last"]["iteration"] == 3 and s["sampled_best"]["distance"] == pytest.approx(0.3)
    assert s["mean_last"]["distance"] == pytest.approx(0.5) and s["mean_best"]["iteration"] == 2


def test_train_case_splits_a_row_and_extrapolates_a_subsample():
    """The train case's phases from a metrics row, and the full-size split from a subsample: the
    autoencoder scales with its Adam steps, logging not at all, the other phases with the samples."""
    from fluidrl.bench.train_bench import extrapolate, split

    row = {"time/simulate": 2.0, "time/policy": 1.0, "time/autoencoder": 0.5, "time/trpo": 0.25, "time/value": 0.25,
           "time/update_normalizers": 0.1, "time/log": 0.01, "time/checkpoint": 0.02}
    m = split(row)
    assert list(m) == [*PHASES, "total"]
    assert m["TRPO update"] == pytest.approx(0.6) and m["logging and checkpoint"] == pytest.approx(0.03)
    assert m["total"] == pytest.approx(sum(row.values()))
    full = extrapolate(m, sample_scale=10.0, ae_scale=4.0)
    assert full["simulation"] == pytest.approx(20.0) and full["autoencoder"] == pytest.approx(2.0)
    assert full["logging and checkpoint"] == pytest.approx(0.03)
    assert full["total"] == pytest.approx(sum(v for k, v in full.items() if k != "total"))
