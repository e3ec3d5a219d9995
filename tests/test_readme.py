"""README.md holds exactly the two fresh-machine commands and the marked test command CI runs."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
MARKER = "<!-- test-command -->"

MAIN_JOB = "python3 -m venv .venv && . .venv/bin/activate && pip install torch==2.13.0 && pip install . && fluidrl bench bench.mode=quick"
TESTS = 'python3 -m venv .venv && . .venv/bin/activate && pip install torch==2.13.0 && pip install ".[test]" && pytest -q -m "not slow"'
TEST_COMMAND = 'pytest -q -m "not slow"'


def _section(title: str) -> str:
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", README, re.DOTALL | re.MULTILINE)
    assert match, f"README.md has no '## {title}' section"
    return match.group(1)


def _blocks(text: str) -> list[tuple[str, str]]:
    """(the line before the fence, the block's content) for each fenced block."""
    return [(m.group(1), m.group(2).strip()) for m in re.finditer(r"([^\n]*)\n```[a-z]*\n(.*?)```", text, re.DOTALL)]


def test_fresh_machine_has_exactly_the_two_commands() -> None:
    blocks = _blocks(_section("Fresh machine"))
    commands = [content for before, content in blocks if before != MARKER]
    assert commands == [MAIN_JOB, TESTS]


def test_marked_test_command_is_the_tests_command_and_what_ci_runs() -> None:
    assert README.count(MARKER) == 1
    marked = [content for before, content in _blocks(README) if before == MARKER]
    assert marked == [TEST_COMMAND]
    assert TESTS.endswith(f"&& {TEST_COMMAND}")
    ci = subprocess.run(
        ["bash", str(ROOT / ".ci" / "run"), "--print-test-command"], check=False, capture_output=True, text=True, timeout=30
    )
    assert ci.returncode == 0, ci.stderr
    assert ci.stdout.strip() == TEST_COMMAND
