"""The installed ``fluidrl`` command, run as a user would (subprocesses)."""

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
                        ["train", "train a controller by TRPO and the autoencoder (Algorithm 1): checkpoints, curves, Rerun"]]


def test_command_help_shows_overrides_and_config_groups(tmp_path: Path) -> None:
    result = run("bench", "--help", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "key=value" in result.stdout and "solver=default" in result.stdout
    assert "bench: mode, cases," in result.stdout


@pytest.mark.parametrize(
    ("args", "key"),
    [
        (["solver.dt=-1"], "solver.dt"),
        (["solver.bogus=1"], "solver.bogus"),
        (["+solver.bogus=1"], "solver.bogus"),
        (["solver.nx=abc"], "solver.nx"),
        (["bench.mode=bogus"], "bench.mode"),
        (["solver.nx=[1,"], "solver.nx"),
        (["solver=nope"], "solver/nope"),
        (["-m", "solver.nx=160,4"], "solver.nx"),
    ],
)
def test_bad_config_prints_one_line_and_exits_2(tmp_path: Path, args: list[str], key: str) -> None:
    result = run("bench", *args, cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("fluidrl: ") and key in lines[0], result.stderr
    assert result.stdout == ""
    assert not (tmp_path / "outputs").exists()  # refused before Hydra made a run directory


def test_unknown_command_prints_one_line(tmp_path: Path) -> None:
    result = run("train-all-the-things", cwd=tmp_path)
    assert result.returncode == 2 and len(result.stderr.splitlines()) == 1 and "bench" in result.stderr


def test_cfg_job_prints_the_composed_config(tmp_path: Path) -> None:
    result = run("bench", "--cfg", "job", "solver.nx=320", "solver.ny=192", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "  nx: 320\n" in result.stdout and "  mode: quick\n" in result.stdout
