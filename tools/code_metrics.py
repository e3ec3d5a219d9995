"""Size figures of the source, read with ``ast`` (nothing is imported or run).

``python tools/code_metrics.py [--top N] [--skip PREFIX ...] [--rooms]`` prints the longest
functions (lines from ``def`` to the last line of the body), the longest argument lists (every
parameter but ``self`` and ``cls``) of the files not under a skipped prefix and, with ``--rooms``,
which fluidrl modules each module or package imports.

``docs/architecture.md``'s figures are this tool's tables (:data:`TABLES`), between the markers
of ``tools/results_tables.py`` (``<!-- table:<name> -->`` ... ``<!-- /table:<name> -->``):
``--write`` rewrites them, ``--check`` exits 1 naming each that differs from the source
(``tests/test_code_metrics.py`` runs it), so the doc's sizes are those of the code beside it.
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
"""The checkout measured (``--root`` measures another, e.g. an older worktree)."""
SOURCES = ("fluidrl", "cli")
INSTALLED_AS = {"fluidrl": "fluidrl", "cli": "fluidrl.cli"}


def source_files() -> list[Path]:
    return sorted(p for top in SOURCES for p in (ROOT / top).rglob("*.py"))


def functions(path: Path, kernels: bool = True) -> list[tuple[str, int, int]]:
    """(qualified name, lines, parameters) of every function and method in a file; without
    ``kernels``, less the numba kernels (functions decorated with ``njit`` or ``jit``)."""
    out = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                a = child.args
                params = [*a.posonlyargs, *a.args, *a.kwonlyargs, *([a.vararg] if a.vararg else []),
                          *([a.kwarg] if a.kwarg else [])]
                n = sum(1 for p in params if p.arg not in ("self", "cls"))
                if kernels or not is_kernel(child):
                    out.append((f"{prefix}{child.name}", child.end_lineno - child.lineno + 1, n))
                visit(child, f"{prefix}{child.name}.")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")

    visit(ast.parse(path.read_text(), filename=str(path)), "")
    return out


def is_kernel(node: ast.FunctionDef) -> bool:
    """Whether numba compiles the function: ``@njit``, ``@njit(...)``, ``@numba.njit``, ``@jit``."""
    for dec in node.decorator_list:
        target = dec.func if isinstance(dec, ast.Call) else dec
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit"):
            return True
    return False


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


# ------------------------------------------------------------------------------------------------
# the tables of docs/architecture.md
# ------------------------------------------------------------------------------------------------
def _short(room_name: str) -> str:
    return room_name.removeprefix("fluidrl.")


def rooms_table() -> str:
    """Each room and the rooms it imports."""
    rows = ["| room | imports of fluidrl |", "| --- | --- |"]
    for name, targets in sorted(rooms().items(), key=lambda kv: (kv[0] != "cli", kv[0])):
        rows.append(f"| `{name}` | {', '.join(sorted(_short(t) for t in targets)) or 'none'} |")
    return "\n".join(rows)


def app_table() -> str:
    """The modules of ``fluidrl/app/``: lines, public names, the modules of the package each imports."""
    rows = ["| module | lines | public functions and classes | imports of fluidrl.app |", "| --- | --- | --- | --- |"]
    modules = sorted((ROOT / "fluidrl" / "app").glob("*.py"), key=lambda p: (p.name == "__init__.py", p.name))
    for path in modules:
        tree = ast.parse(path.read_text())
        public = [n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef)) and not n.name.startswith("_")]
        inside = sorted({node.module.rpartition(".")[2] for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                         and node.module and node.module.startswith("fluidrl.app.")})
        names = ", ".join(f"`{n}`" for n in public) or "(re-exports)"
        rows.append(f"| `{path.name}` | {len(path.read_text().splitlines())} | {names} | {', '.join(inside) or 'none'} |")
    return "\n".join(rows)


AT_7B857AB = {
    "app": "one module: 873 lines, 44 functions",
    "cli": "599 lines, 22 functions",
    "longest function": "`fluidrl/solver/kernels/step.py:advance_member`, 244 lines",
    "longest function outside the numba kernels": "`fluidrl/train.py:run`, 180 lines",
    "longest argument list": "`fluidrl/solver/kernels/liquid.py:push_only_solve`, 36",
    "longest argument list outside the numba kernels": "`Trainer.__init__` and `trpo_step`, 13 each",
}
"""The sizes at commit 7b857ab, before the application became a package (``--root`` on a
worktree of it), which the table sets beside today's."""


def _longest(rows: list[tuple[str, str, int, int]], column: int, unit: str) -> str:
    top = max(r[column] for r in rows)
    names = [f"`{path}:{name}`" for path, name, *figures in rows if figures[column - 2] == top]
    return f"{' and '.join(names)}, {top}{unit}{' each' if len(names) > 1 else ''}"


def sizes_table() -> str:
    """The application's and the command line's size, the longest function and argument list
    (also outside the numba kernels), beside :data:`AT_7B857AB`."""
    def rows(kernels: bool) -> list[tuple[str, str, int, int]]:
        return [(str(p.relative_to(ROOT)), *f) for p in source_files() for f in functions(p, kernels)]

    app = sorted((ROOT / "fluidrl" / "app").glob("*.py"))
    lines = {p.name: len(p.read_text().splitlines()) for p in app}
    longest_app = max(((p.stem, *f) for p in app for f in functions(p)), key=lambda r: r[2])
    cli = ROOT / "cli" / "main.py"
    now = {
        "app": f"{len(app)} modules, {sum(lines.values())} lines, none over {max(lines.values())}; the longest function "
               f"`{longest_app[0]}.{longest_app[1]}`, {longest_app[2]} lines",
        "cli": f"{len(cli.read_text().splitlines())} lines, {len(functions(cli))} functions",
        "longest function": _longest(rows(True), 2, " lines"),
        "longest function outside the numba kernels": _longest(rows(False), 2, " lines"),
        "longest argument list": _longest(rows(True), 3, ""),
        "longest argument list outside the numba kernels": _longest(rows(False), 3, ""),
    }
    label = {"app": "`fluidrl/app.py` / `fluidrl/app/`", "cli": "`cli/main.py`"}
    out = ["| | at 7b857ab | now |", "| --- | --- | --- |"]
    out += [f"| {label.get(key, key)} | {AT_7B857AB[key]} | {value} |" for key, value in now.items()]
    return "\n".join(out)


TABLES = {"docs/architecture.md": {"rooms": rooms_table, "app_modules": app_table, "sizes": sizes_table}}
"""file -> table name -> its generator."""


def main() -> int:
    global ROOT
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=5)
    ap.add_argument("--skip", action="append", default=[], help="leave out files under this path (repeatable)")
    ap.add_argument("--rooms", action="store_true")
    ap.add_argument("--root", type=Path, default=ROOT, help="the checkout to measure")
    ap.add_argument("--write", action="store_true", help="rewrite the tables of TABLES in their files")
    ap.add_argument("--check", action="store_true", help="exit 1 if a table differs from the source; write nothing")
    args = ap.parse_args()
    ROOT = args.root.resolve()
    if args.write or args.check:
        from results_tables import update_tables   # the marker convention, beside this file

        return update_tables(ROOT, TABLES, check=args.check)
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
