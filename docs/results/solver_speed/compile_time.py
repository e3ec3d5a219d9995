"""Cold compile: seconds to the first step of each scene kind in a fresh cache, then the cache size."""
import json, os, sys, time
sys.path.insert(0, __import__("os").path.dirname(__file__))
t0 = time.perf_counter()
from speed import sim_of
out = {"import_s": time.perf_counter() - t0}
for name in sys.argv[1].split(","):
    t = time.perf_counter()
    sim = sim_of(name)
    sim.step(1)
    out[name] = time.perf_counter() - t
d = os.environ["FLUIDRL_CACHE_DIR"]
out["cache_bytes"] = sum(os.path.getsize(os.path.join(r, f)) for r, _, fs in os.walk(d) for f in fs)
print(json.dumps(out))
