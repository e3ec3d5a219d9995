"""Bad inputs, as a new user types them: each is refused up front with one line naming the key and
what is allowed, exit status 2, and no run directory.

Each row is (name, command line as a shell splits it, the first words of the message after
``fluidrl: ``); ``{tmp}``
stands for the test's scratch directory, which holds a finished run of each command, a failed
run's record, a file, a directory in use, two files that are not policies, a checkpoint without
the training state and a file of fields of another grid (:func:`_scratch`); ``{shipped}`` for the
shipped controllers' folder. The command runs in process through ``fluidrl.cli.main.main`` with
the run step replaced by a marker, so an input that would run shows up as a failure ("ran")
instead of running; ``tests/test_cli.py`` runs a few of them through the installed executable.
Ray counts as not installed, whatever this machine has.

Below the table: a corrupt job record in a sweep counts as unfinished, and a run that fails once
it started ends in one line naming what it kept and how to go on, its traceback in a file.
"""

from __future__ import annotations

import os
import shlex
from pathlib import Path

import pytest

from fluidrl import app
from fluidrl.cli import main as cli
from fluidrl.controllers import HERE as SHIPPED

CORPUS = [
    # runs never lose results: finished runs, the working directory, files, directories in use
    ("play_into_a_finished_play", "play hydra.run.dir={tmp}/done_play", "hydra.run.dir={tmp}/done_play already holds a run's results (play.json)"),
    ("play_into_the_working_directory_with_results", "play hydra.run.dir=.", "hydra.run.dir=. already holds a run's results"),
    ("play_with_an_empty_run_dir", "play hydra.run.dir=", "hydra.run.dir is empty"),
    ("bench_into_a_finished_bench", "bench hydra.run.dir={tmp}/done_bench", "hydra.run.dir={tmp}/done_bench already holds a run's results (bench.json)"),
    ("train_into_a_training_run", "train hydra.run.dir={tmp}/done_train", "hydra.run.dir={tmp}/done_train already holds a training run (trainer.pt); give resume="),
    ("play_into_a_file", "play hydra.run.dir={tmp}/a_file", "hydra.run.dir={tmp}/a_file is a file"),
    ("bench_into_a_file", "bench hydra.run.dir={tmp}/a_file/run", "hydra.run.dir={tmp}/a_file/run: {tmp}/a_file is a file"),
    ("play_into_a_directory_in_use", "play hydra.run.dir={tmp}/in_use", "hydra.run.dir={tmp}/in_use is in use by a running fluidrl job"),
    ("sweep_into_a_finished_job", "play -m seed=0,1 hydra.sweep.dir={tmp}/sweep", "hydra.sweep.dir={tmp}/sweep/1 already holds a run's results"),
    # ... whichever command made them: a run of another command, a failed run's record, a sweep around a run
    ("train_into_a_play_run", "train hydra.run.dir={tmp}/done_play", "hydra.run.dir={tmp}/done_play already holds a run's results (play.json); give another directory"),
    ("play_into_a_training_run", "play hydra.run.dir={tmp}/done_train", "hydra.run.dir={tmp}/done_train already holds a training run (trainer.pt); give another directory"),
    ("bench_into_a_play_run", "bench hydra.run.dir={tmp}/done_play", "hydra.run.dir={tmp}/done_play already holds a run's results (play.json)"),
    ("play_into_a_failed_run", "play hydra.run.dir={tmp}/failed_run", "hydra.run.dir={tmp}/failed_run already holds a run's results (result.json)"),
    ("multirun_into_a_training_run", "play -m seed=0,1 hydra.sweep.dir={tmp}/done_train", "hydra.sweep.dir={tmp}/done_train already holds a training run (trainer.pt)"),
    ("sweep_into_a_play_run", "sweep hydra.sweep.dir={tmp}/done_play", "hydra.sweep.dir={tmp}/done_play already holds a run's results (play.json)"),
    ("sweep_job_into_a_play_run", "sweep sweep=base reward.w_v=0,1 hydra.sweep.dir={tmp}/sweep", "hydra.sweep.dir={tmp}/sweep/1 already holds a run's results (play.json)"),
    ("overwrite_not_a_bool", "play overwrite=maybe", "overwrite: Value 'maybe' is not a valid bool"),
    # stability: the time step against the tested CFL number, finite numbers only
    ("play_dt_10", "play solver.dt=10", "solver.dt=10 s moves the flow"),
    ("bench_dt_10", "bench solver.dt=10", "solver.dt=10 s moves the flow"),
    ("music_at_3x_dt", "play scene=music solver.dt=0.06", "solver.dt=0.06 s moves the flow"),
    ("jet_speed_1e6", "play scene.jets.0.speed=1e6", "solver.dt=0.02 s moves the flow"),
    ("body_init_speed_1e6", "play scene.init_speed=1e6", "solver.dt=0.02 s moves the flow"),
    ("dt_inf", "play solver.dt=inf", "solver.dt must be a finite number"),
    ("dt_nan", "play solver.dt=nan", "solver.dt must be a finite number"),
    ("nu_inf", "play solver.viscosity.nu=inf", "solver.viscosity.nu must be a finite number"),
    ("gravity_inf", "play solver.gravity=inf", "solver.gravity must be a finite number"),
    ("width_inf", "play solver.width=inf", "solver.width must be a finite number"),
    ("bench_width_inf", "bench solver.width=inf", "solver.width must be a finite number"),
    ("pressure_tol_nan", "bench solver.pressure.tol=nan", "solver.pressure.tol must be a finite number"),
    ("blowup_energy_inf", "play solver.blowup.max_kinetic_energy=inf", "solver.blowup.max_kinetic_energy must be a finite number"),
    ("jet_speed_inf", "play scene.jets.0.speed=inf", "scene.jets[0].speed must be a finite number"),
    ("body_radius_inf", "play scene.body.radius=inf", "scene.body.radius must be a finite number"),
    ("init_box_inf", "play scene.init_box=[2.2,2.8,1.3,inf]", "scene.init_box"),
    ("target_nan", "play scene.target=[2.5,nan]", "scene.target"),
    ("reward_weight_inf", "play reward.w_c=inf", "reward.w_c must be a finite number"),
    ("bench_ball_larger_than_the_domain", "bench bench.ball.radius=10", "bench.ball: a body of bounding radius 10 m does not fit"),
    ("bench_cross_arm_larger_than_the_domain", "bench bench.cross.arm_length=4 bench.cross.arm_width=1", "bench.cross: a body of bounding radius"),
    # cross-key rules, refused before anything is built
    ("liquid_scene_with_the_smoke_solver", "play scene=balance_liquid_ball solver=default", "scene.fluid=liquid needs solver=liquid (conf/solver/liquid.yaml): solver.buoyancy must be 'hydrostatic' for a liquid flow, got 'reduced_gravity'"),
    ("music_with_reduced_gravity", "play scene=music solver.buoyancy=reduced_gravity", "scene.fluid=liquid needs solver=liquid (conf/solver/liquid.yaml): solver.buoyancy must be 'hydrostatic' for a liquid flow"),
    ("liquid_with_multigrid", "play scene=balance_liquid_ball solver.pressure.method=mgpcg", "scene.fluid=liquid needs solver=liquid (conf/solver/liquid.yaml): solver.pressure.method must be 'mic0pcg' for a liquid flow"),
    ("liquid_with_the_trapezoidal_split", "play scene=balance_liquid_ball solver.pressure_split=trapezoidal", "scene.fluid=liquid needs solver=liquid (conf/solver/liquid.yaml): solver.pressure_split must be 'plain' for a liquid flow"),
    ("zerosum_reward_on_balance", "play reward=zerosum", "reward.kind must be 'balance' for scene kind 'balance'"),
    ("balance_reward_on_music", "play scene=music reward=balance", "reward.kind must be 'music' for scene kind 'music'"),
    ("one_periodic_side_x", "play scene.left=periodic", "scene.right.kind must be periodic exactly when scene.left.kind is periodic"),
    ("one_periodic_side_y", "play scene.top=periodic", "scene.top.kind must be periodic exactly when scene.bottom.kind is periodic"),
    ("open_floor_under_a_floor_jet", "play scene.bottom=open", "scene.jets[0].side must be a wall side"),
    ("multigrid_on_an_odd_periodic_grid", "play scene.left=periodic scene.right=periodic solver.nx=165 solver.ny=99", "solver.nx, solver.ny: multigrid can only coarsen"),
    ("music_body_too_big_for_the_pads", "play scene=music scene.body.radius=1.3 scene.init_box=[2.4,2.6,1.3,1.31]", "scene.init_box must be below the pads"),
    # a melody: its notation, its tempo against what the jet can serve, its length against the episode's
    ("music_melody_unknown_note", "play scene=music 'scene.melody=do re xa'", "scene.melody (note 3) must be a note name: do re mi fa sol la ti (so, si), or C D E F G A B, with an optional :beats (do:2, re:1/2), got 'xa'"),
    ("music_melody_sharp", """play scene=music 'scene.melody="F# G"'""", "scene.melody (note 1) must be a note name: do re mi fa sol la ti (so, si), or C D E F G A B, with an optional :beats (do:2, re:1/2), got 'F#'"),
    ("music_melody_flat", "play scene=music scene.melody=Bb", "scene.melody (note 1) must be a note name"),
    ("music_melody_beat_not_a_number", "play scene=music 'scene.melody=do:1 re:x'", "scene.melody (note 2) must be name:beats with beats a number in (0, 1000] (do:2, re:1/2, mi:1.5), got 're:x'"),
    ("music_melody_beat_zero", "play scene=music 'scene.melody=do re:0'", "scene.melody (note 2) must be name:beats with beats a number in (0, 1000]"),
    ("music_melody_beat_empty", "play scene=music 'scene.melody=do: re'", "scene.melody (note 1) must be name:beats with beats a number in (0, 1000]"),
    ("music_melody_beat_twice", "play scene=music scene.melody=do:1:2", "scene.melody (note 1) must be name:beats with beats a number in (0, 1000]"),
    ("music_tempo_without_a_melody", "play scene=music scene.tempo=60", "scene.tempo must be 0 without a scene.melody (the random sheets' times are scene.first_time's and scene.spacing's), got 60.0"),
    ("music_tempo_negative", "play scene=music scene.melody=do scene.tempo=-1", "scene.tempo must be >= 0 beats per minute"),
    ("music_tempo_inf", "play scene=music scene.melody=do scene.tempo=inf", "scene.tempo must be a finite number"),
    ("music_tempo_faster_than_the_jet", "play scene=music 'scene.melody=do re mi' scene.tempo=60", "scene.tempo must be <= 20 beats per minute for this melody (or 0, that fastest tempo): its shortest note (1 beat) lasts at least 3 s, the longer of 2 t_ac = 2 s"),
    ("music_tempo_faster_than_a_half_note", "play scene=music 'scene.melody=do:1/2 re:2 mi' scene.tempo=20", "scene.tempo must be <= 10 beats per minute for this melody (or 0, that fastest tempo): its shortest note (1/2 beat)"),
    ("music_tempo_overlapping_windows", "play scene=music 'scene.melody=do re' scene.t_ac=2 scene.tempo=20 scene.steps=1000", "scene.tempo must be <= 15 beats per minute for this melody (or 0, that fastest tempo): its shortest note (1 beat) lasts at least 4 s, the longer of 2 t_ac = 4 s"),
    ("music_melody_past_the_episode", "play scene=music 'scene.melody=do re mi fa sol la ti do'", "scene.melody must be a melody whose last window closes within the episode (500 steps of 0.02 s); scene.steps >= 1175 or fewer notes: its last t* + t_ac, got 23.5"),
    ("music_slow_melody_past_the_episode", "play scene=music 'scene.melody=do re' scene.tempo=6", "scene.melody must be a melody whose last window closes within the episode (500 steps of 0.02 s); scene.steps >= 625, a faster scene.tempo or fewer notes"),
    ("zerosum_without_a_mirrored_ceiling", "play scene=ballgame_zerosum scene.body.mirror_sides=[]", "scene.body.mirror_sides"),
    ("scene_kind_changed_by_hand", "play scene.kind=music", "scene.kind=music: the scene's keys are a balance scene's"),
    ("scene_kind_unknown", "play scene.kind=golf", "scene.kind must be one of"),
    ("non_square_cells", "play solver.nx=161", "solver.height must be height/ny == width/nx"),
    ("dump_dir_is_a_file", "play solver.blowup.dump_dir={tmp}/a_file", "solver.blowup.dump_dir={tmp}/a_file is a file"),
    ("bench_dump_dir_is_a_file", "bench solver.blowup.dump_dir={tmp}/a_file", "solver.blowup.dump_dir={tmp}/a_file is a file"),
    ("controller_file_not_a_checkpoint", "play controller={tmp}/garbage_policy", "controller: {tmp}/garbage_policy/policy.pt is not a fluidrl checkpoint"),
    ("controller_checkpoint_not_a_policy", "play controller={tmp}/not_a_policy", "controller: {tmp}/not_a_policy/policy.pt is not a fluidrl policy (no entry 'policy')"),
    ("controller_missing", "play controller={tmp}/nothing", "controller must be one of"),
    ("controller_name_unknown", "play controller=smart", "controller must be one of"),
    ("controller_shipped_name_mistyped", "play controller=balance_smoke_bal", "controller must be one of ('random', 'scripted', 'idle'), a shipped controller (balance_smoke_ball, ballgame_winwin, ballgame_zerosum, shallow_water), "),
    ("opponent_shipped_name_mistyped", "play scene=ballgame_zerosum opponent=balance_smoke_bal", "opponent must be one of ('random', 'scripted', 'idle'), a shipped controller (balance_smoke_ball, ballgame_winwin, ballgame_zerosum, shallow_water), "),
    ("opponent_shipped_for_another_scene", "play scene=ballgame_zerosum opponent=balance_smoke_ball", "opponent: {shipped}/balance_smoke_ball.pt was trained with scene='balance_smoke_ball', this config gives 'ballgame_zerosum' (an opponent plays on the controller's scene and grid)"),
    ("play_seed_negative", "play seed=-1", "seed must be >= 0"),
    ("sweep_second_job_seed_negative", "play -m seed=0,-1", "seed must be >= 0"),
    ("sweep_second_job_dt_10", "play -m solver.dt=0.02,10", "solver.dt=10 s moves the flow"),
    ("train_seed_negative", "train seed=-1", "seed must be in [0, 2^31)"),
    # fluidrl sweep: the grid file, the sweep section, every job of the grid
    ("sweep_unknown_grid", "sweep sweep=nothing", "In 'train': Could not find 'sweep/nothing'; options: "),
    ("sweep_scene_without_grid", "sweep scene=ballgame_winwin", "scene=ballgame_winwin has no default grid"),
    ("sweep_name_with_a_slash", "sweep sweep.name=a/b", "sweep.name must be a directory name without '/'"),
    ("sweep_top_0", "sweep sweep.top=0", "sweep.top must be in [1, 100]"),
    ("sweep_interval_on_a_grid", "sweep reward.w_v=interval(0,1)", "override reward.w_v=interval(0,1): the basic sweeper"),
    ("sweep_second_value_bad", "sweep reward.w_v=0 reward.w_e=0 algo.trajectories=2,0", "algo.trajectories must be in [1, 1024], got 0 (job 1 of 4"),
    ("sweep_grid_without_jobs", "sweep sweep=base seed=range(0,0)", "the sweep has no jobs: seed=range(0,0) gives no values"),
    ("multirun_without_jobs", "play -m scene=glob(nothing*)", "the sweep has no jobs: scene=glob(nothing*) gives no values"),
    # what a run would find out only once it started: its inputs' headers, optional dependencies, a scene's numerics
    ("train_pretrain_of_another_grid", "train pretrain={tmp}/fields_40x24.h5", "pretrain: {tmp}/fields_40x24.h5 holds fields of shape (2, 24, 40), this run observes (2, 48, 80)"),
    ("train_pretrain_of_another_scene", "train scene=shallow_water solver.nx=40 solver.ny=24 pretrain={tmp}/fields_40x24.h5", "pretrain: {tmp}/fields_40x24.h5 holds fields of shape (2, 24, 40), this run observes (3, 24, 40)"),
    ("train_on_ray_without_ray", "train ray_workers=2", "ray_workers=2 needs ray to sample on Ray actors, and it is not installed: pip install 'fluidrl[ray]'"),
    ("train_resume_without_the_training_state", "train resume={tmp}/stateless_train", "resume: {tmp}/stateless_train/trainer.pt lacks the training state a run resumes from (no delta, policy,"),
    ("shallow_water_without_gravity", "play scene=shallow_water solver.gravity=0", "solver.gravity must be > 0 m/s^2 for shallow water"),
    ("shallow_water_wider_than_its_kernels", "train scene=shallow_water solver.nx=2100 solver.ny=1260", "solver.nx must be <= 2052 (the row buffers of the hydrostatic kernels)"),
    # inputs that would do nothing on the chosen scene or policy
    ("play_opponent_on_a_one_player_scene", "play opponent=scripted", "opponent=scripted: scene balance_smoke_ball has one player"),
    ("play_shipped_opponent_on_a_one_player_scene", "play controller=balance_smoke_ball opponent=balance_smoke_ball", "opponent={shipped}/balance_smoke_ball.pt: scene balance_smoke_ball has one player"),
    ("train_pretrain_without_an_autoencoder", "train policy=mlp pretrain={tmp}/fields_40x24.h5", "pretrain: policy.encoder=none has no autoencoder to pre-train"),
    ("train_save_fields_without_fields", "train policy=mlp scene.observation=low_dim save_fields=true", "save_fields=true: scene.observation=low_dim samples no fields"),
    ("train_a_ball_game_odd_trajectories", "train scene=ballgame_winwin algo.trajectories=3", "algo.trajectories: an even number for a ball game"),
    ("train_a_ball_game_on_ray", "train scene=ballgame_zerosum ray_workers=2", "ray_workers: 0 for a ball game"),
    ("play_opponent_missing", "play scene=ballgame_zerosum opponent={tmp}/nothing", "opponent must be one of ('random', 'scripted', 'idle')"),
    ("train_field_policy_on_low_dim", "train scene.observation=low_dim", "policy.encoder=small needs scene.observation=field"),
    ("train_pretrain_not_hdf5", "train pretrain={tmp}/a_file", "pretrain: {tmp}/a_file is not an HDF5 file"),
    ("train_pretrain_missing", "train pretrain={tmp}/nothing.h5", "pretrain: no file"),
    ("train_resume_missing", "train resume={tmp}/nothing", "resume: no file"),
    ("train_mean_init_length", "train policy.mean_init=[0.1]", "policy.mean_init: empty or 3 values"),
    ("train_log_std_init_length", "train policy.log_std_init=[-1,-1]", "policy.log_std_init: one value or 3"),
    ("train_shallow_log_std_init_length", "train scene=shallow_water policy.log_std_init=[-1,-1,-1]", "policy.log_std_init: one value or 5"),
    ("train_iterations_zero", "train algo.iterations=0", "algo.iterations must be in [1, 1e6]"),
    ("train_trajectories_zero", "train algo.trajectories=0", "algo.trajectories must be in [1, 1024]"),
    # memory
    ("play_memory", "play solver.nx=4000 solver.ny=2400 solver.dt=0.0005 episodes=256", "solver.nx, solver.ny, episodes: the run would hold"),
    ("play_video_memory", "play solver.nx=1600 solver.ny=960 solver.dt=0.002 episodes=1 video=true video_fps=120 scene.steps=2000", "solver.nx, solver.ny, episodes, video=true: the run would hold"),
    ("bench_memory", "bench solver.nx=4000 solver.ny=2400 solver.dt=0.001 bench.batch=64", "solver.nx, solver.ny, bench.batch: the run would hold"),
    ("train_memory", "train solver.nx=1600 solver.ny=960 solver.dt=0.002 algo.trajectories=64", "solver.nx, solver.ny, algo.trajectories, eval_episodes, algo.horizon: the run would hold"),
    # ranges and types of single keys
    ("episodes_zero", "play episodes=0", "episodes must be in [1, 256]"),
    ("episodes_1000", "play episodes=1000", "episodes must be in [1, 256]"),
    ("video_fps_zero", "play video_fps=0", "video_fps must be in [1, 120]"),
    ("record_every_zero", "play record_every=0", "record_every must be >= 1"),
    ("threads_negative", "play solver.threads=-1", "solver.threads must be >= 0"),
    ("steps_zero", "play scene.steps=0", "scene.steps must be in [1, 1e5]"),
    ("tilt_max_90", "play scene.jets.0.tilt_max=90", "scene.jets[0].tilt_max must be in [0, 90) degrees"),
    ("jet_speed_negative", "play scene.jets.0.speed=-1", "scene.jets[0].speed must be >= 0 m/s"),
    ("jet_defaults_tilt_max_90", "play scene.jet_defaults.tilt_max=90", "scene.jet_defaults.tilt_max (of scene.jets[0]) must be in [0, 90) degrees"),
    ("jet_defaults_speed_inf", "play scene=ballgame_winwin scene.jet_defaults.speed=inf", "scene.jet_defaults.speed must be a finite number"),
    ("jet_defaults_key_unknown", "play scene.jet_defaults.sped=12", "unknown key scene.jet_defaults.sped"),
    ("jet_entry_key_unknown", "play scene=ballgame_zerosum scene.jets.1.sped=12", "unknown key scene.jets[1].sped"),
    ("jet_defaults_speed_negative", "play scene=ballgame_zerosum scene.jet_defaults.speed=-1", "scene.jet_defaults.speed (of scene.jets[0]) must be >= 0 m/s"),
    ("liquid_depth_above_the_ceiling", "play scene=balance_liquid_ball scene.liquid_depth=5", "scene.liquid_depth must be in (0, 3) m"),
    ("extrapolation_layers_zero", "play scene=music solver.liquid.extrapolation_layers=0", "solver.liquid.extrapolation_layers must be in [1, 32]"),
    ("advection_unknown", "play solver.advection=upwind", "solver.advection must be one of"),
    ("nx_not_a_number", "play solver.nx=abc", "solver.nx:"),
    ("bench_mode_unknown", "bench bench.mode=bogus", "bench.mode must be one of"),
    ("bench_no_cases", "bench bench.cases=[]", "bench.cases must be a non-empty list"),
    ("bench_train_unknown_network", "bench bench.cases=[train] bench.train_policies=[default,bogus]",
     "bench.train_policies[1]=bogus: not a training network"),
    ("bench_train_subsample_zero", "bench bench.train_subsample.paper=0", "bench.train_subsample.paper must be in (0, 1]"),
    ("bench_batch_zero", "bench bench.batch=0", "bench.batch must be in [1, 4096]"),
    # every count that allocates has a bound
    ("music_sheets_unbounded", "play scene=music scene.fixed_sheet=true scene.sheets=1000000000", "scene.sheets must be in [1, 10000]"),
    ("music_notes_unbounded", "play scene=music scene.notes=100000000 scene.spacing=[1e-9,1e-9]", "scene.notes must be in [1, 1000]"),
    ("steps_unbounded", "play scene.steps=100000000", "scene.steps must be in [1, 1e5]"),
    ("shallow_water_steps_unbounded", "play scene=shallow_water scene.steps=100000000", "scene.steps must be in [1, 1e5]"),
    ("shallow_water_sources_unbounded", "play scene=shallow_water scene.sources=100000", "scene.sources must be in [1, 64]"),
    ("jets_unbounded", "play scene.jets=[{},{},{},{},{},{},{},{},{}]", "scene.jets must be one to 8 jets"),
    ("policy_conv_filters_unbounded", "train policy=paper policy.conv=[[7,100000,2]]", "policy.conv must be a list of 1 to 8 [odd kernel in [1, 15], filters in [1, 512]"),
    ("policy_hidden_layers_unbounded", "train policy.hidden=[8,8,8,8,8,8,8,8,8]", "policy.hidden must be a list of 1 to 8 widths"),
    ("unknown_key", "play solver.bogus=1", "unknown key solver.bogus"),
    ("unknown_top_level_key", "play +bogus=1", "unknown key bogus"),
    ("unknown_scene_file", "play scene=nope", "In 'play': Could not find 'scene/nope'"),
    # the command line itself
    ("a_bare_equals_sign", "play =3", "cannot parse override '=3'"),
    ("cfg_bogus", "play --cfg bogus", "option --cfg must be one of job, hydra, all"),
    ("unknown_option", "play --bogus", "unknown option --bogus for 'fluidrl play'"),
    ("sweep_without_multirun", "play seed=0,1", "seed=0,1 is a sweep"),
]


def _scratch(tmp: Path) -> None:
    """A finished run of each command, a failed run's record, a file, two files that are not
    policies, a checkpoint without the training state, fields of a 40 x 24 grid, a working
    directory that holds a finished run."""
    import h5py
    import numpy as np
    import torch

    (tmp / "done_play").mkdir()
    (tmp / "done_play" / "play.json").write_text("{}")
    (tmp / "done_bench").mkdir()
    (tmp / "done_bench" / "bench.json").write_text("{}")
    (tmp / "done_train").mkdir()
    (tmp / "done_train" / "trainer.pt").write_bytes(b"")
    (tmp / "a_file").write_text("not a directory")
    (tmp / "sweep" / "1").mkdir(parents=True)
    (tmp / "sweep" / "1" / "play.json").write_text("{}")
    (tmp / "garbage_policy").mkdir()
    (tmp / "garbage_policy" / "policy.pt").write_bytes(os.urandom(64))
    (tmp / "not_a_policy").mkdir()
    meta = {"scene": "balance_smoke_ball", "observation": "field", "grid": [160, 96]}
    torch.save({"meta": meta, "iteration": 3}, tmp / "not_a_policy" / "policy.pt")
    (tmp / "cwd").mkdir()
    (tmp / "cwd" / "play.json").write_text("{}")
    (tmp / "failed_run").mkdir()
    (tmp / "failed_run" / "result.json").write_text('{"status": "failed"}')
    (tmp / "stateless_train").mkdir()
    torch.save({"meta": meta, "iteration": 3}, tmp / "stateless_train" / "trainer.pt")
    with h5py.File(tmp / "fields_40x24.h5", "w") as f:
        f["field"] = np.zeros((3, 2, 24, 40), np.float32)


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory):
    from fluidrl.log.files import RunDirLock

    tmp = tmp_path_factory.mktemp("corpus")
    _scratch(tmp)
    with RunDirLock(tmp / "in_use"):   # a run writing there now
        yield tmp


@pytest.mark.parametrize(("name", "line", "first_words"), CORPUS, ids=[row[0] for row in CORPUS])
def test_bad_input_is_refused_in_one_line(scratch: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture,
                                          name: str, line: str, first_words: str) -> None:
    monkeypatch.chdir(scratch / "cwd")
    # the memory rows are refused against a 16 GiB machine, whatever this one has
    monkeypatch.setattr(app.configs, "machine_memory", lambda: 16 * 2**30)
    monkeypatch.setattr(app.configs, "installed", lambda module: module != "ray")
    ran = []
    monkeypatch.setattr(cli, "_run", lambda *args: ran.append(args))
    before = _tree(scratch)
    args = [arg.replace("{tmp}", str(scratch)) for arg in shlex.split(line)]
    with pytest.raises(SystemExit) as exit_info:
        cli.main(args)
        pytest.fail(f"ran: {line}")
    err = capsys.readouterr().err
    assert not ran
    assert exit_info.value.code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    expected = first_words.replace("{tmp}", str(scratch)).replace("{shipped}", str(SHIPPED))
    assert lines[0].startswith("fluidrl: " + expected), lines[0]
    assert _tree(scratch) == before   # no run directory, nothing written


def test_the_corpus_covers_every_command_and_enough_inputs() -> None:
    commands = {line.split(" ")[0] for _, line, _ in CORPUS}
    assert commands == set(cli.COMMANDS)
    assert len(CORPUS) >= 60 and len({row[0] for row in CORPUS}) == len(CORPUS)


@pytest.mark.parametrize("line", [
    "play hydra.run.dir={tmp}/done_play overwrite=true",
    "bench hydra.run.dir={tmp}/done_bench overwrite=true",
    "play hydra.run.dir={tmp}/fresh",
    "play scene=ballgame_zerosum opponent=random",           # a ball game's right player
    "train hydra.run.dir={tmp}/stateless_train overwrite=true",
    "play scene=music solver.dt=0.04",                       # twice the shipped CFL number: the tested limit
    "play scene=music 'scene.melody=C:1/2 d:1/2 Mi' scene.tempo=10",   # the fastest tempo: half notes of 3 s
    "play scene=music 'scene.melody=do re mi fa sol la ti do' scene.steps=1175",   # the shortest episode that fits
])
def test_good_input_reaches_the_run(scratch: Path, monkeypatch: pytest.MonkeyPatch, line: str) -> None:
    monkeypatch.chdir(scratch / "cwd")
    ran = []
    monkeypatch.setattr(cli, "_run", lambda *args: ran.append(args))
    assert cli.main([arg.replace("{tmp}", str(scratch)) for arg in shlex.split(line)]) == 0
    assert len(ran) == 1


API_CORPUS = [
    ("balance_smoke_ball", ["solver.dt=10"], "solver.dt=10 s moves the flow"),
    ("balance_smoke_ball", ["solver.gravity=inf"], "solver.gravity must be a finite number"),
    ("balance_liquid_ball", ["solver=default"], "scene.fluid=liquid needs solver=liquid"),
    ("balance_smoke_ball", ["scene.left=periodic"], "scene.right.kind must be periodic"),
    ("music", ["scene.kind=balance"], "scene.kind=balance: the scene's keys are a music scene's"),
    ("music", ["scene.melody=do re mi", "scene.tempo=60"], "scene.tempo must be <= 20 beats per minute"),
]


@pytest.mark.parametrize(("scene", "overrides", "first_words"), API_CORPUS)
def test_python_api_refuses_before_building(scene: str, overrides: list[str], first_words: str) -> None:
    """``fluidrl.app.make_env`` (gymnasium's entry point) checks the same rules, in one line."""
    from fluidrl.solver.config import ConfigError

    with pytest.raises(ConfigError) as info:
        app.make_env(scene, overrides)
    message = str(info.value)
    assert message.startswith(first_words) and "\n" not in message, message


def test_default_run_directories_differ_within_a_second() -> None:
    """Two runs started in the same second get two directories: the name carries microseconds."""
    from hydra import compose, initialize_config_module

    with initialize_config_module(app.CONFIG_MODULE, version_base="1.3"):
        dirs = {compose("play", return_hydra_config=True).hydra.run.dir for _ in range(3)}
    assert len(dirs) == 3, dirs


def test_the_resume_check_asks_for_what_the_trainer_saves(tmp_path: Path) -> None:
    """``check_resume_state`` refuses a trainer.pt without the entries ``Trainer.restore`` reads;
    every one of them is in what ``Trainer.state`` saves (a trainer on Pendulum, no solver)."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    from fluidrl.bench.pendulum import _env
    from fluidrl.rl.checkpoint import RESUME_KEYS
    from fluidrl.rl.config import AlgoConfig, PolicyConfig, TrainConfig
    from fluidrl.rl.trainer import Trainer

    env = gym.vector.SyncVectorEnv([_env], autoreset_mode=AutoresetMode.SAME_STEP)
    trainer = Trainer(env, PolicyConfig(encoder="none", log_std_init=[0.0]), AlgoConfig(trajectories=1), TrainConfig(),
                      tmp_path, horizon=4)
    assert set(RESUME_KEYS) <= set(trainer.state())


def test_a_launcher_whose_plugin_is_missing_names_the_extra_that_brings_it(monkeypatch: pytest.MonkeyPatch,
                                                                          capsys: pytest.CaptureFixture,
                                                                          tmp_path: Path) -> None:
    import importlib.util

    if importlib.util.find_spec("hydra_plugins.hydra_ray_launcher") is not None:
        pytest.skip("Hydra's Ray launcher is installed here")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["sweep", "hydra/launcher=ray_cluster"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("fluidrl: In 'hydra/launcher/ray_cluster': Could not load 'hydra/launcher/ray': the config of "
                          "a Hydra plugin that is not installed (pip install 'fluidrl[ray]')"), err
    assert not any(tmp_path.iterdir())


def test_a_job_with_a_corrupt_record_counts_as_unfinished_and_runs_again(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                         capsys: pytest.CaptureFixture) -> None:
    """A job directory whose result.json is no result record (cut short, edited by hand): the
    sweep's check counts the job as one to run, and the job keeps the file aside, says so in one
    line and trains again."""
    from fluidrl.app.configs import compose

    monkeypatch.chdir(tmp_path)
    job = tmp_path / "sweep" / "0"
    job.mkdir(parents=True)
    (job / "result.json").write_text('{"schema": "fluidrl.result/1", "status": "fini')
    monkeypatch.setattr(cli, "_run", lambda *args: None)
    assert cli.main(["sweep", "sweep=base", "seed=0", f"hydra.sweep.dir={tmp_path / 'sweep'}"]) == 0
    assert "1 jobs, 0 finished before, 1 to run" in capsys.readouterr().out

    trained = []
    monkeypatch.setattr(app.sweep, "run_train", lambda cfg, out, reraise: trained.append(cfg.overwrite))
    app.run_sweep_job(compose("train", ["+sweep=base", "seed=0"]), job)
    said = [line for line in capsys.readouterr().out.splitlines() if "result.json" in line]
    assert said == [f"{job}: its result.json is no result record (kept as result.0.json): the job counts as "
                    "unfinished and runs again"]
    assert (job / "result.0.json").is_file() and not (job / "result.json").exists()
    assert trained == [True]


TINY_TRAIN = ["solver.threads=1", "torch_threads=1", "solver.nx=40", "solver.ny=24", "scene.steps=8", "algo.iterations=3",
              "algo.trajectories=2", "eval_episodes=2", "test_episodes=2", "progress=false"]


@pytest.mark.parametrize(("error", "status"), [("blow_up", "diverged"), ("diverged", "diverged"), ("worker", "failed")])
def test_a_run_that_fails_once_started_ends_in_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture, error: str, status: str) -> None:
    """A tiny in-process ``fluidrl train`` whose third iteration fails, two being checkpointed: a
    numerical blow-up (the solver's BlowUpError, its state dumped), a diverged update
    (TrainingDiverged) or a sampling worker that died. One line on stderr says what happened,
    where the dump and the last checkpoint are and the command that resumes, exit status 1; the
    traceback is in the run's error.txt and result.json keeps the status."""
    import json

    from fluidrl.rl.trainer import Trainer, TrainingDiverged
    from fluidrl.solver import BlowUpError

    run = tmp_path / "run"
    dump = run / "blowup_balance_smoke_ball_step5.h5"
    errors = {"blow_up": BlowUpError(f"blow-up in scene 'balance_smoke_ball' at step 5: kinetic energy 3e+07 > 1e+06; "
                                     f"state dumped to {dump}", 5, "balance_smoke_ball", dump),
              "diverged": TrainingDiverged("iteration 3: the KL of the policy to the sampling one is nan"),
              "worker": RuntimeError("the sampling worker died (exit code 137)")}

    def fail(self):
        self.iteration = 2
        self.save()   # as the two finished iterations left it
        raise errors[error]

    monkeypatch.setattr(Trainer, "iterate", fail)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["train", *TINY_TRAIN, f"hydra.run.dir={run}"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 1, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith(f"fluidrl: train {status}: {type(errors[error]).__name__}: {str(errors[error])}; "), line
    assert (f"; the last checkpoint is {run / 'trainer.pt'} (iteration 2); fluidrl train resume={run} "
            f"{' '.join(TINY_TRAIN)} goes on from it; the traceback is in {run / 'error.txt'}") in line, line
    traceback = (run / "error.txt").read_text()
    assert traceback.startswith("Traceback") and type(errors[error]).__name__ in traceback
    result = json.loads((run / "result.json").read_text())
    assert result["status"] == status and result["error"].startswith(type(errors[error]).__name__)
