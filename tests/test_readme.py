"""README.md: the two fresh-machine commands on its first screen, the marked test command that CI
runs, and figures and links that exist.

The commands are read from the README, not copied here: the test checks their shape (a fresh
venv, torch pinned first, the package, then the job), that the main job's fluidrl command
composes, and that the test command is the one CI runs.
"""

from __future__ import annotations

import re
import shlex
import subprocess
from pathlib import Path

from conftest import installed_executable

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
LINES = README.splitlines()
MARKER = "<!-- test-command -->"
FIRST_SCREEN = 60
VENV = "python3 -m venv .venv && . .venv/bin/activate && pip install torch==2.13.0 && "


def _section(title: str) -> str:
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", README, re.DOTALL | re.MULTILINE)
    assert match, f"README.md has no '## {title}' section"
    return match.group(1)


def _blocks(text: str) -> list[tuple[str, str]]:
    """(the line before the fence, the block's content) for each fenced block."""
    return [(m.group(1), m.group(2).strip()) for m in re.finditer(r"([^\n]*)\n```[a-z]*\n(.*?)```", text, re.DOTALL)]


def _setup_commands() -> tuple[str, str]:
    """The main job and the tests command: the two unmarked blocks of 'Fresh machine', in order."""
    commands = [content for before, content in _blocks(_section("Fresh machine")) if before != MARKER]
    assert len(commands) == 2, f"'Fresh machine' must hold exactly two commands (main job, tests), found {commands}"
    assert all("\n" not in c for c in commands), "each set-up command is one line"
    return commands[0], commands[1]


def _marked_command() -> str:
    marked = [content for before, content in _blocks(README) if before == MARKER]
    assert README.count(MARKER) == 1 and len(marked) == 1
    return marked[0]


def test_both_setup_commands_are_on_the_first_screen() -> None:
    for command in _setup_commands():
        line = next((k + 1 for k, text in enumerate(LINES) if text == command), None)
        assert line is not None and line <= FIRST_SCREEN, f"{command!r} is on line {line}, not within the first {FIRST_SCREEN}"


def test_setup_commands_install_into_a_fresh_venv_then_run_the_job() -> None:
    main_job, tests = _setup_commands()
    assert main_job.startswith(VENV + "pip install . && fluidrl "), main_job
    assert tests.startswith(VENV + 'pip install ".[test]" && '), tests
    assert tests.endswith(f"&& {_marked_command()}"), "the tests command must end in the marked test command"


def test_the_main_jobs_fluidrl_command_composes() -> None:
    """The main job's last step, a fluidrl command, with ``--cfg job``: composed and checked, not run."""
    main_job, _ = _setup_commands()
    argv = shlex.split(main_job.rsplit("&&", 1)[1])
    assert argv[0] == "fluidrl"
    proc = subprocess.run([installed_executable("fluidrl"), *argv[1:], "--cfg", "job"], check=False, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


def test_marked_test_command_is_what_ci_runs() -> None:
    ci = subprocess.run(
        ["bash", str(ROOT / ".ci" / "run"), "--print-test-command"], check=False, capture_output=True, text=True, timeout=30
    )
    assert ci.returncode == 0, ci.stderr
    assert ci.stdout.strip() == _marked_command()


def test_figures_and_linked_files_exist_and_the_figures_command_is_named() -> None:
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", README)
    assert images, "the README shows no figure"
    for image in images:
        path = ROOT / image
        assert path.is_file(), image
        assert path.stat().st_size < 1_500_000, f"{image} is {path.stat().st_size} bytes; keep the README's figures small"
    named = set(re.findall(r"`((?:docs|fluidrl|tests|conf)/[^`\s]+|CITATION\.cff)`", README))
    missing = sorted(p for p in named if "<" not in p and not (ROOT / p).exists())     # <scene>: a placeholder
    assert not missing, f"README names files that do not exist: {missing}"
    # the command that regenerates the figures, named next to them
    command = re.search(r"`python (docs/media/[\w./]+\.py)`", README)
    assert command and (ROOT / command.group(1)).is_file()
    for doc in ("docs/api.md", "docs/solver.md", "docs/validation.md", "docs/results.md"):
        assert f"`{doc}`" in README, f"README does not link {doc}"


def test_citation_is_the_same_everywhere() -> None:
    import tomllib

    import fluidrl

    authors = "Pingchuan Ma, Yunsheng Tian, Zherong Pan, Bo Ren"
    title = "Fluid Directed Rigid Body Control using Deep Reinforcement Learning"
    venue = "ACM Transactions on Graphics 37(4)"
    description = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["description"]
    readme_head = " ".join(LINES[:10])
    for where, text in {"fluidrl.__citation__": fluidrl.__citation__, "pyproject description": description,
                        "README's first paragraph": readme_head}.items():
        for part in (title, venue, "SIGGRAPH 2018"):
            assert part in text, f"{where} lacks {part!r}"
        assert "Manocha" in text and ("Pingchuan Ma" in text), f"{where} lacks the authors"
    assert authors in fluidrl.__citation__ and authors in description
    cff = (ROOT / "CITATION.cff").read_text()
    assert "cff-version: 1.2.0" in cff and "type: article" in cff and title in cff
    for family in ("Ma", "Tian", "Pan", "Ren", "Manocha"):
        assert f"family-names: {family}" in cff
