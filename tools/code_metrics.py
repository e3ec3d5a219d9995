"""Size figures of the source, read with ``ast`` (nothing is imported or run).

``python tools/code_metrics.py [--top N] [--skip PREFIX ...] [--rooms]`` prints the longest
functions (lines from ``def`` to the last line of the body), the longest argument lists (every
parameter but ``self`` and ``cls``) of the files not under a skipped prefix and, with ``--rooms``,
which fluidrl modules each module or package imports. ``docs/architecture.md`` quotes its output.
"""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
"""The checkout measured (``--root`` measures another, e.g. an older worktree)."""
SOURCES = ("fluidrl", "cli")
INSTALLED_AS = {"fluidrl": "fluidrl", "cli": "fluidrl.cli"}


def source_files() -> list[Path]:
    return sorted(p for top in SOURCES for p in (ROOT / top).rglob("*.py"))


def functions(path: Path) -> list[tuple[str, int, int]]:
    """(qualified name, lines, parameters) of every function and method in a file."""
    out = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                a = child.args
                params = [*a.posonlyargs, *a.args, *a.kwonlyargs, *([a.vararg] if a.vararg else []),
                          *([a.kwarg] if a.kwarg else [])]
                n = sum(1 for p in params if p.arg not in ("self", "cls"))
                out.append((f"{prefix}{child.name}", child.end_lineno - child.lineno + 1, n))
                visit(child, f"{prefix}{child.name}.")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")

    visit(ast.parse(path.read_text(), filename=str(path)), "")
    return out


def room(path: Path) -> str:
    """The room a file belongs to: ``fluidrl/app/train.py`` -> ``fluidrl.app``, a top module alone."""
    rel = path.relative_to(ROOT)
    if rel.parts[0] == "cli":
        return "cli"
    return "fluidrl." + (rel.parts[1] if len(rel.parts) > 2 else rel.stem)


def rooms() -> dict[str, set[str]]:
    """room -> the other rooms it imports."""
    names = {INSTALLED_AS[p.relative_to(ROOT).parts[0]] + "." + ".".join(p.relative_to(ROOT).with_suffix("").parts[1:]):
             room(p) for p in source_files()}
    out: dict[str, set[str]] = {}
    for path in source_files():
        me = room(path)
        for node in ast.walk(ast.parse(path.read_text())):
            mods = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                    [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level else [])
            for mod in mods:
                parts = mod.split(".")
                target = next((names[".".join(parts[:k])] for k in range(len(parts), 1, -1)
                               if ".".join(parts[:k]) in names), None)
                if mod.startswith("fluidrl.cli"):
                    target = "cli"
                if target and target != me:
                    out.setdefault(me, set()).add(target)
        out.setdefault(me, set())
    return out


def main() -> None:
    global ROOT
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=5)
    ap.add_argument("--skip", action="append", default=[], help="leave out files under this path (repeatable)")
    ap.add_argument("--rooms", action="store_true")
    ap.add_argument("--root", type=Path, default=ROOT, help="the checkout to measure")
    args = ap.parse_args()
    ROOT = args.root.resolve()
    rows = [(rel, *f) for p in source_files() for rel in [str(p.relative_to(ROOT))]
            if not any(rel.startswith(prefix) for prefix in args.skip) for f in functions(p)]
    print("longest functions (lines):")
    for path, name, lines, _ in sorted(rows, key=lambda r: -r[2])[: args.top]:
        print(f"  {lines:4d}  {path}:{name}")
    print("longest argument lists (parameters):")
    for path, name, _, n in sorted(rows, key=lambda r: -r[3])[: args.top]:
        print(f"  {n:4d}  {path}:{name}")
    if args.rooms:
        print("rooms and the rooms they import:")
        for name, targets in sorted(rooms().items()):
            print(f"  {name}: {', '.join(sorted(targets)) or '-'}")


if __name__ == "__main__":
    main()
