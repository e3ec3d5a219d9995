"""The docs' tables of learned controllers are generated from the committed results
(``tools/results_tables.py``): a table that differs from its data fails here, so a doc cannot
quote a figure that no committed JSON holds."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("results_tables", ROOT / "tools" / "results_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_generated_table_equals_its_data(capsys) -> None:
    assert _tool().main(["--check"]) == 0, capsys.readouterr().out


def test_each_study_names_its_machine_date_and_test_protocol() -> None:
    import json

    tool = _tool()
    for scene, path in tool.STUDIES.items():
        data = json.loads((ROOT / path).read_text())
        assert data["machine"]["cpu_model"] and data["machine"]["date"], path
        learn = data["cases"]["learn"]
        for seed, row in learn["seeds"].items():
            test = row["test"]
            assert test["seed"] >= 1000000 and test["episodes"] == 20, (scene, seed)
        assert set(learn["baselines"]) == {"scripted", "random"}, scene
