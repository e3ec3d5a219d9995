"""``fluidrl sweep``: a Hydra multirun of train jobs on tiny budgets, its summary and selection,
a failing job reported beside the finished ones, a second run launching nothing, an adaptive
(Optuna) sweep, joblib's parallel jobs and a sweep killed and resumed (the last two: slow)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from datetime import datetime
from pathlib import Path

import pytest
from conftest import installed_executable

from fluidrl.cli.main import main
from fluidrl.log.result import read_result

# Each job: one iteration of 2 x 8 samples on a 40 x 24 grid, evaluated on 2 episodes.
TINY = ["algo.iterations=1", "algo.trajectories=2", "algo.horizon=8", "algo.ae_steps=2", "algo.ae_warmup_steps=2", "algo.value_epochs=1",
        "eval_episodes=2", "test_episodes=2", "solver.nx=40", "solver.ny=24", "scene.steps=8", "solver.threads=1", "torch_threads=1",
        "sweep.eval_episodes=2", "sweep.fresh_episodes=3", "sweep.top=2"]


def _sweep(tmp_path: Path, *args: str, capsys=None) -> tuple[int, str]:
    rc = main(["sweep", f"hydra.sweep.dir={tmp_path / 'sweep'}", *TINY, *args])
    out = capsys.readouterr().out if capsys is not None else ""
    return rc, out


def _jobs(sweep: Path) -> list[Path]:
    return sorted((p for p in sweep.iterdir() if p.name.isdigit()), key=lambda p: int(p.name))


def test_a_grid_sweep_is_summarised_the_best_marked_and_a_second_run_launches_nothing(tmp_path: Path, capsys) -> None:
    """4 settings x 2 seeds; every controller ranked on the scene's common reward (Eq. 5 with
    Table 2's weights), the best of each top setting on fresh episodes, best/ linked."""
    rc, out = _sweep(tmp_path, "reward.w_v=0,1", "reward.w_e=0,0.01", capsys=capsys)
    sweep = tmp_path / "sweep"
    assert rc == 0 and "8 jobs, 0 finished before, 8 to run" in out
    jobs = _jobs(sweep)
    assert len(jobs) == 8 and all(read_result(j).status == "finished" for j in jobs)
    summary = json.loads((sweep / "summary.json").read_text())
    assert len(summary["runs"]) == 8 and len(summary["settings"]) == 4
    assert {s["seeds"] for s in summary["settings"]} == {2}
    means = [s["return_mean"] for s in summary["settings"]]
    assert means == sorted(means, reverse=True)
    # the common reward, not the training weights: the evaluation's weights are the scene file's
    assert json.loads((jobs[0] / "train.json").read_text())["eval_reward"]["w_c"] == 10.0
    assert len(summary["fresh"]) == 2 and summary["best"]["job"] in {f["job"] for f in summary["fresh"]}
    assert summary["best"]["return"][0] == max(f["return"][0] for f in summary["fresh"])
    assert ("distinguishable" in summary["verdict"]) and isinstance(summary["distinguishable"], bool)
    assert (sweep / "best").resolve() == (sweep / summary["best"]["job"]).resolve()
    # the selected controller's score on episodes that chose nothing: its job's own test
    chosen = json.loads((sweep / summary["best"]["job"] / "train.json").read_text())["test"]
    assert summary["best_test"]["distance"] == chosen["metrics"]["distance"] and chosen["seed"] == 1000000
    assert "**Its test**" in (sweep / "summary.md").read_text()
    for name in ("summary.csv", "summary.md", "curves.png", "curves.rrd"):
        assert (sweep / name).stat().st_size > 0
    assert len((sweep / "summary.csv").read_text().splitlines()) == 1 + 8
    stamps = [(j / "train.json").stat().st_mtime_ns for j in jobs]

    rc, out = _sweep(tmp_path, "reward.w_v=0,1", "reward.w_e=0,0.01", capsys=capsys)
    assert rc == 0 and "8 jobs, 8 finished before, 0 to run" in out and "Launching" not in out
    assert [(j / "train.json").stat().st_mtime_ns for j in jobs] == stamps


def test_a_diverging_job_is_reported_and_the_others_finish(tmp_path: Path, capsys) -> None:
    """Job 0 blows up at its first step (an energy bound no flow meets); job 1 trains."""
    rc, out = _sweep(tmp_path, "reward.w_v=0", "reward.w_e=0", "seed=0",
                     "solver.blowup.max_kinetic_energy=1e-9,1e6", capsys=capsys)
    sweep = tmp_path / "sweep"
    assert rc == 0
    bad, good = (read_result(j) for j in _jobs(sweep))
    assert bad.status == "diverged" and "BlowUpError" in bad.error and "step 1" in bad.error
    assert good.status == "finished"
    summary = json.loads((sweep / "summary.json").read_text())
    assert summary["best"]["job"] == "1"
    assert "diverged" in (sweep / "summary.md").read_text()
    # run again: the failed job runs again (and fails again), the finished one is skipped
    rc, out = _sweep(tmp_path, "reward.w_v=0", "reward.w_e=0", "seed=0",
                     "solver.blowup.max_kinetic_energy=1e-9,1e6", capsys=capsys)
    assert "2 jobs, 1 finished before, 1 to run" in out
    assert (sweep / "0" / "result.0.json").is_file() and read_result(sweep / "0").status == "diverged"


def test_a_bad_value_in_the_grid_is_refused_before_any_job_starts(tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        _sweep(tmp_path, "reward.w_v=0", "reward.w_e=0", "algo.trajectories=2,0")
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "job 1" in err and "algo.trajectories" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "sweep").exists()


@pytest.mark.slow
def test_an_optuna_sweep_of_two_trials_runs(tmp_path: Path, capsys) -> None:
    rc, out = _sweep(tmp_path, "sweep=balance_smoke_ball_optuna", "hydra.sweeper.n_trials=2", capsys=capsys)
    sweep = tmp_path / "sweep"
    assert rc == 0 and "adaptive sweeper" in out
    results = [read_result(j) for j in _jobs(sweep)]
    assert len(results) == 2 and all(r.status == "finished" for r in results)
    assert (sweep / "optimization_results.yaml").is_file()
    assert json.loads((sweep / "summary.json").read_text())["best"] is not None


@pytest.mark.slow
def test_an_optuna_trial_outside_the_range_is_refused_when_it_starts(tmp_path: Path, capsys) -> None:
    """An adaptive sweeper's trials are not known before it starts: each is checked as it starts
    (here the only one is refused, so Optuna has no best trial and the sweep ends with status 1)."""
    rc, out = _sweep(tmp_path, "sweep=balance_smoke_ball_optuna", "hydra.sweeper.n_trials=1",
                     "algo.gamma=interval(1.5,2)", capsys=capsys)
    r = read_result(tmp_path / "sweep" / "0")
    assert rc == 1 and r.status == "refused" and "algo.gamma" in r.error
    assert not (tmp_path / "sweep" / "0" / "trainer.pt").exists()


def _times(result) -> tuple[float, float]:
    return datetime.fromisoformat(result.started).timestamp(), datetime.fromisoformat(result.ended).timestamp()


@pytest.mark.slow
def test_joblib_runs_jobs_in_parallel(tmp_path: Path) -> None:
    """Two jobs on two joblib workers: their run times overlap (the basic launcher's never do)."""
    proc = subprocess.run([installed_executable("fluidrl"), "sweep", f"hydra.sweep.dir={tmp_path / 'sweep'}", *TINY,
                           "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "reward.w_v=0,1", "reward.w_e=0", "seed=0"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    (a0, a1), (b0, b1) = (_times(read_result(j)) for j in _jobs(tmp_path / "sweep"))
    assert a0 < b1 and b0 < a1, "the two jobs ran one after the other"


@pytest.mark.slow
def test_a_sweep_killed_with_sigkill_resumes_without_rerunning_a_finished_job(tmp_path: Path) -> None:
    args = [installed_executable("fluidrl"), "sweep", f"hydra.sweep.dir={tmp_path / 'sweep'}", *TINY,
            "algo.iterations=3", "reward.w_v=0,1", "reward.w_e=0", "seed=0,1"]
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    sweep = tmp_path / "sweep"
    deadline = time.time() + 400
    while time.time() < deadline and not (sweep / "1" / "result.json").exists():
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = [j for j in _jobs(sweep) if read_result(j) is not None]
    assert len(finished) >= 2
    stamps = {j.name: (j / "train.json").stat().st_mtime_ns for j in finished}
    done = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"4 jobs, {len(finished)} finished before" in done.stdout
    assert {j: (sweep / j / "train.json").stat().st_mtime_ns for j in stamps} == stamps
    assert all(read_result(j).status == "finished" for j in _jobs(sweep))


GRIDS = sorted(p.stem for p in (Path(__file__).resolve().parents[1] / "conf" / "sweep").glob("*.yaml"))


@pytest.mark.parametrize("grid", GRIDS)
def test_every_grid_file_composes_into_a_sweep_job(grid: str) -> None:
    """Each conf/sweep file, composed onto train.yaml, gives a valid job (its sweep section and
    train config) and, but base, a grid under hydra.sweeper.params."""
    from hydra import compose, initialize_config_module

    from fluidrl.app import CONFIG_MODULE, sweep_job

    with initialize_config_module(CONFIG_MODULE, version_base="1.3"):
        cfg = compose("train", overrides=[f"+sweep={grid}"], return_hydra_config=True)
    sweep, train, algo, *_ = sweep_job(cfg)
    assert sweep.top >= 1 and algo.iterations >= 1
    assert grid == "base" or len(cfg.hydra.sweeper.params) >= 2


def test_a_sweep_whose_selection_episodes_overlap_the_jobs_test_episodes_is_refused(tmp_path: Path, capsys) -> None:
    """The fresh episodes choose the sweep's controller, so they may not be its jobs' test episodes."""
    with pytest.raises(SystemExit) as exit_info:
        _sweep(tmp_path, "reward.w_e=0", "sweep.fresh_seed=999999")
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and len(err.splitlines()) == 1, err
    assert "sweep.fresh_seed" in err and "test episodes" in err, err
    assert not (tmp_path / "sweep").exists()
