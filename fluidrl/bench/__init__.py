"""Benchmark cases and the timing harness (run time against error for the solver).

``fluidrl.bench.config`` holds the typed :class:`~fluidrl.bench.config.BenchConfig`; the harness
itself, ``fluidrl.bench.solver_bench.run(bench, solver, output_dir) -> dict``, takes typed objects
and an output directory, never a Hydra config.
"""
