"""The trainer end to end on a tiny grid: reproducible, bit-identical on resume, Algorithm 1's
order, checkpoints refused when they do not fit; and ``fluidrl train`` / ``play`` as a user runs them."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import installed_executable

from fluidrl.app import make_env
from fluidrl.rl.checkpoint import load
from fluidrl.rl.config import AlgoConfig, PolicyConfig, TrainConfig
from fluidrl.rl.trainer import Trainer, episode_seeds, load_policy
from fluidrl.solver.config import ConfigError

TINY = ["solver.threads=1", "solver.nx=40", "solver.ny=24", "scene.steps=8"]
ALGO = AlgoConfig(iterations=2, trajectories=2, horizon=8, ae_steps=3, ae_warmup_steps=5, ae_batch=4, value_epochs=2,
                  value_minibatch=8)


def _trainer(out: Path, algo: AlgoConfig = ALGO, policy: PolicyConfig | None = None, seed: int = 0) -> Trainer:
    env = make_env("balance_smoke_ball", TINY, num_envs=algo.trajectories)
    torch.set_num_threads(1)
    return Trainer(env, policy or PolicyConfig(), algo, TrainConfig(seed=seed), out, horizon=algo.horizon,
                   meta={"scene": "balance_smoke_ball", "grid": [40, 24]})


def _untimed(history):
    return [{k: v for k, v in r.items() if not k.startswith("time/")} for r in history]


def _same_state(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k], b[k]), k


def test_seeded_runs_are_reproducible(tmp_path: Path) -> None:
    h1 = _trainer(tmp_path / "a").run()
    h2 = _trainer(tmp_path / "b").run()
    assert _untimed(h1) == _untimed(h2)
    _same_state(load(tmp_path / "a" / "policy.pt", "t")["state_dict"], load(tmp_path / "b" / "policy.pt", "t")["state_dict"])
    h3 = _trainer(tmp_path / "c", seed=1).run()
    assert _untimed(h3) != _untimed(h1)


def test_resume_is_bit_identical(tmp_path: Path) -> None:
    whole = _trainer(tmp_path / "whole")
    whole.run()
    part = _trainer(tmp_path / "part", AlgoConfig(**{**ALGO.__dict__, "iterations": 1}))
    part.run()
    resumed = _trainer(tmp_path / "part")
    resumed.restore(tmp_path / "part")
    assert resumed.iteration == 1
    resumed.run()
    assert _untimed(resumed.history) == _untimed(whole.history)
    _same_state(resumed.policy.state_dict(), whole.policy.state_dict())


def test_autoencoder_step_moves_the_encoder_after_sampling(tmp_path: Path) -> None:
    tr = _trainer(tmp_path)
    enc0 = [p.detach().clone() for p in tr.policy.encoder_parameters()]
    row = tr.iterate()
    assert any(not torch.equal(a, b) for a, b in zip(enc0, tr.policy.encoder_parameters(), strict=True))
    assert row["train/kl_before_step"] > 0.0          # the step started away from the sampling policy
    assert np.isfinite(row["train/autoencoder_loss"]) and row["train/accepted"] in (0.0, 1.0)


def test_training_and_evaluation_seeds_are_disjoint() -> None:
    seeds = {s for i in range(50) for s in episode_seeds(0, i, 32)}
    assert min(seeds) >= 2**31 and len(seeds) == 50 * 32
    assert episode_seeds(0, 3, 4) == episode_seeds(0, 3, 4) != episode_seeds(1, 3, 4)


def test_the_kept_controller_is_scored_once_on_test_episodes_after_the_last_iteration(tmp_path: Path) -> None:
    """Validation evaluations (every eval_every iterations, from eval_seed) choose best.pt; when the
    iterations are done, best.pt in its mode is scored once on the test episodes (from test_seed),
    and a run killed between its last iteration and its test runs only the test on resume."""
    calls: list[tuple[int, str, str]] = []

    def evaluate(act, iteration, mode, split):
        calls.append((iteration, mode, split))
        score = {"validation": 1.0 + iteration + (mode == "mean"), "test": 7.0}[split]
        return {"distance": (score, score - 0.5, score + 0.5)}

    def trainer(out):
        tr = _trainer(out)
        tr.evaluate, tr.train.eval_every, tr.task_metric, tr.lower_is_better = evaluate, 1, "distance", True
        return tr

    tr = trainer(tmp_path / "run")
    tr.test = lambda: None   # killed before its test: the iterations are checkpointed, no test
    tr.run()
    assert [c[2] for c in calls] == ["validation"] * 4
    assert tr.best == {"iteration": 1, "mode": "sampled", "score": 2.0, "metric": "distance"}
    resumed = trainer(tmp_path / "run")
    resumed.restore(tmp_path / "run")
    calls.clear()
    resumed.run()
    assert calls == [(1, "sampled", "test")]    # best.pt's iteration and mode, on the test split only
    assert resumed.test_result["metrics"] == {"distance": [7.0, 6.5, 7.5]}
    assert (resumed.test_result["file"], resumed.test_result["seed"]) == ("best.pt", 1000000)
    assert resumed.history[-1]["test/distance"] == 7.0 and "test/distance,test/distance_low" in (
        tmp_path / "run" / "metrics.csv").read_text()
    again = trainer(tmp_path / "run")
    again.restore(tmp_path / "run")
    calls.clear()
    again.run()
    assert calls == [] and again.test_result == resumed.test_result   # tested once


def test_mean_init_sets_the_initial_mean_action() -> None:
    from fluidrl.rl.networks import Policy, to_tensors

    env = make_env("balance_smoke_ball", TINY, num_envs=2)
    obs, _ = env.reset(seed=0)
    cfg = PolicyConfig(mean_init=[0.0, -0.25, 0.5])
    policy = Policy(cfg, {k: v.shape[1:] for k, v in obs.items()})
    mean, _ = policy(to_tensors(obs))
    # the last layer's rows have norm 0.01 (orthogonal init) and its input lies in [-1, 1]^32 (tanh)
    bound = 0.01 * cfg.hidden[-1] ** 0.5
    assert torch.all((mean - torch.tensor(cfg.mean_init)).abs() <= bound)
    assert torch.all(mean[:, 2] > 0.0)   # the jet starts on


def test_mlp_policy_trains_without_a_field(tmp_path: Path) -> None:
    row = _trainer(tmp_path, policy=PolicyConfig(encoder="none")).iterate()
    assert np.isnan(row["train/autoencoder_loss"])


def test_a_policy_file_of_five_sources_loads_with_five_outputs(tmp_path: Path) -> None:
    """The shallow-water scene's action is its 5 source depths: a policy file of it loads as a
    5-output policy (the size is the weights'), and acts as saved."""
    env = make_env("shallow_water", ["solver.nx=20", "solver.ny=12", "solver.threads=1", "scene.steps=5"], num_envs=2)
    tr = Trainer(env, PolicyConfig(mean_init=[], log_std_init=[-0.5], encoder="none"), ALGO, TrainConfig(seed=0), tmp_path,
                 horizon=4, meta={"scene": "shallow_water", "grid": [20, 12]})
    tr.save_policy(tmp_path / "policy.pt")
    policy, meta = load_policy(tmp_path)
    assert policy.log_std.shape == (5,) and meta["scene"] == "shallow_water"
    obs, _ = env.reset(seed=0)
    with torch.no_grad():
        np.testing.assert_array_equal(policy.act(obs, deterministic=True), tr.policy.act(obs, deterministic=True))


def test_corrupt_or_mismatched_checkpoint_is_refused(tmp_path: Path) -> None:
    tr = _trainer(tmp_path / "run", AlgoConfig(**{**ALGO.__dict__, "iterations": 1}))
    tr.run()
    other = _trainer(tmp_path / "other", policy=PolicyConfig(features=16))
    with pytest.raises(ConfigError, match="policy"):
        other.restore(tmp_path / "run")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "policy.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ConfigError, match="not a fluidrl checkpoint"):
        load_policy(tmp_path / "bad")
    torch.save({"x": 1}, tmp_path / "bad" / "policy.pt")
    with pytest.raises(ConfigError, match="no meta"):
        load_policy(tmp_path / "bad")


def _fluidrl(*args: str, cwd: Path, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([installed_executable("fluidrl"), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          check=False)


CLI_TINY = ["solver.nx=40", "solver.ny=24", "scene.steps=8", "algo.trajectories=2", "algo.ae_steps=2", "algo.ae_warmup_steps=4",
            "eval_episodes=2", "eval_every=1", "test_episodes=2", "progress=false"]


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory) -> Path:
    """One tiny ``fluidrl train`` run, shared by the CLI tests (each subprocess pays the imports)."""
    base = tmp_path_factory.mktemp("cli")
    run = base / "run"
    r = _fluidrl("train", *CLI_TINY, "algo.iterations=1", f"hydra.run.dir={run}", cwd=base)
    assert r.returncode == 0, r.stderr[-2000:]
    return run


def test_cli_trains_resumes_and_plays(cli_run: Path, tmp_path: Path) -> None:
    import shutil

    for name in ("policy.pt", "trainer.pt", "metrics.csv", "learning_curve.png", "train.json", "train.rrd"):
        assert (cli_run / name).is_file(), name
    assert list((cli_run / "episodes").glob("eval_*.rrd"))
    run = tmp_path / "run"
    shutil.copytree(cli_run, run)
    # resumed in its own directory (the results there are what it continues from, not a run to protect)
    r = _fluidrl("train", *CLI_TINY, "algo.iterations=2", f"resume={run}", f"hydra.run.dir={run}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert load(run / "trainer.pt", "t")["iteration"] == 2 and (run / "train_from_00001.rrd").is_file()
    r = _fluidrl("play", f"controller={run}", "solver.nx=40", "solver.ny=24", "scene.steps=8", "episodes=2",
                 "record=false", f"hydra.run.dir={tmp_path / 'p'}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "frames/s" in r.stdout


def test_a_run_ends_with_its_kept_controller_scored_on_test_episodes_that_play_reproduces(cli_run: Path,
                                                                                          tmp_path: Path) -> None:
    """train.json, metrics.csv and result.json carry the test score of best.pt (2 episodes from seed
    10^6, disjoint from the validation episodes 0..1 that chose it); ``fluidrl play`` of the run on
    those episodes plays the same controller with the same noise and scores the same."""
    import csv
    import json

    summary = json.loads((cli_run / "train.json").read_text())
    test = summary["test"]
    assert (test["file"], test["seed"], test["episodes"]) == ("best.pt", 1000000, 2)
    assert test["mode"] == summary["best"]["mode"] and test["iteration"] == summary["best"]["iteration"]
    last = list(csv.DictReader((cli_run / "metrics.csv").open()))[-1]
    assert float(last["test/distance"]) == pytest.approx(test["metrics"]["distance"][0], rel=1e-5)
    result = json.loads((cli_run / "result.json").read_text())
    assert result["metrics"]["test/distance"] == test["metrics"]["distance"]
    r = _fluidrl("play", f"controller={cli_run}", "scene.steps=8", "episodes=2", "seed=1000000", "record=false",
                 f"hydra.run.dir={tmp_path / 'p'}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    played = json.loads((tmp_path / "p" / "play.json").read_text())["summary"]["distance"]
    assert played == pytest.approx(test["metrics"]["distance"], rel=1e-9)


def test_a_run_refuses_a_training_run_directory_as_the_command_line_does(tmp_path: Path) -> None:
    """The run checks its directory with the same function as the CLI's pre-check (a run started
    from Python, or a directory filled between the check and the run, is refused the same way)."""
    from fluidrl import app
    from fluidrl.app.configs import compose

    (tmp_path / "trainer.pt").write_bytes(b"")
    with pytest.raises(ConfigError, match="already holds a training run"):
        app.run_train(compose("train", CLI_TINY), tmp_path)
    with pytest.raises(ConfigError, match="already holds a training run"):
        app.check_train(compose("train", CLI_TINY), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trainer.pt"]   # refused before anything was written


@pytest.mark.parametrize(("args", "key"), [
    (["play", "controller={run}", "solver.nx=80", "solver.ny=48"], "solver.nx=40"),   # another grid than the run's
    (["train", *CLI_TINY, "policy.features=8", "resume={run}"], "policy"),     # another network
    (["train", "hydra.run.dir={run}"], "already holds a training run"),
    (["train", "scene=ballgame_winwin", "algo.trajectories=5"], "algo.trajectories"),   # both players of T / 2 games
    (["train", "algo.delta=0.5"], "algo.delta"),
    (["train", "test_seed=10"], "test_seed"),                                   # inside the validation episodes 0..19
    (["train", "policy=paper", "scene.observation=low_dim"], "scene.observation=field"),
    (["train", "policy.mean_init=[0.5]"], "policy.mean_init"),                  # one value for three outputs
    (["train", "policy.mean_init=[0,0,2]"], "policy.mean_init"),                # outside the action range
])
def test_cli_refuses_in_one_line(cli_run: Path, tmp_path: Path, args: list[str], key: str,
                                 monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    """In process (``fluidrl.cli.main.main``, the run step replaced): what the command prints and
    its exit status."""
    from fluidrl.cli import main as cli

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cli, "_run", lambda *a: pytest.fail("ran"))
    with pytest.raises(SystemExit) as exit_info:
        cli.main([a.format(run=cli_run) for a in args])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and key in lines[0], err


def test_play_of_a_run_takes_its_scene_and_grid(cli_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``fluidrl play controller=<run>`` plays on the scene and grid the run was trained on, unless
    the command line sets them; the run's ``best.pt`` says which of its evaluated controllers that is."""
    from fluidrl.app import play_overrides
    from fluidrl.rl.trainer import load_policy, policy_file

    assert policy_file(cli_run).name == "best.pt"
    _, meta = load_policy(cli_run)
    assert meta["mode"] in ("sampled", "mean") and meta["iteration"] == 1
    got = play_overrides([f"controller={cli_run}"])
    assert got == ["scene=balance_smoke_ball", f"controller={cli_run}", "solver.nx=40", "solver.ny=24"]
    assert play_overrides([f"controller={cli_run}", "solver.nx=80"]) == ["scene=balance_smoke_ball",
                                                                           f"controller={cli_run}", "solver.nx=80"]
    assert play_overrides(["controller=scripted"]) == ["controller=scripted"]


def test_shipped_controllers_load_play_on_their_grid_and_match_their_record() -> None:
    """Each controller in ``fluidrl/controllers/`` is a policy file the weights-only loader reads,
    whose meta agrees with the record beside it; ``fluidrl play controller=<name>`` resolves it to
    the scene and grid it was trained on."""
    import json

    from fluidrl.app import play_overrides
    from fluidrl.controllers import shipped, shipped_file

    names = shipped()
    assert "balance_smoke_ball" in names
    for name in names:
        path = shipped_file(name)
        _, meta = load_policy(path)
        record = json.loads(path.with_suffix(".json").read_text())
        assert (record["mode"], record["iteration"], record["metric"]) == (meta["mode"], meta["iteration"], meta["metric"])
        assert record["score"] == pytest.approx(meta["score"], rel=1e-12)
        assert (record["test"]["mode"], record["test"]["iteration"]) == (meta["mode"], meta["iteration"])
        assert record["test"]["seed"] >= record["validation"]["seed"] + record["validation"]["episodes"]
        nx, ny = meta["grid"]
        assert play_overrides([f"controller={name}"]) == [f"scene={meta['scene']}", f"controller={path}",
                                                          f"solver.nx={nx}", f"solver.ny={ny}"]


def _rescore(name: str, episodes: int, tmp_path: Path) -> tuple[dict, dict]:
    """(the record's test metrics, the same controller's metrics on today's code): ``fluidrl play``
    on the first ``episodes`` of the record's test episodes."""
    import json

    from fluidrl.controllers import shipped_file

    record = json.loads(shipped_file(name).with_suffix(".json").read_text())
    r = _fluidrl("play", f"controller={name}", f"episodes={episodes}", f"seed={record['test']['seed']}", "record=false",
                 f"hydra.run.dir={tmp_path / name}", cwd=tmp_path, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    return record, json.loads((tmp_path / name / "play.json").read_text())["summary"]


def _shipped_names() -> list[str]:
    from fluidrl.controllers import shipped

    return shipped()


@pytest.mark.parametrize("name", _shipped_names())
def test_shipped_controllers_score_their_record_on_todays_code(name: str, tmp_path: Path) -> None:
    """Re-scored on its first 4 test episodes, each shipped controller's recorded test score (20
    episodes) lies within the 95 % interval of today's: a change to the solver, the scene or the
    policy that breaks it fails here (the slow lane re-scores all 20)."""
    record, today = _rescore(name, 4, tmp_path)
    metric = record["metric"]
    low, high = today[metric][1], today[metric][2]
    assert low <= record["test"]["metrics"][metric][0] <= high, (record["test"]["metrics"][metric], today[metric])


@pytest.mark.slow
@pytest.mark.parametrize("name", _shipped_names())
def test_shipped_controllers_reproduce_their_record_on_all_test_episodes(name: str, tmp_path: Path) -> None:
    """All 20 test episodes: the recorded score lies within today's interval, and every metric's
    mean within the record's (on unchanged code the two are the same numbers)."""
    record, today = _rescore(name, record_episodes(name), tmp_path)
    assert record["metric"] in today
    # a scene trained on fixed episodes also records its score on them under a prefix (shallow water's
    # targets_, music's sheet_): another scene config than the one `fluidrl play` plays
    for key, (mean, low, high) in record["test"]["metrics"].items():
        if key not in today and key.split("_", 1)[0] + "_" in ("targets_", "sheet_"):
            continue
        assert today[key][1] <= mean <= today[key][2], (key, mean, today[key])
        assert low <= today[key][0] <= high, (key, today[key], (mean, low, high))


def record_episodes(name: str) -> int:
    import json

    from fluidrl.controllers import shipped_file

    return int(json.loads(shipped_file(name).with_suffix(".json").read_text())["test"]["episodes"])


def test_sampled_fields_go_to_hdf5_and_pretrain_the_autoencoder(tmp_path: Path) -> None:
    from fluidrl.log.hdf5 import ArrayAppender, read_h5

    tr = _trainer(tmp_path / "run", AlgoConfig(**{**ALGO.__dict__, "iterations": 1}))
    writer = ArrayAppender(tmp_path / "fields.h5", "field", attrs={"config": "{}"})
    tr.field_writer = writer
    tr.run()
    writer.close()
    arrays, attrs = read_h5(tmp_path / "fields.h5")
    assert arrays["field"].shape == (ALGO.trajectories * ALGO.horizon, 2, 24, 40) and attrs["config"] == "{}"
    assert not (tmp_path / "fields.h5.tmp").exists()
    fresh = _trainer(tmp_path / "fresh")
    first = fresh.pretrain_autoencoder(arrays["field"], 1)
    last = fresh.pretrain_autoencoder(arrays["field"], 60)
    assert last < first                                   # Eq. 3 falls on the file's fields


def test_autoencoder_window_keeps_earlier_iterations_and_resumes(tmp_path: Path) -> None:
    algo = AlgoConfig(**{**ALGO.__dict__, "iterations": 3, "ae_window": 2})
    whole = _trainer(tmp_path / "whole", algo)
    whole.run()
    assert len(whole.ae_buffer) == 1 and whole.ae_buffer[0].shape[0] == algo.trajectories * algo.horizon
    part = _trainer(tmp_path / "part", AlgoConfig(**{**algo.__dict__, "iterations": 2}))
    part.run()
    resumed = _trainer(tmp_path / "part", algo)
    resumed.restore(tmp_path / "part")
    resumed.run()
    _same_state(resumed.policy.state_dict(), whole.policy.state_dict())


def test_ball_game_trains_one_network_for_both_players_and_plays_head_to_head(tmp_path: Path) -> None:
    """``fluidrl train`` on a ball game: T = 4 trajectories are both players of 2 games; the
    evaluation reports self-play and the head-to-head game against the scripted player, and keeps
    the evaluated policies, which ``fluidrl play`` then pits against each other."""
    run = tmp_path / "zs"
    r = _fluidrl("train", "scene=ballgame_zerosum", *CLI_TINY[:2], "scene.steps=12", "algo.trajectories=4",
                 "algo.ae_steps=2", "algo.iterations=2", "eval_episodes=2", "eval_every=1", "progress=false",
                 f"hydra.run.dir={run}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = (run / "metrics.csv").read_text().splitlines()
    header = rows[0].split(",")
    assert {"eval/won", "eval/h2h_won", "eval/h2h_lost", "eval/h2h_draw", "eval/rally"} <= set(header)
    samples = [float(line.split(",")[header.index("samples")]) for line in rows[1:]]
    assert samples == [4 * 12, 8 * 12]          # T x N an iteration: 2 games x 2 players x 12 steps
    assert sorted(p.name for p in (run / "policies").iterdir()) == ["policy_00001.pt", "policy_00002.pt"]
    from fluidrl.rl.trainer import load_policy, policy_mode

    _, meta = load_policy(run / "policies" / "policy_00001.pt")
    assert (policy_mode(meta), meta["iteration"]) == ("sampled", 1)   # an opponent plays it as it was trained
    r = _fluidrl("play", "scene=ballgame_zerosum", f"controller={run}", f"opponent={run}/policies/policy_00001.pt",
                 *CLI_TINY[:2], "scene.steps=12", "episodes=2", "record=false", f"hydra.run.dir={tmp_path / 'p'}",
                 cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "frames/s" in r.stdout


def test_traces_plot_one_panel_per_key_and_skip_empty_cells(tmp_path: Path) -> None:
    from fluidrl.rl.curves import plot_traces

    f = tmp_path / "metrics.csv"
    f.write_text("iteration,train/drift,train/delta\n1,0.001,0.01\n2,,0.02\n3,0.002,0.04\n")
    out = plot_traces([f, f], tmp_path / "traces.png", "t", ["train/drift", "train/delta"], labels=["a", "b"])
    assert out.is_file() and out.stat().st_size > 1000 and not list(tmp_path.glob(".*.tmp.png"))
