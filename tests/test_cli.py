"""The ``fluidrl`` command: a handful of runs of the installed executable as a user would (help, a
bad config, an unknown command, --cfg), the rest in process through ``fluidrl.cli.main.main``
(what it prints and its exit status are the same; tests/test_corpus.py holds the bad-input corpus)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from conftest import installed_executable


def _fluidrl() -> str:
    return installed_executable("fluidrl")


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([_fluidrl(), *args], cwd=cwd, check=False, capture_output=True, text=True, timeout=120)


def test_help_lists_each_command_on_one_line(tmp_path: Path) -> None:
    result = run("--help", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    commands = [line.split(None, 1) for line in result.stdout.split("commands:\n")[1].split("\n\n")[0].splitlines()]
    assert commands == [["bench", "benchmark the solver: run time against error, table + JSON + PNG"],
                        ["play", "run a scene under a controller: task metrics, frames/s, Rerun recording (+ MP4)"],
                        ["train", "train a controller by TRPO and the autoencoder (Algorithm 1): checkpoints, curves, Rerun"],
                        ["sweep", "train on a grid of reward weights (Hydra multirun), rank on the common reward, mark the best"]]


def test_command_help_shows_overrides_and_config_groups(tmp_path: Path) -> None:
    result = run("bench", "--help", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "key=value" in result.stdout and "solver=default" in result.stdout
    assert "bench: mode, cases," in result.stdout


@pytest.mark.parametrize("command", ["bench", "play", "train", "sweep"])
def test_every_command_has_help(tmp_path: Path, command: str, monkeypatch: pytest.MonkeyPatch,
                                capsys: pytest.CaptureFixture) -> None:
    from fluidrl.cli.main import COMMANDS, main

    assert set(COMMANDS) == {"bench", "play", "train", "sweep"}   # a new command gets a row here
    monkeypatch.chdir(tmp_path)
    assert main([command, "--help"]) == 0
    out, err = capsys.readouterr()
    assert err == "", err
    assert out.startswith(f"usage: fluidrl {command} ") and "examples:" in out
    assert "top-level keys: overwrite" in out or command == "bench"
    assert not (tmp_path / "outputs").exists()



def test_the_command_reference_documents_every_command() -> None:
    """docs/api.md is the one reference for the commands: a section for each, and each summary line
    of the reference's list is the one ``fluidrl --help`` prints (the README only links to it)."""
    from fluidrl.cli.main import COMMANDS

    api = (Path(__file__).resolve().parents[1] / "docs" / "api.md").read_text()
    for name, command in COMMANDS.items():
        assert f"### `fluidrl {name}`" in api, f"docs/api.md has no section for fluidrl {name}"
        listed = [line for line in api.splitlines() if line.startswith(f"fluidrl {name} ")]
        assert listed and listed[0].split("# ", 1)[1] == command.summary, (listed, command.summary)

@pytest.mark.parametrize(
    ("args", "key"),
    [
        (["solver.bogus=1"], "solver.bogus"),
        (["+solver.bogus=1"], "solver.bogus"),
        (["solver.nx=abc"], "solver.nx"),
        (["bench.mode=bogus"], "bench.mode"),
        (["solver.nx=[1,"], "solver.nx"),
        (["solver=nope"], "solver/nope"),
        (["-m", "solver.nx=160,4"], "solver.nx"),
        (["solver.dt=10"], "solver.dt=10 s moves the flow"),
        (["solver.width=inf"], "solver.width must be a finite number"),
        (["bench.ball.radius=10"], "bench.ball"),
        (["=3"], "'=3'"),
    ],
)
def test_bad_config_prints_one_line_and_exits_2(tmp_path: Path, args: list[str], key: str, monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture) -> None:
    from fluidrl.cli import main as cli

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cli, "_run", lambda *a: pytest.fail("ran"))
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["bench", *args])
    out, err = capsys.readouterr()
    assert exit_info.value.code == 2
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("fluidrl: ") and key in lines[0], err
    assert out == ""
    assert not (tmp_path / "outputs").exists()  # refused before Hydra made a run directory


@pytest.mark.parametrize(("args", "key"), [(["solver.dt=-1"], "solver.dt"), (["--cfg", "bogus"], "--cfg")])
def test_the_installed_command_refuses_a_bad_config_in_one_line(tmp_path: Path, args: list[str], key: str) -> None:
    result = run("bench", *args, cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("fluidrl: ") and key in lines[0], result.stderr
    assert result.stdout == ""
    assert not (tmp_path / "outputs").exists()


def test_unknown_command_prints_one_line(tmp_path: Path) -> None:
    result = run("train-all-the-things", cwd=tmp_path)
    assert result.returncode == 2 and len(result.stderr.splitlines()) == 1 and "bench" in result.stderr


def test_cfg_job_prints_the_composed_config(tmp_path: Path) -> None:
    result = run("bench", "--cfg", "job", "solver.nx=320", "solver.ny=192", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "  nx: 320\n" in result.stdout and "  mode: quick\n" in result.stdout


TINY_PLAY = ["play", "solver.nx=40", "solver.ny=24", "solver.threads=1", "episodes=2", "scene.steps=5000"]
TINY_TRAIN = ["train", "solver.nx=40", "solver.ny=24", "solver.threads=1", "torch_threads=1", "scene.steps=100",
              "algo.iterations=6", "algo.trajectories=2", "algo.horizon=100", "algo.ae_steps=3", "algo.ae_warmup_steps=3", "algo.ae_batch=4",
              "algo.value_epochs=2", "algo.value_minibatch=8", "eval_every=2", "eval_episodes=2", "progress=false"]


def _stop(args: list[str], run_dir: Path, when: str, sig: int, cwd: Path) -> subprocess.CompletedProcess:
    """Start ``fluidrl <args>``, send ``sig`` a second after ``run_dir/when`` appears, and wait."""
    import time

    proc = subprocess.Popen([_fluidrl(), *args, f"hydra.run.dir={run_dir}"], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not (run_dir / when).exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _files(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file() and ".hydra" not in p.parts)


@pytest.mark.slow
def test_ctrl_c_during_play_says_so_and_keeps_a_partial_recording(tmp_path: Path) -> None:
    import json
    import signal

    run_dir = tmp_path / "run"
    result = _stop(TINY_PLAY, run_dir, "play.rrd.tmp", signal.SIGINT, tmp_path)
    assert result.returncode == 130, result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("fluidrl: interrupted; play stopped at step"), result.stderr
    assert _files(run_dir) == [".fluidrl.lock", "play.log", "play.partial.json", "play.partial.rrd", "result.json"]
    assert json.loads((run_dir / "result.json").read_text())["status"] == "interrupted"
    partial = json.loads((run_dir / "play.partial.json").read_text())
    assert partial["interrupted"] and partial["episodes_finished"] == len(partial["episodes"]) == 0


@pytest.mark.slow
def test_a_killed_play_leaves_a_temporary_that_the_next_run_keeps_as_partial(tmp_path: Path) -> None:
    import signal

    run_dir = tmp_path / "run"
    result = _stop(TINY_PLAY, run_dir, "play.rrd.tmp", signal.SIGKILL, tmp_path)
    assert result.returncode == -signal.SIGKILL
    assert _files(run_dir) == [".fluidrl.lock", "play.log", "play.rrd.tmp"]
    again = run(*TINY_PLAY[:-1], "scene.steps=20", f"hydra.run.dir={run_dir}", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert "a stopped run's play.rrd.tmp -> play.partial.rrd" in again.stdout
    assert _files(run_dir) == [".fluidrl.lock", "play.json", "play.log", "play.partial.rrd", "play.rrd", "result.json"]


@pytest.mark.slow
def test_a_killed_train_resumes_losing_at_most_the_iteration_in_progress(tmp_path: Path) -> None:
    import signal

    import torch

    run_dir = tmp_path / "run"
    result = _stop(TINY_TRAIN, run_dir, "trainer.pt", signal.SIGKILL, tmp_path)
    assert result.returncode == -signal.SIGKILL
    done = torch.load(run_dir / "trainer.pt", weights_only=True)["iteration"]
    assert done >= 1
    refused = run(*TINY_TRAIN, f"hydra.run.dir={run_dir}", cwd=tmp_path)
    assert refused.returncode == 2 and f"give resume={run_dir}" in refused.stderr
    resumed = run(*TINY_TRAIN, f"resume={run_dir}", f"hydra.run.dir={tmp_path / 'resume'}", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    rows = (run_dir / "metrics.csv").read_text().splitlines()[1:]
    assert [int(r.split(",")[0]) for r in rows] == list(range(1, 7))
    assert (run_dir / "train.json").exists() and (run_dir / f"train_from_{done:05d}.rrd").exists()
    assert not list(run_dir.rglob("*.tmp"))
