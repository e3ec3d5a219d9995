"""Shared test helpers: the installed executables, found beside the Python running the tests."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest


def installed_executable(name: str) -> str:
    """A console script of this environment (beside sys.executable first, then on PATH)."""
    beside = Path(sys.executable).parent / name
    found = str(beside) if beside.exists() else shutil.which(name)
    if found is None:
        pytest.fail(f"the {name} executable is not installed beside this Python nor on PATH")
    return found


# Modules whose tests never step a 2D solver: they do not wait for the kernels.
PURE = {"test_code_metrics", "test_configs", "test_corpus", "test_layers", "test_readme", "test_standalone", "test_trpo"}


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        if item.module.__name__.rpartition(".")[2] not in PURE:
            item.fixturenames.insert(0, "warm_kernels")


@pytest.fixture(scope="session")
def warm_kernels(request) -> None:
    """Compile (or load from the cache) both kinds of step kernel once per test process, before the
    first test that steps a solver, and say how long that took: a cold cache costs minutes, which
    would otherwise land on whichever test happens to run first. Under pytest-xdist the workers
    take the kinds in turn (gw0 smoke first, gw1 liquid first): each compiles one kind while the
    other compiles the other, and then loads the second from the shared on-disk cache."""
    import os
    import time

    import numpy as np

    from fluidrl.solver import BatchSolver, BodySpec, FlowSpec, JetSpec, SolverConfig, step_kernel_cached
    from fluidrl.solver.spec import LiquidSpec

    def smoke() -> None:
        sim = BatchSolver(SolverConfig(nx=40, ny=24, threads=1), FlowSpec(jets=[JetSpec()], body=BodySpec(shape="ball")), 1)
        sim.step()
        sim.observed_field()

    def liquid() -> None:
        config = SolverConfig(nx=40, ny=24, threads=1, buoyancy="hydrostatic", pressure_split="plain",
                              pressure=dict(method="mic0pcg"))
        sim = BatchSolver(config, FlowSpec(jets=[JetSpec()], body=BodySpec(shape="ball"), liquid=LiquidSpec(depth=0.5)), 1)
        sim.step()
        sim.observed_field()
        np.asarray(sim.u)

    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    order = [smoke, liquid] if int(worker.removeprefix("gw") or 0) % 2 == 0 else [liquid, smoke]
    cached = {kind: step_kernel_cached(kind == "liquid") for kind in ("smoke", "liquid")}
    t0 = time.perf_counter()
    for warm in order:
        warm()
    reporter = request.config.pluginmanager.get_plugin("terminalreporter")
    line = (f"kernels: warmed in {time.perf_counter() - t0:.1f} s by {worker} (step kernels cached before: "
            f"smoke {cached['smoke']}, liquid {cached['liquid']})")
    if reporter is not None:
        reporter.write_line(line)
