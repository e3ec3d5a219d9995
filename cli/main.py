"""The ``fluidrl`` command: ``fluidrl <command> [overrides...]``.

Each command is a Hydra job with its own primary config in ``conf/`` (``fluidrl bench`` composes
``conf/bench.yaml``). A run goes in two steps:

1. **Check.** The config is composed with Hydra's compose API and the user's overrides (every
   combination of a ``--multirun`` sweep), then converted to typed objects through
   ``fluidrl.app``. Any problem (bad override syntax, unknown key, wrong type, value out of range)
   prints one line, ``fluidrl: <what to change>``, on stderr and exits with status 2 before Hydra
   creates a run directory. So does a run directory that cannot be one (a file, not writable), is
   in use by a running job, or holds any command's results (unless ``overwrite=true``).
2. **Run.** The same overrides go to a ``@hydra.main`` task function, so Hydra makes the run
   directory (``outputs/<date>/<time>-<command>``, the time to the microsecond; sweeps under
   ``outputs/multirun/``), sets up logging and launches the jobs; the task hands the composed
   config and that directory to ``fluidrl.app``. Ctrl-C stops a run with one line saying what it
   kept and exit status 130; a run that fails (a blow-up, a diverged training, a dead worker) ends
   with one line saying what happened, what it kept and how to go on, its traceback in
   ``<run dir>/error.txt``, and exit status 1.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

EXIT_USAGE = 2
"""Exit status for a bad command line or config (the same as argparse's)."""
EXIT_FAILED = 1
"""Exit status of a run that failed after it started (Hydra's own for a failed job)."""
EXIT_INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT, as a shell reports it)."""


@dataclass(frozen=True)
class Command:
    """One subcommand: its one-line summary, its primary config, and the app functions it calls.

    The functions are named rather than imported so that ``fluidrl --help`` imports nothing of the
    library (whose solver package loads numba).
    """

    summary: str
    config_name: str
    """Primary config in conf/, without .yaml."""
    check: str
    """Function of fluidrl.app that checks one job: ``check(cfg, run_dir, key)``, the composed config
    and the directory Hydra will make (set by ``key``); the run calls it again."""
    run: str
    """Function of fluidrl.app that runs the job: ``run(cfg, output_dir)``."""
    examples: tuple[str, ...] = ()


COMMANDS = {
    "bench": Command(
        summary="benchmark the solver: run time against error, table + JSON + PNG",
        config_name="bench",
        check="check_bench",
        run="run_bench",
        examples=("fluidrl bench", "fluidrl bench solver.nx=320 bench.mode=full", "fluidrl bench --cfg job"),
    ),
    "play": Command(
        summary="run a scene under a controller: task metrics, frames/s, Rerun recording (+ MP4)",
        config_name="play",
        check="check_play",
        run="run_play",
        examples=("fluidrl play scene=balance_smoke_ball controller=scripted",
                  "fluidrl play scene=music controller=random episodes=20",
                  "fluidrl play scene=balance_liquid_ball video=true",
                  "fluidrl play controller=outputs/<date>/<time>-train solver.nx=80 solver.ny=48"),
    ),
    "train": Command(
        summary="train a controller by TRPO and the autoencoder (Algorithm 1): checkpoints, curves, Rerun",
        config_name="train",
        check="check_train",
        run="run_train",
        examples=("fluidrl train", "fluidrl train scene=balance_smoke_cross policy=mlp seed=1",
                  "fluidrl train policy=paper algo=paper solver.nx=160 solver.ny=96",
                  "fluidrl train resume=outputs/<date>/<time>-train"),
    ),
    "sweep": Command(
        summary="train on a grid of reward weights (Hydra multirun), rank on the common reward, mark the best",
        config_name="train",
        check="check_sweep",
        run="run_sweep_job",
        examples=("fluidrl sweep", "fluidrl sweep hydra/launcher=joblib",
                  "fluidrl sweep reward.w_v=0,1,2,3 reward.w_e=0,0.01,0.02 seed=0,1,2 sweep.name=wide",
                  "fluidrl sweep sweep=balance_smoke_ball_optuna",
                  "fluidrl sweep sweep=base scene=balance_smoke_cross reward.w_theta_dot=0,1 seed=0,1"),
    ),
}


def _app_function(name: str) -> Callable[..., Any]:
    from fluidrl import app

    return getattr(app, name)


# Hydra options passed through to @hydra.main, with whether each takes a value: a subset of Hydra's
# own on purpose, since the others (--config-path, --config-dir, --info, ...) would run another
# config than the installed one, or skip the checks.
_HYDRA_FLAGS = {
    "-m": False,
    "--multirun": False,
    "--cfg": True,
    "-c": True,
    "--resolve": False,
    "--package": True,
    "-p": True,
}


def _fail(message: str) -> NoReturn:
    """Print one line on stderr and exit with the usage status."""
    print(f"fluidrl: {' '.join(message.split())}", file=sys.stderr)
    raise SystemExit(EXIT_USAGE)


def _top_help() -> str:
    width = max(map(len, COMMANDS))
    lines = [
        "usage: fluidrl <command> [overrides...] [options]",
        "",
        "Fluid directed rigid body control with deep reinforcement learning (SIGGRAPH 2018).",
        "",
        "commands:",
        *(f"  {name:<{width}}  {command.summary}" for name, command in COMMANDS.items()),
        "",
        "Run 'fluidrl <command> --help' for its overrides and config groups.",
    ]
    return "\n".join(lines)


def _split_args(name: str, args: Sequence[str]) -> tuple[list[str], list[str], bool]:
    """Separate Hydra options from overrides.

    Returns:
        (overrides, hydra_flags, multirun): the overrides in order, the Hydra options (with their
        values) to pass through, and whether a sweep was asked for.
    """
    overrides: list[str] = []
    flags: list[str] = []
    it = iter(args)
    for arg in it:
        if not arg.startswith("-"):  # Hydra's overrides start with a key, '+' or '~'
            overrides.append(arg)
            continue
        opt, eq, value = arg.partition("=")
        if opt not in _HYDRA_FLAGS:
            _fail(f"unknown option {arg} for 'fluidrl {name}' (see 'fluidrl {name} --help')")
        flags.append(opt)
        if _HYDRA_FLAGS[opt]:
            if not eq:
                value = next(it, None)
                if value is None:
                    _fail(f"option {opt} needs a value (see 'fluidrl {name} --help')")
            if opt in ("--cfg", "-c") and value not in _CFG_PARTS:
                _fail(f"option {opt} must be one of {', '.join(_CFG_PARTS)}, got {value!r}")
            flags.append(value)
        elif eq:
            _fail(f"option {opt} takes no value, got {arg}")
    multirun = "-m" in flags or "--multirun" in flags
    return overrides, flags, multirun


_CFG_PARTS = ("job", "hydra", "all")
"""What ``--cfg`` prints (Hydra's choices)."""


def _describe(exc: BaseException) -> str:
    """One line saying what is wrong with a config, from Hydra's or OmegaConf's exception."""
    from hydra.errors import MissingConfigException
    from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException

    from fluidrl.app.configs import PLUGIN_EXTRAS

    missing = [(name, extra) for name, extra in PLUGIN_EXTRAS.items() if f"'{name}'" in str(exc)]
    if isinstance(exc, MissingConfigException) and missing:
        first = str(exc).strip().splitlines()[0].rstrip(".")
        return f"{first}: the config of a Hydra plugin that is not installed (pip install 'fluidrl[{missing[0][1]}]')"

    # Hydra wraps OmegaConf's error (which knows the full key) in a composition error.
    cause = exc.__cause__
    if isinstance(cause, OmegaConfBaseException) and getattr(cause, "full_key", None):
        if isinstance(cause, (ConfigKeyError, ConfigAttributeError)):
            return f"unknown key {cause.full_key}"
        return f"{cause.full_key}: {str(cause).strip().splitlines()[0]}"
    if isinstance(exc, MissingConfigException) and exc.options is not None:
        first = str(exc).strip().splitlines()[0]
        options = ", ".join(exc.options)
        return f"{first}; options: {options}"
    # Otherwise the first paragraph of the message, whose lines are the hints Hydra gives.
    paragraph = str(exc).strip().split("\n\n")[0]
    return "; ".join(line.strip() for line in paragraph.splitlines() if line.strip())


def _parse(overrides: list[str], parser: Any, multirun: bool) -> list[str]:
    """Parse the overrides one at a time, so that a syntax error names the override it is in;
    returns those that are not sweeps (the config every job shares, less the swept keys)."""
    from hydra.errors import HydraException

    fixed = []
    for ov in overrides:
        try:
            parsed = parser.parse_override(ov)
        except HydraException as exc:
            _fail(f"cannot parse override {ov!r}: {str(exc).strip() or 'syntax error'}")
        if not parsed.key_or_group:
            _fail(f"cannot parse override {ov!r}: no key before '=' (write key=value)")
        if parsed.is_sweep_override() and not multirun:
            _fail(f"{ov} is a sweep: add -m (--multirun) for one job per value, or write key=[a,b] for a list")
        if not parsed.is_sweep_override():
            fixed.append(ov)
    return fixed


def _compose(config_name: str, overrides: list[str]) -> Any:
    """The composed config with Hydra's own node; a composition error exits in one line."""
    from hydra import compose
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    try:
        return compose(config_name, overrides=overrides, return_hydra_config=True)
    except (HydraException, OmegaConfBaseException) as exc:
        _fail(_describe(exc))


def _grid(sweeper: Any, overrides: list[str], parser: Any) -> list[list[str]]:
    """The jobs of a grid, each as its overrides, from Hydra's basic sweeper itself (its params
    first, then the command line's), so that job k here is job k there."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    params = [f"{k}={v}" for k, v in (sweeper.get("params", None) or {}).items()]
    parsed = parser.parse_overrides([*params, *overrides])
    for ov in parsed:
        if ov.is_sweep_override() and not ov.is_discrete_sweep():
            _fail(f"override {ov.input_line}: the basic sweeper takes choice, range and glob sweeps; an interval "
                  "needs an adaptive sweeper (hydra/sweeper=optuna)")
    jobs = BasicSweeper.split_arguments(parsed, None)[0]
    if not jobs:   # Hydra would launch nothing, and leave no sweep directory to summarise
        empty = [ov.input_line for ov in parsed if ov.is_sweep_override() and not list(ov.sweep_string_iterator())]
        _fail(f"the sweep has no jobs: {', '.join(empty) or 'its grid'} gives no values")
    return jobs


def _check(command: Command, overrides: list[str], multirun: bool,
           done: Callable[[int, list[str]], bool] | None = None) -> tuple[list[list[str]], bool]:
    """Compose and check the config of every job the overrides describe; one-line exit on error.

    A grid (the basic sweeper: the command line's sweeps and the grid file's
    ``hydra.sweeper.params``) is checked job by job before the first starts; an adaptive sweeper's
    jobs are not known in advance, so the config without the swept keys is checked here and each
    job checks its own config when it starts. ``done(k, job)`` says whether job k finished before
    (it is not checked again). Returns the jobs (their overrides) and whether they are a grid.
    """
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from fluidrl.app.configs import CONFIG_MODULE
    from fluidrl.app.runs import planned_run_dir
    from fluidrl.solver.config import ConfigError

    check = _app_function(command.check)
    with initialize_config_module(CONFIG_MODULE, version_base="1.3"):
        parser = OverridesParser.create(config_loader=GlobalHydra.instance().config_loader())
        fixed = _parse(overrides, parser, multirun)
        jobs, grid = [overrides], True
        if multirun:
            sweeper = _compose(command.config_name, fixed).hydra.sweeper
            grid = str(sweeper.get("_target_", "")).endswith("BasicSweeper")
            jobs = _grid(sweeper, overrides, parser) if grid else [fixed]
        for num, job in enumerate(jobs):
            if grid and done is not None and done(num, job):
                continue
            try:
                cfg = _compose(command.config_name, [*job, f"hydra.job.num={num}"])
                key, directory = planned_run_dir(cfg, multirun)
                check(cfg, directory, key)
            except ConfigError as exc:
                _fail(str(exc) if len(jobs) == 1 else f"{exc} (job {num} of {len(jobs)}: {' '.join(job)})")
            except (HydraException, OmegaConfBaseException) as exc:
                _fail(_describe(exc))
    return jobs, grid


def _group_help(command: Command) -> list[str]:
    """The config groups a command composes, each with its choice and the options on offer."""
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from fluidrl.app import CONFIG_MODULE

    with initialize_config_module(CONFIG_MODULE, version_base="1.3"):
        cfg = compose(command.config_name, return_hydra_config=True)
        loader = GlobalHydra.instance().config_loader()
        lines = []
        for group, choice in cfg.hydra.runtime.choices.items():
            if group.startswith("hydra/"):
                continue
            options = ", ".join(loader.get_group_options(group))
            lines.append(f"  {group}={choice}  (options: {options})")
        keys = [key for key in cfg if key != "hydra"]
        sections = [f"  {key}: {', '.join(map(str, cfg[key]))}" for key in keys if OmegaConf.is_dict(cfg[key])]
        top = [key for key in keys if not OmegaConf.is_dict(cfg[key])]
    return ["config groups (conf/<group>/<option>.yaml):", *lines, "", "sections and their keys:", *sections,
            *([f"  top-level keys: {', '.join(top)}"] if top else [])]


def _command_help(name: str, command: Command) -> str:
    lines = [
        f"usage: fluidrl {name} [key=value ...] [group=option ...] [-m] [--cfg job|hydra|all] [--resolve]",
        "",
        command.summary,
        "",
        "overrides (Hydra's override grammar):",
        "  key=value          set a value, e.g. solver.nx=320 (nested keys with dots)",
        "  group=option       pick a config group option, e.g. solver=default",
        "  key=a,b  with -m   sweep: one job per value, run directories under outputs/multirun/",
        "",
        "options:",
        "  -m, --multirun     run every combination of the swept values",
        "  --cfg job          print the composed config and exit (hydra, all: with Hydra's own)",
        "  --resolve          with --cfg, resolve interpolations",
        "  -p, --package PKG  with --cfg, print only that part of the config",
        "  -h, --help         show this help",
        "",
        *_group_help(command),
        "",
        "examples:",
        *(f"  {example}" for example in command.examples),
    ]
    return "\n".join(lines)


def _run(command: Command, overrides: list[str], flags: list[str]) -> None:
    """Hand the checked overrides to a Hydra task function, which creates the run directory."""
    import hydra
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from fluidrl.app import CONFIG_MODULE
    from fluidrl.app.runs import RunFailed

    run = _app_function(command.run)

    def task(cfg: Any) -> Any:
        try:
            # the value is an adaptive sweeper's objective (fluidrl sweep)
            return run(cfg, Path(HydraConfig.get().runtime.output_dir))
        except RunFailed as exc:
            if HydraConfig.get().mode == RunMode.MULTIRUN:
                raise   # Hydra reports a failed job once the other jobs of its batch have run
            # the run's own line instead of Hydra's traceback (that is in the run's error.txt)
            print(f"fluidrl: {' '.join(str(exc).split())}", file=sys.stderr)
            raise SystemExit(EXIT_FAILED) from None

    main = hydra.main(version_base="1.3", config_path=f"pkg://{CONFIG_MODULE}", config_name=command.config_name)(task)
    # @hydra.main parses sys.argv itself.
    sys.argv = [sys.argv[0], *flags, *overrides]
    main()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fluidrl`` console script.

    Args:
        argv: The arguments after the program name (default: ``sys.argv[1:]``).

    Returns:
        The exit status: 0, 2 when no command is given, 130 after Ctrl-C. Bad commands and configs
        exit through SystemExit with status 2; a run that fails after it started exits through
        SystemExit with status 1 (one line on stderr), as does a failed job of a multirun (Hydra's
        report).
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        print(_top_help(), file=sys.stderr)
        return EXIT_USAGE
    name, rest = args[0], args[1:]
    if name in ("-h", "--help"):
        print(_top_help())
        return 0
    if name == "--version":
        from fluidrl import __version__

        print(f"fluidrl {__version__}")
        return 0
    if name not in COMMANDS:
        _fail(f"unknown command {name!r} (commands: {', '.join(COMMANDS)}; see 'fluidrl --help')")
    command = COMMANDS[name]
    if "-h" in rest or "--help" in rest:
        print(_command_help(name, command))
        return 0
    overrides, flags, multirun = _split_args(name, rest)
    if name == "play":
        from fluidrl.app import play_overrides
        from fluidrl.solver.config import ConfigError

        try:
            overrides = play_overrides(overrides)
        except ConfigError as exc:
            _fail(str(exc))
    if name == "sweep":
        return _sweep(command, overrides, flags)
    _check(command, overrides, multirun)
    try:
        _run(command, overrides, flags)
    except KeyboardInterrupt as exc:
        # fluidrl.log.files.Interrupted says what the run kept; a bare Ctrl-C (before the run
        # started writing) has nothing to say
        kept = str(exc).strip()
        print(f"fluidrl: interrupted{'; ' + kept if kept else ''}", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


def _sweep(command: Command, overrides: list[str], flags: list[str]) -> int:
    """``fluidrl sweep``: check every job, launch those without a finished result, summarise."""
    from hydra import initialize_config_module
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from fluidrl.app import sweep
    from fluidrl.app.configs import CONFIG_MODULE
    from fluidrl.solver.config import ConfigError

    try:
        overrides, grid_name = sweep.grid_overrides(overrides)
        with initialize_config_module(CONFIG_MODULE, version_base="1.3"):
            base = _compose(command.config_name, _parse(overrides, OverridesParser.create(), multirun=True))
        overrides, sweep_dir, parallel = sweep.plan(base, grid_name, overrides)
    except ConfigError as exc:
        _fail(str(exc))
    if {"--cfg", "-c"} & set(flags):
        _run(command, overrides, flags)
        return 0
    finished: set[int] = set()

    def done(num: int, job: list[str]) -> bool:
        try:
            if sweep.finished_job(sweep_dir / str(num), job) is None:
                return False
        except ConfigError as exc:
            _fail(str(exc))
        finished.add(num)
        return True

    jobs, grid = _check(command, overrides, multirun=True, done=done)
    todo = len(jobs) - len(finished)
    if grid:
        print(f"fluidrl sweep: {sweep_dir}: {len(jobs)} jobs, {len(finished)} finished before, {todo} to run"
              + (f", {parallel} at a time" if parallel > 1 else ""))
    else:
        todo = 1
        print(f"fluidrl sweep: {sweep_dir}: an adaptive sweeper; each trial's config is checked when it starts")
    status = 0
    try:
        if todo:
            try:
                _run(command, overrides, [*flags, *([] if {"-m", "--multirun"} & set(flags) else ["-m"])])
            except SystemExit as exc:   # Hydra reported an error of the sweeper or launcher; summarise what ran
                status = exc.code if isinstance(exc.code, int) else 1
                print(f"fluidrl: the sweep stopped (status {status}); the finished jobs are summarised", file=sys.stderr)
        sweep.run_sweep_summary(sweep_dir, base.sweep)
    except KeyboardInterrupt:
        print(f"fluidrl: interrupted; the finished jobs' results stay in {sweep_dir}; the same command resumes the "
              "sweep", file=sys.stderr)
        return EXIT_INTERRUPTED
    return status


if __name__ == "__main__":
    sys.exit(main())
