"""The layers import downwards only, as the README's layer table says.

Every ``import`` and ``from ... import`` statement of the source (at any depth, so a deferred
import inside a function counts too) is read with ``ast``; nothing is imported or run.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()

# Source directories and the package each installs as (setup.py maps cli/ and conf/ into fluidrl).
SOURCES = {"fluidrl": "fluidrl", "cli": "fluidrl.cli", "conf": "fluidrl.conf"}

# The rules, each a layer and the fluidrl packages it must never import.
FORBIDDEN = {
    "atomic": None,                                # None: no fluidrl module at all
    "runtime": None,
    "log": {"runtime", "solver", "scenes", "rl", "bench", "app", "sweep", "cli", "controllers"},   # atomic alone
    "solver": {"scenes", "rl", "bench", "log", "app", "sweep", "cli"},
    "scenes": {"rl", "bench", "app", "sweep", "cli"},
    "rl": {"bench", "app", "sweep", "cli"},
}


def _module_name(path: Path) -> str:
    top = path.relative_to(ROOT).parts[0]
    rel = path.relative_to(ROOT / top).with_suffix("")
    parts = [SOURCES[top], *rel.parts]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Absolute names of the modules one file imports (relative imports resolved)."""
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                out.add(".".join([*base, node.module] if node.module else base))
            else:
                out.add(node.module)
    return out


def _layer(module: str) -> str | None:
    """``fluidrl.solver.kernels.step`` -> ``solver``; ``fluidrl.app`` -> ``app``; ``fluidrl`` -> None."""
    parts = module.split(".")
    return parts[1] if parts[0] == "fluidrl" and len(parts) > 1 else None


def _layer_imports() -> dict[str, dict[str, set[str]]]:
    """layer -> {fluidrl layer it imports -> the files that do}; imports within a layer left out."""
    out: dict[str, dict[str, set[str]]] = {}
    for top in SOURCES:
        for path in sorted((ROOT / top).rglob("*.py")):
            layer = _layer(_module_name(path))
            for name in _imports(path):
                if name.split(".")[0] != "fluidrl":
                    continue
                target = _layer(name) or "fluidrl"
                if target != layer:
                    out.setdefault(layer, {}).setdefault(target, set()).add(str(path.relative_to(ROOT)))
    return out


IMPORTS = _layer_imports()


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_layer_rules(layer: str) -> None:
    got = IMPORTS.get(layer, {})
    forbidden = FORBIDDEN[layer]
    bad = {t: sorted(files) for t, files in got.items() if forbidden is None or t in forbidden}
    assert not bad, f"fluidrl.{layer} imports what it must not: {bad}"


def _readme_table() -> dict[str, set[str] | None]:
    """The README's layer table: path cell -> the fluidrl layers it may import (None: any)."""
    section = re.search(r"^## Layout and layers\n(.*?)(?=^## |\Z)", README, re.DOTALL | re.MULTILINE)
    assert section, "README.md has no '## Layout and layers' section"
    rows = [line for line in section.group(1).splitlines() if line.startswith("| `")]
    assert rows, "the layout section has no table"
    table = {}
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        allowed = cells[-1]
        for path in re.findall(r"`([^`]+)`", cells[0]):
            table[path.rstrip("/")] = (None if allowed == "any" else
                                       set() if allowed == "none" else {a.strip() for a in allowed.split(",")})
    return table


def test_readme_layer_table_matches_the_imports() -> None:
    """Each row's last column lists every fluidrl package that the row's code imports (a superset
    is allowed only for packages still to come), and every path the table names exists or is
    a layer that the rules above already cover."""
    table = _readme_table()
    for path, allowed in table.items():
        layer = Path(path).stem                     # fluidrl/log -> log, fluidrl/runtime.py -> runtime, cli -> cli
        if not (ROOT / path).exists():
            assert layer in FORBIDDEN, f"README's layer table names {path}, which does not exist"
            continue
        if allowed is None:
            continue
        got = set(IMPORTS.get(layer, {}))
        assert got <= allowed, (f"README says {path} imports {sorted(allowed) or 'nothing'} of fluidrl, but it "
                                f"imports {sorted(got)}: {IMPORTS.get(layer)}")
    for layer in ("atomic.py", "runtime.py", "log", "solver", "scenes", "bench"):
        assert f"fluidrl/{layer}" in table, f"README's layer table has no row for fluidrl/{layer}"


def test_the_layer_reader_sees_deferred_imports() -> None:
    """The checks above are only as good as the reader: a sanity check on a known file."""
    found = _imports(ROOT / "fluidrl" / "bench" / "solver_bench.py")
    assert "fluidrl.log.rerun_log" in found                  # a deferred import inside a function
    assert "fluidrl.solver.record" in found
