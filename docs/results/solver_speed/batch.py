"""Batched aggregate over single, windows interleaved (2 cores, B = 8); usable against any checkout."""
import json, statistics, sys, time
sys.path.insert(0, __import__("os").path.dirname(__file__))
import numpy as np
import numba
from speed import sim_of, rate
names = sys.argv[1].split(",")
windows = int(sys.argv[2]) if len(sys.argv) > 2 else 5
B = 8
out = {}
for name in names:
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    one = sim_of(name, 1, threads=0)
    many = sim_of(name, B, threads=0)
    phase = np.linspace(0.0, 3.0, B, endpoint=False)
    rate(one, 10); rate(many, 10, phase)
    singles, batches = [], []
    for _ in range(windows):
        singles.append(rate(one, 40))
        batches.append(rate(many, 40, phase))
    ratios = [b * B / s for s, b in zip(singles, batches)]
    out[name] = {"single": statistics.median(singles), "aggregate": statistics.median(batches) * B,
                 "ratio": statistics.median(ratios), "threads": numba.get_num_threads()}
print(json.dumps(out))
