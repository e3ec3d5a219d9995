"""The process's thread policy, set in one place: OpenMP's wait policy, the solver's threads, numba's and torch's.

The 2D solver steps a batch on its own threads (``BatchSolver``: GIL-free kernels over member
ranges, threads that sleep between steps); the shallow-water solver steps its members on as many
threads of its own as numba's thread count (the kp07 reference scheme's parallel loop runs on
numba's OpenMP pool), and torch runs its own OpenMP pool. The wait policy is read by each OpenMP runtime
when it loads, so it is set here, on the first import of ``fluidrl`` (before the solver or torch
loads a runtime); the thread counts may change at any time through :func:`set_threads`.

PASSIVE by default: an idle OpenMP pool that spins (ACTIVE) holds a core the solver's threads
need. Measured on 2 cores, a default training iteration (16 x 500 steps at 80 x 48, one torch
thread): the simulation took 4.4-4.8 s with PASSIVE against 5.4-5.5 s with ACTIVE, alternating.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

# a user's own OMP_WAIT_POLICY wins
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


@dataclass(frozen=True)
class ThreadPolicy:
    """Threads for the solver and the networks of one process (0: all cores)."""

    numba_threads: int = 0
    torch_threads: int = 0


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; elsewhere what ``platform`` knows)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform

    return platform.processor() or platform.machine()


def machine() -> dict:
    """What a measurement ran on and when: CPU model, cores, platform, the UTC date."""
    import datetime
    import platform

    return {"cpu_model": cpu_model(), "cpu_count": os.cpu_count(), "cores": cores(), "platform": platform.platform(),
            "date": datetime.datetime.now(datetime.timezone.utc).date().isoformat()}


def cores() -> int:
    """CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def set_threads(policy: ThreadPolicy) -> ThreadPolicy:
    """Apply a policy to numba and (if it is imported or importable) torch; returns the counts used."""
    import numba

    n_numba = min(policy.numba_threads or cores(), numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(n_numba)
    n_torch = policy.torch_threads or cores()
    try:
        import torch
    except ImportError:
        return ThreadPolicy(n_numba, 0)
    torch.set_num_threads(n_torch)
    return ThreadPolicy(n_numba, n_torch)
