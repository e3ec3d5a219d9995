"""``fluidrl play``: seeded episodes of a scene under a controller, as fast as the solver goes or
paced in real time; prints each episode's task metrics, their means with 95 % intervals and the
frames per second; writes a Rerun recording of episode 0 (fields, body, jets, markers, each reward
term) and, with ``video=true``, an MP4 of it.

The results appear when the run completes, each file atomically: ``play.json``, ``play.rrd`` (and
``play.mp4``). A run stopped by Ctrl-C or an error keeps ``play.partial.rrd`` and
``play.partial.json`` (the episodes that had ended, ``"interrupted": true``) instead, so an
unfinished run never takes a finished run's names.

Every player of a ball game is driven by the same controller, each in its own (mirrored) frame,
unless ``opponent`` names another one for the right player (a head-to-head game).

:func:`play_overrides` resolves a learned controller on the command line, :func:`check_play` is
everything the command checks before it runs, :func:`run_play` runs it from a composed config and
:func:`run` from typed ones.
"""

from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from fluidrl.app.configs import CONTROLLERS, PLAY_KEYS, PlayConfig, estimate_memory, override_value, run_config, top_level
from fluidrl.app.runs import Results, check_run_dir, dumps_into, recorded, run_directory
from fluidrl.app.scene import announce_compilation, scene_job
from fluidrl.atomic import atomic_path, write_json_atomic
from fluidrl.log.files import Interrupted
from fluidrl.scenes import scene_classes
from fluidrl.solver.config import ConfigError

RESULTS = Results()


def play_overrides(overrides: list[str]) -> list[str]:
    """The command line of ``fluidrl play`` with learned controllers resolved: a shipped name in
    ``controller=`` or ``opponent=`` becomes its file (``fluidrl.controllers``), and the controller
    plays on the scene and grid it was trained on unless the command line sets them (``scene=``,
    ``solver.nx=``, ``solver.ny=``)."""
    from fluidrl.controllers import shipped_file

    for key in ("controller", "opponent"):
        path = shipped_file(override_value(overrides, key) or "")
        if path is not None:
            overrides = [*(ov for ov in overrides if ov.partition("=")[0].lstrip("+") != key), f"{key}={path}"]
    value = override_value(overrides, "controller")
    if value is None or value in CONTROLLERS:
        return overrides
    path = Path(value)
    from fluidrl.rl.trainer import policy_file

    if not policy_file(path).is_file():
        return overrides   # play_job refuses it in one line
    from fluidrl.rl.checkpoint import load

    meta = load(policy_file(path), "controller")["meta"]
    given = {ov.partition("=")[0].lstrip("+") for ov in overrides if "=" in ov}
    if "scene" not in given and meta.get("scene"):
        overrides = [f"scene={meta['scene']}", *overrides]
    if meta.get("grid") and not given & {"solver.nx", "solver.ny"}:
        overrides = [*overrides, f"solver.nx={meta['grid'][0]}", f"solver.ny={meta['grid'][1]}"]
    return overrides


def run_meta(scene, solver) -> dict:
    """What a checkpoint must agree with: the scene, its observation and the grid."""
    return {"scene": scene.name, "observation": scene.observation, "grid": [solver.nx, solver.ny]}


def check_controller(run_dir: str, scene, solver, key: str = "controller") -> None:
    """Refuse, in one line, a run directory whose policy was trained on another scene or grid."""
    from fluidrl.rl.checkpoint import load
    from fluidrl.rl.trainer import policy_file

    data = load(policy_file(run_dir), key)
    meta = data["meta"]
    want = run_meta(scene, solver)
    for entry, value in want.items():
        if meta.get(entry) != value:
            saved = meta.get(entry)
            hint = f"solver.nx={saved[0]} solver.ny={saved[1]}" if entry == "grid" and saved else f"{entry}={saved}"
            # the controller's scene and grid are the game's; an opponent must fit them
            hint = f"add {hint}" if key == "controller" else "an opponent plays on the controller's scene and grid"
            raise ConfigError(f"{key}: {run_dir} was trained with {entry}={saved!r}, this config gives {value!r} "
                              f"({hint})")
    # build the network and load its weights now, so a file that is not a policy is refused here
    from fluidrl.rl.trainer import load_policy

    try:
        load_policy(Path(run_dir))
    except Exception as exc:    # a checkpoint of something else: missing entries, other shapes
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if isinstance(exc, KeyError):
            first = f"no entry {exc}"
        raise ConfigError(f"{key}: {policy_file(run_dir)} is not a fluidrl policy ({first[:160]})") from None


def play_job(cfg: DictConfig):
    """Typed (play, scene, reward, solver) configs of the ``play`` command (whose own keys sit at
    the top level: ``fluidrl play controller=random video=true``)."""
    scene, reward, solver = scene_job(cfg, ("scene", "reward", "solver", *PLAY_KEYS))
    play = top_level(PlayConfig, cfg)
    play.validate()
    scene_class = scene_classes(scene.kind)[1]
    if play.opponent and scene_class.n_agents == 1:
        raise ConfigError(f"opponent={play.opponent}: scene {scene.name} has one player; opponent sets a ball game's right "
                          "player (leave it empty)")
    run_config(cfg)
    for key in ("controller", "opponent"):
        if getattr(play, key) not in (*CONTROLLERS, ""):
            check_controller(getattr(play, key), scene, solver, key)
    extra = {}
    if play.video and not scene_class.draws_frames:
        raise ConfigError(f"video=true draws 2D frames; scene.kind={scene.kind} is recorded in play.rrd only (video=false)")
    if play.video:
        # the frames of episode 0 are kept until the MP4 is written: FRAME_SCALE^2 RGB pixels a cell,
        # and the rows of a caption strip (counted for every scene: they are a few)
        from fluidrl.scenes.render import CAPTION_ROWS, FRAME_SCALE

        frames = scene.steps // max(1, round(1.0 / (solver.dt * play.video_fps))) + 1
        extra["video=true"] = 3 * FRAME_SCALE * solver.nx * (FRAME_SCALE * solver.ny + CAPTION_ROWS) * frames
    estimate_memory(solver, {"episodes": play.episodes}, extra)
    return play, scene, reward, solver


def check_play(cfg: DictConfig, directory: Path, key: str = "hydra.run.dir"):
    """Everything ``fluidrl play`` checks before it runs: :func:`play_job` and the run directory."""
    job = play_job(cfg)
    check_run_dir(key, directory, RESULTS, run_config(cfg).overwrite)
    return job


def run_play(cfg: DictConfig, output_dir: str | Path) -> dict:
    """Run ``fluidrl play``: episodes of a scene under a controller, metrics, recording, video."""
    out = Path(output_dir)
    play, scene, reward, solver = check_play(cfg, out)
    with run_directory(out), recorded("play", cfg, out) as result:
        result.value = run(play=play, scene=scene, reward=reward, solver=dumps_into(solver, out), output_dir=out)
        result.metrics = {k: list(v) for k, v in result.value["summary"].items()}
    return result.value


def make_controller(name: str, scene, seed: int):
    from fluidrl.scenes.env import idle_controller, random_controller
    from fluidrl.scenes.scripted import scripted_controller

    if name == "random":
        return random_controller(seed)
    if name == "scripted":
        return scripted_controller(scene)
    if name == "idle":
        return idle_controller
    return trained_controller(Path(name), seed)


def trained_controller(run_dir: Path, seed: int = 0):
    """The policy of a ``fluidrl train`` run (its ``best.pt``, else ``policy.pt``) as a controller,
    acting as its file says (``mode``: the sampled policy, its noise seeded by ``seed``, or the mean
    action); no decoder, no gradients."""
    import torch

    from fluidrl.rl.trainer import controller, load_policy, policy_mode

    policy, meta = load_policy(run_dir)
    if policy.uses_field:
        del policy.autoencoder.decoder_fc, policy.autoencoder.decoder_conv
    policy.requires_grad_(False)
    act_of = controller(policy, policy_mode(meta), seed)

    def act(obs: dict, scene, agent: int):
        with torch.inference_mode():
            return act_of(obs)

    return act


def run(play: PlayConfig, scene, reward, solver, output_dir: Path) -> dict:
    """Play ``play.episodes`` episodes and write ``play.json``, ``play.rrd`` (and ``play.mp4``)."""
    from rich.console import Console
    from rich.table import Table

    from fluidrl.scenes.record import RerunLogger, log_scene_frame
    from fluidrl.scenes import build_scene
    from fluidrl.scenes.evaluate import evaluate

    console = Console()
    output_dir.mkdir(parents=True, exist_ok=True)
    announce_compilation(scene)
    sc = build_scene(scene, reward, solver, batch=play.episodes)
    if play.controller not in CONTROLLERS or play.opponent not in (*CONTROLLERS, ""):
        from fluidrl.runtime import ThreadPolicy, set_threads

        set_threads(ThreadPolicy(solver.threads, 1))   # one torch thread: a second one spins beside the solver's
    controller = make_controller(play.controller, sc, play.seed)
    controllers = [controller] * sc.n_agents
    if sc.n_agents == 2 and play.opponent:
        controllers[1] = make_controller(play.opponent, sc, play.seed + 1)
    log = RerunLogger(output_dir / "play.rrd", recording_id=f"play-{scene.name}") if play.record else None
    frames: list[np.ndarray] = []
    video_every = max(1, round(1.0 / (solver.dt * play.video_fps)))
    t_start = time.perf_counter()

    def on_step(s, res):
        i = int(s.step_index[0])
        if play.realtime:
            wait = t_start + s.sim.step_count * solver.dt - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
        if log is not None and i % play.record_every == 0 and not ended0[0]:
            log.set_step(i, i * solver.dt)
            log_scene_frame(log, s, res, 0)
        if play.video and i % video_every == 0 and not ended0[0]:
            from fluidrl.scenes.render import frame

            frames.append(frame(s, 0))
        if res.terminated[0] or res.truncated[0]:
            ended0[0] = True

    ended0 = [False]
    finished: dict[int, dict] = {}
    try:
        result = evaluate(sc, controllers, seed=play.seed, on_step=on_step,
                          on_episode=finished.__setitem__)
    except BaseException as exc:
        kept = _keep_partial(output_dir, play, scene, log, finished, int(sc.step_index.max()), exc)
        if isinstance(exc, KeyboardInterrupt):
            raise Interrupted(kept) from None
        raise
    if log is not None:
        log.close()
    table = Table(title=f"{scene.name}: {play.controller} controller, {play.episodes} episodes from seed {play.seed}")
    keys = list(result.summary)
    table.add_column("episode")
    for k in keys:
        table.add_column(k, justify="right")
    for n, ep in enumerate(result.episodes):
        table.add_row(str(play.seed + n), *(f"{ep.get(k, float('nan')):.3g}" for k in keys))
    table.add_row("mean [95 %]", *(f"{m:.3g} [{lo:.3g}, {hi:.3g}]" for m, lo, hi in result.summary.values()))
    console.print(table)
    console.print(f"{result.env_steps_per_s:.0f} env-steps/s ({play.episodes} simulations in one batch, "
                  f"{result.env_steps_per_s / play.episodes:.1f} frames/s each; real time is {1 / solver.dt:.0f})")
    out = {"scene": scene.name, "controller": play.controller, "episodes": result.episodes,
           "summary": {k: list(v) for k, v in result.summary.items()}, "env_steps_per_s": result.env_steps_per_s,
           "play": asdict(play)}
    if play.video and frames:
        out["video"] = str(write_mp4(output_dir / "play.mp4", frames, play.video_fps))
        console.print(f"video: {out['video']} ({len(frames)} frames)")
    write_json_atomic(output_dir / "play.json", out)
    if log is not None:
        console.print(f"recording: {output_dir / 'play.rrd'}  (rerun {output_dir / 'play.rrd'})")
    return out


def _keep_partial(output_dir: Path, play: PlayConfig, scene, log, finished: dict, step: int, exc: BaseException) -> str:
    """Keep what a stopped run has, under names that say partial; returns one line saying what."""
    kept = []
    if log is not None:
        kept.append(str(log.close(partial=True)))
    episodes = [{"seed": play.seed + k, **m} for k, m in sorted(finished.items())]
    path = write_json_atomic(output_dir / "play.partial.json", {
        "scene": scene.name, "controller": play.controller, "interrupted": True, "stopped_by": type(exc).__name__,
        "step": step, "episodes_finished": len(episodes), "episodes": episodes, "play": asdict(play)})
    kept.append(str(path))
    return f"play stopped at step {step} with {len(episodes)} of {play.episodes} episodes ended; kept {', '.join(kept)}"


def write_mp4(path: Path, frames: list[np.ndarray], fps: int) -> Path:
    """H.264 MP4 through imageio's ffmpeg plugin, written atomically (:mod:`fluidrl.atomic`)."""
    import imageio.v2 as imageio

    with atomic_path(path, keep_suffix=True) as tmp, imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7,
                                                                         macro_block_size=8) as writer:
        for f in frames:
            writer.append_data(f)
    return path

