"""The sizes docs/architecture.md quotes are those of the code beside it: its tables are
``tools/code_metrics.py``'s output (``--check`` exits 1 naming a table that differs)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_architecture_tables_are_the_tools_output() -> None:
    run = subprocess.run([sys.executable, str(ROOT / "tools" / "code_metrics.py"), "--check"], capture_output=True,
                         text=True, cwd=ROOT)
    assert run.returncode == 0, (f"{run.stdout}{run.stderr}\nregenerate them: python tools/code_metrics.py --write")


def test_a_stale_table_is_reported_and_rewritten(tmp_path: Path) -> None:
    """Against a copy of the doc with one figure changed: --check names the table and writes
    nothing, --write restores the tool's table."""
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import code_metrics
        from results_tables import update_tables
    finally:
        sys.path.remove(str(ROOT / "tools"))
    doc = (ROOT / "docs" / "architecture.md").read_text()
    stale = doc.replace("| `cli/main.py` | 599 lines, 22 functions | ", "| `cli/main.py` | 599 lines, 22 functions | 1 ", 1)
    assert stale != doc
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "architecture.md").write_text(stale)
    assert update_tables(tmp_path, code_metrics.TABLES, check=True) == 1
    assert (tmp_path / "docs" / "architecture.md").read_text() == stale
    assert update_tables(tmp_path, code_metrics.TABLES, check=False) == 0
    assert (tmp_path / "docs" / "architecture.md").read_text() == doc
